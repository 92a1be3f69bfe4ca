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
