"""Issue 8: fuzzing the scene loader. Only clean outcomes are allowed: a Scene, or a SceneError
whose message starts with the file name — never another exception type (no KeyError,
TypeError, OverflowError, RecursionError, ...), for any bytes in the file.

1. Mutated files: the shipped scenes and the bad-scene table, mutated at random (seeded) by
   byte flips, truncation, deleted / duplicated / swapped lines, values replaced by odd TOML
   values (nan, inf, huge integers, strings, arrays, inline tables, dates), renamed keys, and
   inserted garbage. A sample of the accepted mutants is rendered through the CLI at 8x6: exit
   code 0 or 2, never 1 (internal error), and a finite image.
2. Structured: hypothesis puts random TOML values (nested arrays and tables included) at random
   key paths of a valid scene through `Scene.with_overrides` (the `--set` path).
"""

from __future__ import annotations

import datetime
import random
import re
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ltsd.cli import main
from ltsd.scene import Scene, SceneError, load_scene, scenes_dir, shipped_scenes

N_MUTANTS = 3000
N_RENDERS = 60
N_STRUCTURED = 600

ODD_VALUES = ["nan", "-nan", "inf", "-inf", "+inf", "1e400", "-1e400", "1" + "0" * 400, "-0.0", "0", "-1", "1e-320",
              "5e-324", "2147483648", "-9223372036854775808", "9223372036854775807", "99999999999999999999",
              '"text"', "''", "true", "false", "[]", "[1, 2]", "[1, 2, 3, 4]", "[nan, 1, 2]", "[inf, inf, inf]",
              "[[1, 2, 3]]", '["a", "b", "c"]', "{}", "{ a = 1 }", "{ min = [0, 0, 0] }", "1979-05-27",
              "1979-05-27T07:32:00Z", "07:32:00", "0x7fffffff", "0o777", "1_000", "[1e30, 1e30, 1e30]",
              "[0, 0, 0]", "[1e-30, 0, 0]", "[" * 60 + "]" * 60]
GARBAGE = ["[", "]", "=", '"', "'''", "[[", "]]", "\x00", "\ufeff", "é", "\\", "#", "\n[[lights]]\n", "\n[camera]\n",
           "\n[[objects]]\ntype = 'sphere'\n", "=\n=", "\t", "\r\n"]


def sources():
    """(valid shipped scenes, bad scenes) as bytes."""
    good = [(scenes_dir() / f"{n}.toml").read_bytes() for n in shipped_scenes()]
    bad = [f.read_bytes() for f in sorted((Path(__file__).parent / "bad_scenes").glob("*.toml"))]
    return good, bad


def mutate(data: bytes, rng: random.Random) -> bytes:
    text = data.decode("utf-8", errors="replace")
    lines = text.split("\n")
    for _ in range(rng.choice([1, 1, 2, 3, 5])):
        op = rng.randrange(9)
        i = rng.randrange(len(lines)) if lines else 0
        if op == 0 and lines:  # delete a line
            del lines[i]
        elif op == 1 and lines:  # duplicate a line (duplicate keys, repeated tables)
            lines.insert(i, lines[i])
        elif op == 2 and len(lines) > 1:  # swap two lines
            j = rng.randrange(len(lines))
            lines[i], lines[j] = lines[j], lines[i]
        elif op == 3 and lines and "=" in lines[i]:  # replace a value
            key = lines[i].split("=", 1)[0]
            lines[i] = f"{key}= {rng.choice(ODD_VALUES)}"
        elif op == 4 and lines:  # replace a number inside a line
            nums = list(re.finditer(r"-?\d+(\.\d+)?([eE][-+]?\d+)?", lines[i]))
            if nums:
                m = rng.choice(nums)
                lines[i] = lines[i][:m.start()] + rng.choice(["nan", "inf", "-inf", "1e400", "0", "-0.0", "1e-45", "1e30", "-5",
                                                              "1" + "0" * 40]) + lines[i][m.end():]
        elif op == 5 and lines and "=" in lines[i]:  # rename a key (typo)
            key, rest = lines[i].split("=", 1)
            k = list(key.strip()) or ["x"]
            j = rng.randrange(len(k))
            k[j] = rng.choice("abcdefghijklmnopqrstuvwxyz_0")
            lines[i] = "".join(k) + " =" + rest
        elif op == 6:  # insert garbage
            pos = rng.randrange(len(lines[i]) + 1) if lines else 0
            if lines:
                lines[i] = lines[i][:pos] + rng.choice(GARBAGE) + lines[i][pos:]
        elif op == 7:  # truncate
            text = "\n".join(lines)
            lines = text[:rng.randrange(len(text) + 1)].split("\n")
        else:  # add a key somewhere
            lines.insert(i, f"{rng.choice(['g', 'N', 'size', 'radius', 'vertices', 'two_sided', 'width', 'fov', 'box', 'zzz'])} = {rng.choice(ODD_VALUES)}")
    out = "\n".join(lines).encode("utf-8", errors="surrogatepass")
    if rng.random() < 0.1:  # raw byte flips (invalid UTF-8 included)
        b = bytearray(out)
        for _ in range(rng.randrange(1, 4)):
            if b:
                b[rng.randrange(len(b))] = rng.randrange(256)
        out = bytes(b)
    return out


