"""Fuzzing the scene loader. Only clean outcomes are allowed: a Scene, or a SceneError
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

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ltsd.cli import main
from ltsd.scene import Scene, SceneError, load_scene
from scene_mutations import mutate, sources

N_MUTANTS = 3000
N_RENDERS = 60
N_STRUCTURED = 600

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
