"""A table of bad scene files (tests/bad_scenes/*.toml, written by make_bad_scenes.py).

Each file is rendered through the CLI (`ltsd render FILE -o OUT`, in-process: `ltsd.cli.main`
is the console script's body) and must end with exit code 2, one `ltsd: error:` line that names
the file and holds every `# expect:` phrase of the file (key path, bad value, what is allowed),
no traceback, and no output file. A few files also go through a real subprocess to pin the
process exit status. A scene with g beyond the table's g_max renders, with a warning."""

import subprocess
import sys

import numpy as np
import pytest

from ltsd.cli import main
from paths import BAD_SCENES

BAD = BAD_SCENES
FILES = sorted(BAD.glob("*.toml"))


def expectations(path):
    lines = path.read_bytes().decode("utf-8", errors="replace").splitlines()
    return [ln.split("# expect:", 1)[1].strip() for ln in lines if ln.startswith("# expect:")]


@pytest.mark.parametrize("path", FILES, ids=[f.stem for f in FILES])
def test_bad_scene_exit_code_and_message(path, tmp_path, capsys):
    out = tmp_path / "out.png"
    rc = main(["render", str(path), "-o", str(out)])
    err = capsys.readouterr().err
    assert rc == 2, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"ltsd: error: {path}: "), err  # names the file
    assert expectations(path), f"{path.name} says nothing it expects (# expect: ...)"
    for phrase in expectations(path):
        assert phrase in err, f"{phrase!r} not in {err!r}"
    assert "Traceback" not in err and "internal error" not in err
    assert list(tmp_path.iterdir()) == []  # nothing written, not even a temporary file


@pytest.mark.parametrize("name", ["g_one", "light_pentagram", "width_beyond_gl_limit"])
def test_bad_scene_process_exit_status_and_debug_traceback(name, tmp_path):
    path = BAD / f"{name}.toml"
    cmd = [sys.executable, "-m", "ltsd.cli"]
    r = subprocess.run(cmd + ["render", str(path), "-o", str(tmp_path / "x.png")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.startswith(f"ltsd: error: {path}: ") and "Traceback" not in r.stderr, r.stderr
    d = subprocess.run(cmd + ["--debug", "render", str(path), "-o", str(tmp_path / "x.png")], capture_output=True, text=True, timeout=120)
    assert d.returncode == 1 and "Traceback" in d.stderr and r.stderr.split(": ", 2)[2].strip() in d.stderr
    assert list(tmp_path.iterdir()) == []


def test_g_beyond_table_gmax_is_clamped_with_a_warning(tmp_path, capsys):
    from ltsd.maths.tables import load_ltsd

    g_max = load_ltsd("affine").g_max
    g = round(g_max + 0.5 * (1 - g_max), 6)  # inside (-1, 1), beyond the table
    src = (BAD / "g_one.toml").read_text().replace("g = 1.0", f"g = {g}")
    scene = tmp_path / "strong_forward.toml"
    scene.write_text(src)
    out = tmp_path / "a.npy"
    rc = main(["render", str(scene), "-o", str(out)])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    warn = [ln for ln in cap.err.splitlines() if ln.startswith("ltsd: warning:")]
    assert len(warn) == 1 and str(scene) in warn[0] and "medium.g" in warn[0] and f"{g:g}" in warn[0], cap.err
    assert f"clamps it to {g_max:g}" in warn[0]
    # the image is the one at g_max exactly: the clamp, not some other value
    rc = main(["render", str(scene), "--g", f"{g_max!r}", "-o", str(tmp_path / "b.npy")])
    cap = capsys.readouterr()
    assert rc == 0 and "warning" not in cap.err
    a, b = np.load(out), np.load(tmp_path / "b.npy")
    assert np.isfinite(a).all() and a.max() > 0 and np.array_equal(a, b)