def test_mutated_scene_files_fail_cleanly(tmp_path, capsys):
    rng = random.Random(20260508)
    good, bad = sources()
    outcomes = {"accepted": 0, "refused": 0}
    unclean = []
    accepted = []
    for k in range(N_MUTANTS):
        path = tmp_path / f"m{k:04d}.toml"
        path.write_bytes(mutate(rng.choice(good if rng.random() < 0.7 else bad), rng))
        try:
            s = load_scene(path)
        except SceneError as exc:
            outcomes["refused"] += 1
            msg = str(exc)
            if not msg.startswith(str(path)) or "Traceback" in msg:
                unclean.append((path.name, "message", msg[:200]))
            path.unlink()
        except Exception as exc:  # noqa: BLE001 — the point of the test
            unclean.append((path.name, type(exc).__name__, str(exc)[:200]))
        else:
            assert isinstance(s, Scene)
            outcomes["accepted"] += 1
            accepted.append(path)
    summary = (f"\nfuzz: {N_MUTANTS} mutated scene files: {outcomes['accepted']} accepted, {outcomes['refused']} refused "
               f"with SceneError, {len(unclean)} unclean")
    assert not unclean, unclean[:10]
    assert outcomes["refused"] > N_MUTANTS // 4 and outcomes["accepted"] > 50  # both paths exercised
    # render a sample of the accepted mutants through the CLI: exit 0 or 2, never an internal error
    codes = {0: 0, 2: 0}
    for path in rng.sample(accepted, min(N_RENDERS, len(accepted))):
        out = tmp_path / (path.stem + ".npy")
        rc = main(["render", str(path), "--width", "8", "--height", "6", "--N", "2", "-o", str(out)])
        err = capsys.readouterr().err
        assert rc in (0, 2) and "internal error" not in err and "Traceback" not in err, (path.read_text(errors="replace"), err)
        codes[rc] += 1
        if rc == 0:
            img = np.load(out)
            assert img.shape == (6, 8, 3) and np.isfinite(img).all() and (img >= 0).all()
    print(summary)  # (after the last capsys.readouterr(), which would swallow it)
    print(f"fuzz: {sum(codes.values())} accepted mutants rendered through the CLI: {codes[0]} exit 0, {codes[2]} exit 2")


# --------------------------------------------------------------------------- structured

toml_scalars = st.one_of(
    st.integers(-10**6, 10**6), st.integers(min_value=10**18), st.integers(max_value=-10**18),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8), st.booleans(),
    st.dates(), st.datetimes(timezones=st.just(datetime.timezone.utc)), st.times())
toml_values = st.recursive(toml_scalars, lambda kids: st.lists(kids, max_size=5) | st.dictionaries(st.text(max_size=6), kids, max_size=4),
                           max_leaves=12)


def _paths(node, prefix=""):
    """Every dotted key path of a TOML document (list indices as numbers)."""
    if isinstance(node, dict):
        items = node.items()
    elif isinstance(node, list):
        items = ((str(i), v) for i, v in enumerate(node))
    else:
        return []
    out = []
    for k, v in items:
        p = f"{prefix}.{k}" if prefix else str(k)
        out.append(p)
        out.extend(_paths(v, p))
    return out


def test_random_values_at_random_key_paths_fail_cleanly():
    base = load_scene("default").with_overrides(width=8, height=6)
    paths = _paths(base.raw) + ["medium.zzz", "lights.9.intensity", "render.N.x", "camera.fov.deg", "objects.0.material.x.y",
                                "", ".", "lights.-1", "materials.new", "medium.box.min.0"]
    counts = {"accepted": 0, "refused": 0}

    @settings(max_examples=N_STRUCTURED, derandomize=True, database=None, deadline=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(key=st.sampled_from(paths) | st.text(max_size=12), value=toml_values)
    def prop(key, value):
        try:
            base.with_overrides(**{key: value})
        except SceneError as exc:
            assert str(exc).startswith(base.source), str(exc)
            counts["refused"] += 1
        else:
            counts["accepted"] += 1

    prop()
    print(f"\nstructured fuzz: {sum(counts.values())} random values at random key paths (via --set / with_overrides): "
          f"{counts['accepted']} accepted, {counts['refused']} refused with SceneError, no other exception")
    assert counts["refused"] > 0 and counts["accepted"] > 0
