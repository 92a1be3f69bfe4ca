"""Broken table files and failed writes.

Tables: a missing, empty, truncated, corrupt, version- or kind-mismatched, wrong-form or
non-finite LTSD table makes `ltsd render` exit with code 2 and a message naming the file and
the command that regenerates it (which must be a real subcommand). The table folder is
pointed at with $LTSD_TABLE_DIR; the shipped tables are never touched.

Outputs: a render that fails (the renderer raising mid-way, the image writer failing half-way
through a file, an interrupt) leaves no output file and no temporary file behind, and an
existing output file keeps its old contents; unwritable destinations are refused before
rendering.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from ltsd import image
from ltsd.cli import main
from ltsd.maths.tables import FORMAT_VERSION, LTSD_KIND, TABLE_DIR_ENV, TableError, load_ltsd, ltsd_table_path, save_table

ARGS = ["--width", "8", "--height", "6", "--N", "2"]


def _shipped(form="affine"):
    os.environ.pop(TABLE_DIR_ENV, None)
    return ltsd_table_path(form)


def _write_broken(folder, case, form="affine"):
    path = folder / f"ltsd_hg_{form}.npz"
    src = _shipped(form)
    t = load_ltsd(form, src)
    good = {"g": t.g, "params": t.rows}
    if case == "missing":
        pass
    elif case == "empty":
        path.write_bytes(b"")
    elif case == "truncated":
        data = src.read_bytes()
        path.write_bytes(data[: len(data) // 2])
    elif case == "not_a_zip":
        path.write_bytes(b"this is not a table\n" * 10)
    elif case == "version":
        save_table(path, good, {**t.meta, "format_version": FORMAT_VERSION + 1})
    elif case == "kind":
        save_table(path, good, {**t.meta, "kind": "ltc-ggx"})
    elif case == "form":
        other = "paper" if form == "affine" else "affine"
        save_table(path, good, {**t.meta, "form": other})
    elif case == "nan":
        rows = t.rows.copy()
        rows[len(rows) // 2, 0, 1] = np.nan
        save_table(path, {"g": t.g, "params": rows}, t.meta)
    elif case == "alpha_zero":  # M = diag(alpha, alpha, 1) would not be invertible
        rows = t.rows.copy()
        rows[0, 1, 0] = 0.0
        save_table(path, {"g": t.g, "params": rows}, t.meta)
    elif case == "no_params":
        save_table(path, {"g": t.g}, t.meta)
    elif case == "meta_not_a_table":
        with zipfile.ZipFile(path, "w") as z:  # an .npz whose meta is a JSON number
            for name, arr in (("meta", np.array(json.dumps(3))), ("g", t.g), ("params", t.rows)):
                with z.open(name + ".npy", "w") as f:
                    np.lib.format.write_array(f, arr)
    else:
        raise ValueError(case)
    return path


CASES = {  # case: words the message must hold besides the file and the regeneration command
    "missing": "is missing", "empty": "unreadable", "truncated": "unreadable", "not_a_zip": "unreadable",
    "version": f"v{FORMAT_VERSION + 1}, expected '{LTSD_KIND}' v{FORMAT_VERSION}", "kind": "'ltc-ggx'",
    "form": "holds form 'paper', expected 'affine'", "nan": "non-finite", "alpha_zero": "alpha <= 0", "no_params": "lacks arrays ['params']",
    "meta_not_a_table": "no metadata table",
}


@pytest.mark.parametrize("case", list(CASES))
def test_broken_table_gives_exit_2_naming_file_and_command(case, tmp_path, monkeypatch, capsys):
    folder = tmp_path / "tables"
    folder.mkdir()
    path = _write_broken(folder, case)
    monkeypatch.setenv(TABLE_DIR_ENV, str(folder))
    out = tmp_path / "out.png"
    rc = main(["render", *ARGS, "-o", str(out)])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert err.startswith(f"ltsd: error: table file {path}") and CASES[case] in err, err
    assert f"regenerate it with: ltsd fit-ltsd --form affine -o {path}" in err, err
    assert "Traceback" not in err and not out.exists()
    with pytest.raises(TableError):  # the API raises the same
        load_ltsd("affine")


def test_broken_paper_table_names_the_paper_command(tmp_path, monkeypatch, capsys):
    folder = tmp_path / "tables"
    folder.mkdir()
    path = _write_broken(folder, "truncated", form="paper")
    monkeypatch.setenv(TABLE_DIR_ENV, str(folder))
    rc = main(["render", *ARGS, "--form", "paper", "-o", str(tmp_path / "o.png")])
    err = capsys.readouterr().err
    assert rc == 2 and f"regenerate it with: ltsd fit-ltsd --form paper -o {path}" in err, err


def test_regeneration_command_exists_and_real_process_exit_status(tmp_path):
    env = {**os.environ, TABLE_DIR_ENV: str(tmp_path)}  # empty folder: the table is missing
    cmd = [sys.executable, "-m", "ltsd.cli"]
    r = subprocess.run(cmd + ["render", *ARGS, "-o", str(tmp_path / "o.png")], capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 2 and "is missing; regenerate it with: ltsd fit-ltsd --form affine -o" in r.stderr, r.stderr
    h = subprocess.run(cmd + ["fit-ltsd", "--help"], capture_output=True, text=True, timeout=120)
    assert h.returncode == 0 and "--form" in h.stdout and "-o" in h.stdout, h.stderr  # the named command is real
    assert list(tmp_path.iterdir()) == []


def test_a_good_copy_in_the_table_folder_is_used(tmp_path, monkeypatch, capsys):
    from ltsd.maths.tables import peak_table_path

    shutil.copy(_shipped("affine"), tmp_path / "ltsd_hg_affine.npz")
    shutil.copy(peak_table_path(), tmp_path / "ltsd_hg_peak2.npz")  # the default render uses both
    monkeypatch.setenv(TABLE_DIR_ENV, str(tmp_path))
    assert main(["render", *ARGS, "-o", str(tmp_path / "o.npy")]) == 0, capsys.readouterr().err
    assert np.isfinite(np.load(tmp_path / "o.npy")).all()


# --------------------------------------------------------------------------- atomic outputs

def _listing(folder):
    return sorted(p.name for p in folder.iterdir())


@pytest.mark.parametrize("ext", [".png", ".npy"])
def test_renderer_failing_midway_leaves_no_file(ext, tmp_path, monkeypatch, capsys):
    from ltsd.gpu.renderer import Renderer, RenderError

    calls = []

    def failing_read(self, fbo, width, height, ltsd_scene=None):  # the draw ran; the read-back fails (e.g. NaN pixels)
        calls.append(1)
        raise RenderError("3 pixels came out non-finite (injected)")

    monkeypatch.setattr(Renderer, "read", failing_read)
    out = tmp_path / f"out{ext}"
    rc = main(["render", *ARGS, "-o", str(out)])
    err = capsys.readouterr().err
    assert calls and rc == 1 and "internal error: RenderError" in err, err
    assert _listing(tmp_path) == []
    # an existing file of the same name is left as it was
    out.write_bytes(b"old contents")
    assert main(["render", *ARGS, "-o", str(out)]) == 1
    capsys.readouterr()
    assert out.read_bytes() == b"old contents" and _listing(tmp_path) == [out.name]


@pytest.mark.parametrize("ext", [".png", ".npy"])
def test_writer_failing_halfway_leaves_no_partial_file(ext, tmp_path, monkeypatch, capsys):
    def half_then_fail(path, img):  # write some bytes, then "disk full"
        with open(path, "wb") as f:
            f.write(b"\x89PNG partial" * 100)
        raise OSError(28, "No space left on device")

    if ext == ".png":
        from PIL import Image

        monkeypatch.setattr(Image.Image, "save", lambda self, p, format=None: half_then_fail(p, None))
    else:
        monkeypatch.setattr(image, "_write_npy", half_then_fail)
    out = tmp_path / f"out{ext}"
    out.write_bytes(b"old contents")
    rc = main(["render", *ARGS, "-o", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and f"{out}: cannot write (No space left on device)" in err, err
    assert out.read_bytes() == b"old contents" and _listing(tmp_path) == [out.name]  # no temporary left


def test_interrupt_during_write_leaves_nothing(tmp_path):
    def interrupted(p):
        with open(p, "wb") as f:
            f.write(b"partial")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        image.atomic_write(tmp_path / "x.npy", interrupted)
    assert _listing(tmp_path) == []


def test_written_files_get_the_normal_mode_not_mkstemps_0600(tmp_path):
    umask = os.umask(0o022)
    try:
        p = image.save_image(np.zeros((2, 3, 3), np.float32), tmp_path / "a.npy")
    finally:
        os.umask(umask)
    assert (p.stat().st_mode & 0o777) == 0o644
    assert np.load(p).shape == (2, 3, 3)


@pytest.mark.parametrize("where", ["is_a_directory", "parent_is_a_file", "exr_without_openexr"])
def test_unwritable_destinations_are_refused_before_rendering(where, tmp_path, monkeypatch, capsys):
    import ltsd.cli.render as commands

    rendered = []
    monkeypatch.setattr(commands, "render_with_method", lambda *a, **k: rendered.append(1))
    if where == "is_a_directory":
        (tmp_path / "d.png").mkdir()
        target, words = tmp_path / "d.png", "is a directory"
    elif where == "parent_is_a_file":
        (tmp_path / "f").write_text("x")
        target, words = tmp_path / "f" / "out.png", "is not a writable folder"
    else:
        # the exr extra is part of the test install: hide it (None in sys.modules makes the
        # import raise ImportError), as on a machine without it
        monkeypatch.setitem(sys.modules, "OpenEXR", None)
        target, words = tmp_path / "out.exr", "needs the OpenEXR package"
    before = _listing(tmp_path)
    rc = main(["render", *ARGS, "-o", str(tmp_path / "ok.png"), "--exr", str(target)])
    err = capsys.readouterr().err
    assert rc == 2 and str(target) in err and words in err, err
    assert not rendered and _listing(tmp_path) == before  # nothing rendered, ok.png not written either
