"""`ltsd render --method mc`, `ltsd compare`, `ltsd bench --equal-time`, `ltsd export-mitsuba`
on tiny images (the figures themselves are tested elsewhere), and the Mitsuba exporter's XML."""

import json
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np

import ltsd


def run(*args, cwd=None, env=None):
    import os

    e = {**os.environ, **(env or {})}
    return subprocess.run([sys.executable, "-m", "ltsd.cli", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=600, env=e)


def test_python_api_mc():
    img = ltsd.render("default", method="mc", spp=4, width=24, height=14)
    assert img.shape == (14, 24, 3) and img.dtype == np.float32 and np.isfinite(img).all() and img.mean() > 0


def test_render_method_mc(tmp_path):
    r = run("render", "default", "--method", "mc", "--spp", "4", "--width", "24", "--height", "14",
            "-o", str(tmp_path / "a.png"), "--exr", str(tmp_path / "a.npy"))
    assert r.returncode == 0, r.stderr
    img = np.load(tmp_path / "a.npy")
    assert img.shape == (14, 24, 3) and img.mean() > 0


def test_compare_writes_figures_and_uses_the_cache(tmp_path):
    env = {"LTSD_CACHE": str(tmp_path / "cache")}
    args = ("compare", "halo", "--width", "32", "--height", "18", "--spp", "32", "--batches", "4", "--out", str(tmp_path / "c"))
    r = run(*args, env=env)
    assert r.returncode == 0, r.stderr
    for k in ("rel.RMSE", "unshadowed MC with centroid T(A)", "shadowed MC"):
        assert k in r.stdout
    fig = json.loads((tmp_path / "c" / "compare.json").read_text())
    assert set(fig["errors"]) == {"phase_fit_and_quadrature", "plus_centroid_transmittance", "plus_missing_shadows"}
    assert all(v["cached"] is False for v in fig["references"].values())
    assert (tmp_path / "c" / "compare.png").stat().st_size > 1000
    r2 = run(*args, env=env)
    assert r2.returncode == 0, r2.stderr
    fig2 = json.loads((tmp_path / "c" / "compare.json").read_text())
    assert all(v["cached"] is True for v in fig2["references"].values())
    assert fig2["errors"] == fig["errors"]


def test_reference_cache_key_follows_content_and_settings():
    from ltsd.reference.mc import MCSettings
    from ltsd.reference.converged import reference_key

    sc = ltsd.load_scene("halo").with_overrides(width=32, height=18)
    k = reference_key(sc, MCSettings(), 32, 4, 0)
    assert k == reference_key(ltsd.load_scene("halo").with_overrides(width=32, height=18), MCSettings(), 32, 4, 0)
    others = [reference_key(sc.with_overrides(**{"medium.sigma_s": 0.3}), MCSettings(), 32, 4, 0),
              reference_key(sc.with_overrides(width=33), MCSettings(), 32, 4, 0),
              reference_key(sc, MCSettings(shadows=True), 32, 4, 0),
              reference_key(sc, MCSettings(), 64, 4, 0), reference_key(sc, MCSettings(), 32, 4, 1)]
    assert len({k, *others}) == 6


def test_bench_equal_time(tmp_path):
    r = run("bench", "--equal-time", "default", "--width", "24", "--height", "14", "--ref-spp", "64", "--Ns", "4", "16",
            "--frames", "1", "--mc-spp-max", "16", "--json", str(tmp_path / "et.json"), env={"LTSD_CACHE": str(tmp_path / "cache")})
    assert r.returncode == 0, r.stderr
    res = json.loads((tmp_path / "et.json").read_text())
    assert [row["N"] for row in res["equal_time"]] == [4, 16]
    for row in res["equal_time"]:
        assert row["mc_spp"] >= 1 and row["ltsd_seconds"] > 0 and row["mc_seconds_to_ltsd_error"] > 0
    assert (tmp_path / "et.png").stat().st_size > 1000


def test_export_mitsuba_xml(tmp_path):
    r = run("export-mitsuba", "coloured_lights", "--width", "40", "--height", "20", "-o", str(tmp_path / "m"))
    assert r.returncode == 0, r.stderr
    root = ET.parse(tmp_path / "m" / "scene.xml").getroot()
    assert root.find("integrator").get("type") == "volpath"
    assert root.find("integrator/integer").get("value") == "2"
    assert root.find("medium/phase/float").get("value") == "0.4"
    film = root.find("sensor/film")
    assert [i.get("value") for i in film.findall("integer")] == ["40", "20"]
    assert float(root.find("sensor/float[@name='near_clip']").get("value")) <= 1e-3
    scene = ltsd.load_scene("coloured_lights")
    emitters = [s for s in root.findall("shape") if s.find("emitter") is not None]
    assert len(emitters) == len(scene.lights) + sum(l.two_sided for l in scene.lights)
    # OBJ winding = the light's emitting side (right-hand rule)
    V = np.array([[float(c) for c in ln.split()[1:]] for ln in (tmp_path / "m" / "light0.obj").read_text().splitlines()
                  if ln.startswith("v ")])
    n = np.cross(V[1] - V[0], V[2] - V[0])
    assert np.dot(n, scene.lights[0].normal) > 0
    # the bounded medium: a null-BSDF cube with the medium inside; camera outside it here
    cubes = [s for s in root.findall("shape") if s.get("type") == "cube" and s.find("bsdf").get("type") == "null"]
    assert len(cubes) == 1 and cubes[0].find("ref").get("name") == "interior"
    assert root.find("sensor/ref") is None
