"""The `ltsd` command line."""

import subprocess
import sys


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "ltsd.cli", *args], capture_output=True, text=True, cwd=cwd, timeout=300)


def test_info_reports_gl_version(tmp_path):
    r = run("info", cwd=tmp_path)  # outside the checkout
    assert r.returncode == 0, r.stderr
    assert "GL renderer:" in r.stdout
    line = next(ln for ln in r.stdout.splitlines() if ln.startswith("GL version:"))
    major, minor = line.split("(core ")[1].rstrip(")").split(".")
    assert (int(major), int(minor)) >= (4, 3)


def test_unknown_command_is_usage_error():
    r = run("frobnicate")
    assert r.returncode == 2 and "invalid choice" in r.stderr


def test_render_default_scene_png_exr_npy(tmp_path):
    r = run("render", "--width", "32", "--height", "18", "-o", str(tmp_path / "a.png"), "--exr", str(tmp_path / "a.npy"))
    assert r.returncode == 0, r.stderr
    from PIL import Image
    import numpy as np

    im = Image.open(tmp_path / "a.png")
    assert im.size == (32, 18) and im.mode == "RGB"
    lin = np.load(tmp_path / "a.npy")
    assert lin.shape == (18, 32, 3) and lin.dtype == np.float32 and np.isfinite(lin).all() and lin.max() > 0
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temp files left


def test_render_set_override_and_bad_input_exit_codes(tmp_path):
    ok = run("render", "halo", "--width", "16", "--height", "9", "--set", "medium.g=0.3", "--set", "render.N=4",
             "-o", str(tmp_path / "h.png"))
    assert ok.returncode == 0 and "g=0.3" in ok.stdout and "N=4" in ok.stdout
    bad = run("render", "--set", "medium.g=1.5", "-o", str(tmp_path / "x.png"))
    assert bad.returncode == 2 and "medium.g" in bad.stderr and "1.5" in bad.stderr
    assert not (tmp_path / "x.png").exists()
    typo = run("render", "--set", "medium.sigma_z=0.1", "-o", str(tmp_path / "x.png"))
    assert typo.returncode == 2 and "did you mean" in typo.stderr
    ext = run("render", "--width", "8", "--height", "8", "-o", str(tmp_path / "x.jpg"))
    assert ext.returncode == 2 and ".png" in ext.stderr


def test_bench_writes_json(tmp_path):
    import json

    out = tmp_path / "b.json"
    r = run("bench", "--width", "32", "--height", "18", "--Ns", "1", "4", "--frames", "2", "--json", str(out))
    assert r.returncode == 0, r.stderr
    data = json.loads(out.read_text())
    assert set(data["N"]) == {"1", "4"} and data["N"]["4"]["median_ms"] > 0 and data["renderer"]


def test_bench_against_an_older_revision_runs(tmp_path):
    """`ltsd bench --against REV` times REV's exported package in a worker that must import nothing
    of this checkout's but `ltsd` (a worker that imported this checkout's studies modules failed
    on REVs without them). 4359956 is before this session's module splits (ltsd.maths.camera,
    gpu.defines, ...); the test runs in the checkout, whose history the CI's clone has."""
    import json

    repo = REPO
    out = tmp_path / "a.json"
    r = run("bench", "--against", "4359956", "--scenes", "halo", "--width", "16", "--height", "9", "--Ns", "1",
            "--frames", "1", "--rounds", "1", "--json", str(out), cwd=repo)
    assert r.returncode == 0, r.stdout + r.stderr
    doc = json.loads(out.read_text())
    (case,) = doc["cases"]
    assert doc["rev_package"] != doc["this_package"] and case["this_ms"] > 0 and case["rev_ms"] > 0


import pytest  # noqa: E402
from paths import REPO


@pytest.mark.parametrize("args, message", [
    (("web", "default", "-o", "/proc/ltsd-x"), "/proc/ltsd-x: cannot create this folder"),
    (("web", "default", "-o", "{file}"), "is a file; give a folder"),
    (("web", "no_such_scene", "-o", "{tmp}/site"), "no such scene file"),
    (("export-tables", "-o", "/proc/ltsd-x"), "/proc/ltsd-x: cannot create this folder"),
    (("export-tables", "-o", "{file}"), "is a file; give a folder"),
    (("bench", "--against", "NO_SUCH_REV", "--Ns", "4", "--frames", "1"), "--against NO_SUCH_REV: "),
])
def test_bad_outputs_and_revisions_are_clear_errors(tmp_path, args, message):
    """Unwritable outputs, missing files and unknown revisions end in exit 2 with a message that
    names them, as `render`'s do (issue 22: these were internal errors), run from outside the
    checkout (bench --against: "no such revision" from an editable install, "not in a git
    checkout" from a plain one)."""
    f = tmp_path / "a_file"
    f.write_text("x")
    r = run(*(a.format(file=f, tmp=tmp_path) for a in args), cwd=tmp_path)
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert message in r.stderr and "internal error" not in r.stderr, r.stderr
