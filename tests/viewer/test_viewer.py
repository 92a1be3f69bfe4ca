"""`ltsd view`: its state logic and display blit (headless), and the real window under Xvfb.

Window tests start their own Xvfb on a free display (-displayfd) and run the viewer as a
subprocess (`python -m ltsd.cli view ... --script FILE`); the script feeds input through the
GLFW callback path, and the Esc / window-close tests send real X events (XTest key press,
WM_DELETE_WINDOW client message) from this process. Images are 96x54 (llvmpipe is slow).

Tolerances: the viewer's screenshot is rendered by the same Renderer and written by the same
save_image as `ltsd render`, so PNGs must agree exactly and linear images to 1e-6 relative
(measured: bit-identical). The on-screen pixels come from the GLSL twin of the tone curve
(float32 on the GPU vs float64 numpy): at most 1 LSB, on at most 0.5% of the pixels.
"""

from __future__ import annotations

import ctypes
import subprocess
import sys
import time
import tomllib

import numpy as np
import pytest

import ltsd
from viewer_helpers import (
    H, W, XK_CONTROL_L, XK_ESCAPE, XK_R, XK_S, assert_clean_exit, cli, png, run_viewer, states, viewer_env, x_close_window,
    x_keys
)


# ====================================================================== headless: the blit twin
def test_display_tone_map_is_the_png_writers(ctx):
    """The window's tone map + sRGB (GLSL) against image.to_png8 (numpy), every curve."""
    from ltsd.image import TONE_CURVES, to_png8
    from ltsd.viewer.display import Blit

    # the session's shared context may come with an error flag or a released framebuffer still
    # bound from an earlier test: start from a valid binding and a clear flag
    scratch = ctx.simple_framebuffer((1, 1))
    scratch.use()
    for _ in range(8):
        if ctx.error == "GL_NO_ERROR":
            break
    rng = np.random.default_rng(7)
    img = np.exp(rng.uniform(-10.0, 5.0, (96, 160, 3))).astype(np.float32)
    img[0, :4] = [[-1.0, 0.0, 3e38], [0.0, 0.0, 0.0], [1e-7, 0.5, 1.0], [1e6, 2.0, 0.0031308]]
    blit = Blit(ctx)
    try:
        for curve in TONE_CURVES:
            for exposure in (-3.0, 0.0, 1.7):
                gpu = blit.to_png8(img, exposure, curve).astype(int)
                ref = to_png8(img, exposure, curve).astype(int)
                d = np.abs(gpu - ref)
                assert d.max() <= 1, (curve, exposure, d.max())
                assert (d > 0).mean() < 5e-3, (curve, exposure, (d > 0).mean())
        assert ctx.error == "GL_NO_ERROR"
    finally:
        blit.release()
        scratch.release()


@pytest.mark.parametrize("airlight_scale", [1, 4])
def test_rest_refinement_in_one_row_bands_is_the_render_bit_for_bit(airlight_scale):
    """Refinement (issue 24) with no time budget draws one band of one row per call; the
    finished texture must be Renderer.render's image exactly, for the one-pass frame and for the
    three passes of render.airlight_scale > 1 (coarse air-light, surface, upsample)."""
    from ltsd.gpu.renderer import default_renderer
    from ltsd.viewer.refine import Refinement

    r = default_renderer()
    scene = ltsd.load_scene("default").with_overrides(width=40, height=22, N=8, airlight_scale=airlight_scale)
    ref = r.render(scene)
    job = Refinement(r, scene)
    try:
        fractions, tops = [], []
        while not job.done:
            job.advance(0.0)
            fractions.append(job.fraction)
            tops.append(job.final_rows)
        rows = 22 if airlight_scale == 1 else -(-22 // 4) + 2 * 22
        assert job.bands == len(fractions) == rows  # one row per band, each pass in turn
        assert np.all(np.diff(fractions) > 0) and fractions[-1] == 1.0
        assert tops[-22:] == list(range(1, 23)) and not any(tops[:-22])  # the image fills from the top
        img = r.read(job.fbo, 40, 22)
        assert np.array_equal(img, ref)
    finally:
        job.release()


# ====================================================================== headless: state logic
def test_camera_orbit_pan_dolly_fly_reset():
    from ltsd.viewer.state import ViewerState

    st = ViewerState("default")
    c0 = st.scene.camera
    d0 = np.linalg.norm(c0.position - c0.look_at)
    st.orbit(25.0, -10.0)
    c = st.scene.camera
    assert np.allclose(c.look_at, c0.look_at) and np.isclose(np.linalg.norm(c.position - c.look_at), d0)
    assert not np.allclose(c.position, c0.position)
    assert c.position[1] > c0.position[1]  # negative pitch lifts the camera
    for _ in range(40):  # pitch stops short of the pole: the camera stays valid
        st.orbit(0.0, -20.0)
    off = st.scene.camera.position - st.scene.camera.look_at
    assert st.error is None and np.degrees(np.arccos(off[1] / np.linalg.norm(off))) == pytest.approx(2.0, abs=1e-6)
    st.reset_view()
    assert np.allclose(st.scene.camera.position, c0.position)
    p, a = st.scene.camera.position.copy(), st.scene.camera.look_at.copy()
    st.pan(0.1, 0.0)
    shift = st.scene.camera.position - p
    assert np.allclose(st.scene.camera.look_at - a, shift) and abs(np.dot(shift, a - p)) < 1e-9 and np.linalg.norm(shift) > 0
    st.reset_view()
    st.dolly(2)
    assert np.linalg.norm(st.scene.camera.position - st.scene.camera.look_at) == pytest.approx(0.81 * d0)
    st.reset_view()
    st.fly(1.0, 0.0, 0.0)
    f = (c0.look_at - c0.position) / d0
    assert np.allclose(st.scene.camera.position, c0.position + f) and np.allclose(st.scene.camera.look_at, c0.look_at + f)


def test_light_transforms():
    from ltsd.viewer.state import ViewerState, euler_matrix

    st = ViewerState("default")
    L0 = st.scene.lights[0]
    st.light_transform(0, rotation=[0.0, 0.0, 0.0], position=st.lights[0].position, size=st.lights[0].size)
    assert st.raw["lights"] == st.file_raw["lights"]  # unedited -> saved exactly as read
    st.light_transform(0, rotation=[30.0, 0.0, 10.0])
    L = st.scene.lights[0]
    assert np.allclose(L.normal, euler_matrix([30.0, 0.0, 10.0]) @ L0.normal)
    assert np.allclose(L.centroid, L0.centroid)
    sides0 = np.linalg.norm(np.diff(L0.vertices, axis=0), axis=1)
    assert np.allclose(np.linalg.norm(np.diff(L.vertices, axis=0), axis=1), sides0)  # rigid
    st.light_transform(0, position=[0.5, 2.0, 0.3], size=[2.4, 0.3])
    L = st.scene.lights[0]
    assert np.allclose(L.centroid, [0.5, 2.0, 0.3])
    assert np.allclose(sorted(np.linalg.norm(np.diff(L.vertices, axis=0), axis=1)), [0.3, 2.4, 2.4])  # w, h, w

    poly = ViewerState("coloured_lights")
    i = next(k for k, e in enumerate(poly.lights) if e.kind == "vertices")
    P0 = poly.scene.lights[i].vertices
    poly.light_transform(i, size=[2.0], position=P0.mean(0) + [1.0, 0.0, 0.0])
    P = poly.scene.lights[i].vertices
    assert np.allclose(P - P.mean(0), 2.0 * (P0 - P0.mean(0))) and np.allclose(P.mean(0), P0.mean(0) + [1.0, 0.0, 0.0])


def test_edits_save_to_toml_that_loads_as_the_same_scene(tmp_path):
    from ltsd.scene import load_scene
    from ltsd.viewer.state import ViewerState

    st = ViewerState("default")
    assert st.set("g", 0.8) and st.set("N", 7) and st.set("exposure", -1.25) and st.set("tone", "reinhard")
    assert st.set_sigma_s_density([1.0, 0.5, 0.25], 0.3)
    assert st.set("lights.1.intensity", 2.5) and st.set("lights.1.two_sided", True)
    assert st.set("materials.clay.roughness", 0.2) and st.set("objects.2.material.albedo", [0.1, 0.2, 0.3])
    st.light_transform(0, rotation=[0.0, 45.0, 0.0])
    st.orbit(10.0, 5.0)
    assert not st.set("g", 1.5) and "medium.g" in st.error and st.scene.g == 0.8  # bad edit: last good scene kept
    out = st.save(tmp_path / "s.toml")
    back = load_scene(out)
    assert back.raw == st.scene.raw
    assert back.g == 0.8 and back.N == 7 and back.exposure == -1.25 and back.tone == "reinhard"
    assert np.allclose(back.medium.sigma_s, [0.3, 0.15, 0.075])
    for a, b in zip(back.lights, st.scene.lights):
        assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.radiance, b.radiance) and a.two_sided == b.two_sided
    assert np.array_equal(back.camera.position, st.scene.camera.position)
    assert tomllib.loads(out.read_text())["medium"]["density"] == 0.3


def test_reload_rereads_the_file_and_drops_edits(tmp_path):
    from ltsd.scene import resolve_scene_path
    from ltsd.viewer.state import ViewerState

    f = tmp_path / "s.toml"
    f.write_text(resolve_scene_path("halo").read_text())
    st = ViewerState(str(f))
    st.set("N", 5)
    st.orbit(20.0, 0.0)
    f.write_text(f.read_text().replace("g = 0.9", "g = 0.45"))
    v = st.version
    st.reload()
    assert st.scene.g == 0.45 and st.scene.N == ltsd.load_scene("halo").N != 5 and st.version > v
    assert st.raw == st.file_raw and st.scene.camera.position.tolist() == [0.0, 1.2, 5.0]


def test_progressive_mc_is_the_spp_weighted_mean_of_independent_batches():
    from ltsd.reference.progress import MCProgress

    calls = []

    def fake_render_mc(renderer, scene, spp, seed):
        calls.append((spp, seed))
        return np.full((2, 3, 3), float(seed), np.float32)

    mc = MCProgress(fake_render_mc, target_ms=1e9)  # fast steps: the batch doubles
    for _ in range(4):
        img = mc.step(None, None)
    spp = [c[0] for c in calls]
    seeds = [c[1] for c in calls]
    assert spp == [1, 2, 4, 8] and mc.spp == 15 and len(set(seeds)) == 4
    assert np.allclose(img, sum(s * k for s, k in zip(seeds, spp)) / 15)


# ====================================================================== the window, under Xvfb
def test_viewer_screenshot_equals_cli_render_and_saved_toml_reproduces_it(xdisplay, tmp_path):
    script = """
        set g 0.8
        set N 12
        frames 2
        print
        screenshot a.png a.npy
        grab window.png
        drag left 48 27 62 21 4
        light 0 intensity 30
        frames 2
        print
        screenshot b.png b.npy
        save b.toml
        key ESCAPE
    """
    t0 = time.perf_counter()
    r = run_viewer(xdisplay, script, tmp_path, "halo", "--width", W, "--height", H, "--scale", 1,
                   "--size", f"{W}x{H}", "--no-panel")
    assert_clean_exit(r)
    s1, s2 = states(r.stdout)
    assert (s1["g"], s1["N"], s1["size"]) == (0.8, 12, [W, H])
    assert s2["camera"][0] != s1["camera"][0] and s2["camera"][1] == s1["camera"][1]  # the drag orbited

    # 1. the screenshot is what `ltsd render` writes for the same state (set from the CLI)
    c = cli("render", "halo", "--width", W, "--height", H, "--g", 0.8, "--N", 12, "-o", "c.png", "--exr", "c.npy", cwd=tmp_path)
    assert c.returncode == 0, c.stderr
    a_lin, c_lin = np.load(tmp_path / "a.npy"), np.load(tmp_path / "c.npy")
    assert a_lin.shape == (H, W, 3) and c_lin.max() > 0
    assert np.abs(a_lin - c_lin).max() <= 1e-6 * c_lin.max()
    assert np.array_equal(png(tmp_path / "a.png"), png(tmp_path / "c.png"))

    # 2. what the window showed is that image (the GLSL tone map twin, 1:1 pixels)
    d = np.abs(png(tmp_path / "window.png") - png(tmp_path / "a.png"))
    assert d.max() <= 1 and (d > 0).mean() <= 5e-3

    # 3. the saved state renders, through the CLI, to the second screenshot
    saved = tomllib.loads((tmp_path / "b.toml").read_text())
    assert saved["medium"]["g"] == 0.8 and saved["render"]["N"] == 12 and saved["lights"][0]["intensity"] == 30
    e = cli("render", "b.toml", "-o", "e.png", "--exr", "e.npy", cwd=tmp_path)
    assert e.returncode == 0, e.stderr
    b_lin, e_lin = np.load(tmp_path / "b.npy"), np.load(tmp_path / "e.npy")
    assert np.abs(b_lin - e_lin).max() <= 1e-6 * e_lin.max()
    assert np.array_equal(png(tmp_path / "b.png"), png(tmp_path / "e.png"))
    assert np.abs(b_lin - a_lin).mean() > 1e-3 * a_lin.mean()  # and the edits did change the image
    print(f"viewer + CLI round trip: {time.perf_counter() - t0:.1f} s")


def test_viewer_monte_carlo_screenshot_equals_cli_mc_render(xdisplay, tmp_path):
    script = """
        expand
        display mc
        wait-mc 4
        print
        screenshot m.png m.npy
        display split
        frames 2
        print
        quit
    """
    r = run_viewer(xdisplay, script, tmp_path, "default", "--width", W, "--height", H, "--scale", 1,
                   "--size", f"{W + 360}x{H + 200}")
    assert_clean_exit(r)
    s1, s2 = states(r.stdout)
    spp = s1["mc_spp"]
    assert spp >= 4 and s2["display"] == "split"
    c = cli("render", "default", "--width", W, "--height", H, "--method", "mc", "--spp", spp, "-o", "c.png",
            "--exr", "c.npy", cwd=tmp_path)
    assert c.returncode == 0, c.stderr
    m, ref = np.load(tmp_path / "m.npy"), np.load(tmp_path / "c.npy")
    assert np.abs(m - ref).max() <= 1e-6 * ref.max()
    assert np.array_equal(png(tmp_path / "m.png"), png(tmp_path / "c.png"))


# ---------------------------------------------------------------------- real X events
@pytest.mark.parametrize("how", ["escape-key", "window-close"])
def test_viewer_exits_cleanly_on_esc_and_on_window_close(xdisplay, tmp_path, how):
    if how == "escape-key":
        try:
            ctypes.CDLL("libXtst.so.6")
        except OSError:
            pytest.skip("libXtst.so.6 missing: the scripted Esc of the screenshot test still covers the key path")
    p = subprocess.Popen([sys.executable, "-m", "ltsd.cli", "view", "halo", "--width", str(W), "--height", str(H),
                          "--scale", "1", "--size", f"{W}x{H}", "--no-panel", "--save-to", "saved.toml"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path,
                         env=viewer_env(xdisplay))
    try:
        line = p.stdout.readline()  # "ltsd view: <renderer>, GL 450; x11 window 0x..."
        assert "x11 window 0x" in line, line + p.stderr.read()
        wid = int(line.rsplit("0x", 1)[1], 16)
        time.sleep(1.0)  # let it reach its event loop (events would queue anyway)
        if how == "escape-key":  # Ctrl+S (saves the state), then Esc
            x_keys(xdisplay, wid, [[XK_CONTROL_L, XK_S], [XK_ESCAPE]])
        else:
            x_close_window(xdisplay, wid)
        out, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    r = subprocess.CompletedProcess(p.args, p.returncode, line + out, err)
    assert_clean_exit(r)
    assert "closed after" in out
    if how == "escape-key":
        assert "saved saved.toml" in out and (tmp_path / "saved.toml").is_file()


def test_viewer_renders_only_when_the_image_changes_and_toggles_help(xdisplay, tmp_path):
    """Also draws every panel section open (`expand`), so all of the panel's widget code runs."""
    script = """
        expand
        frames 3
        print
        frames 6
        set exposure 1.5
        set tone reinhard
        frames 2
        print
        set g 0.3
        frames 2
        print
        key F1
        frames 1
        print
        char ?
        frames 1
        print
        key TAB
        key RIGHT_BRACKET
        frames 2
        print
        key P
        frames 3
        set N 5
        key F5
        frames 2
        print
        quit
    """
    r = run_viewer(xdisplay, script, tmp_path, "halo", "--width", W, "--height", H, "--scale", 0.5,
                   "--size", f"{W + 360}x{H + 240}")
    assert_clean_exit(r)
    idle, display_only, g_changed, help_on, help_off, keys, reloaded = states(r.stdout)
    assert idle["renders"] == 1 and idle["size"] == [W // 2, H // 2]
    assert display_only["renders"] == 1 and display_only["frame"] >= idle["frame"] + 8  # exposure/tone: no re-render
    assert g_changed["renders"] == 2 and g_changed["g"] == 0.3
    assert help_on["help"] and not help_off["help"] and not idle["help"]
    assert keys["panel"] is False and keys["scale"] == pytest.approx(0.625) and keys["renders"] == 3
    assert (reloaded["N"], reloaded["g"]) == (ltsd.load_scene("halo").N, 0.9) and reloaded["renders"] == 5  # N=5 drawn, then F5: the file's values
    assert (tmp_path / "halo-001.png").is_file() and (tmp_path / "halo-001.toml").is_file()  # the P key
    lin = next(p for p in tmp_path.glob("halo-001.*") if p.suffix in (".exr", ".npy"))
    assert lin.stat().st_size > 0


def test_viewer_refines_at_rest_to_the_cli_render_and_answers_keys_while_refining(xdisplay, tmp_path):
    """Auto scale (llvmpipe): after an orbit drag the frame is coarse, at half the
    scene's N; at rest it refines, in bands, to the full-resolution frame at the scene's N,
    which must be `ltsd render` of the saved state (<= 1/255 in the PNG). Then a second drag,
    and while that refinement runs, a real key (XTest R: reset the view) must change the state
    before the refinement ends. The time from the key to the changed state is printed (a
    figure, not an assertion: this machine is shared)."""
    try:
        ctypes.CDLL("libXtst.so.6")
    except OSError:
        pytest.skip("libXtst.so.6 missing: the key during refinement needs XTest")
    w, h = 480, 270
    script = tmp_path / "script.txt"
    script.write_text("""
        watch on
        drag left 200 150 260 130 6
        frames 1
        print
        wait-refined 300
        print
        save s.toml
        grab img.png image
        drag left 260 130 200 150 6
        wait-refining 300
        print
    """)
    p = subprocess.Popen([sys.executable, "-m", "ltsd.cli", "view", "default", "--width", str(w), "--height", str(h), "--N", "32",
                          "--size", f"{w}x{h}", "--no-panel", "--script", str(script)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path, env=viewer_env(xdisplay))
    lines = []
    try:
        line = p.stdout.readline()
        assert "x11 window 0x" in line, line + p.stderr.read()
        wid = int(line.rsplit("0x", 1)[1], 16)
        while len(states("\n".join(lines))) < 3:
            ln = p.stdout.readline()
            assert ln, "".join(lines) + p.stderr.read()
            lines.append(ln.rstrip("\n"))
        sent = time.time()
        x_keys(xdisplay, wid, [[XK_R]])
        n_before = len(lines)
        while not any(ln.startswith("ltsd view: changed") for ln in lines[n_before:]):
            ln = p.stdout.readline()
            assert ln, "\n".join(lines) + p.stderr.read()
            lines.append(ln.rstrip("\n"))
        x_keys(xdisplay, wid, [[XK_ESCAPE]])
        out, err = p.communicate(timeout=120)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    r = subprocess.CompletedProcess(p.args, p.returncode, line + "\n".join(lines) + "\n" + out, err)
    assert_clean_exit(r)
    moving, rested, refining = states(r.stdout)
    assert not moving["refined"] and moving["on_screen"]["size"] != [w, h] and moving["on_screen"]["N"] == 16
    assert rested["refined"] and rested["on_screen"] == {"size": [w, h], "scale": 1.0, "N": 32, "airlight_scale": 1}
    assert not refining["refined"] and 0 < refining["refine"] < 1

    c = cli("render", "s.toml", "-o", "c.png", cwd=tmp_path)
    assert c.returncode == 0, c.stderr
    d = np.abs(png(tmp_path / "img.png") - png(tmp_path / "c.png"))
    assert d.shape == (h, w, 3) and d.max() <= 1, d.max()

    changed = [ln.split() for ln in lines[n_before:] if ln.startswith("ltsd view: changed")][0]
    t_changed, was_refining, fraction = float(changed[3]), changed[7] == "True", float(changed[8])
    assert was_refining and fraction < 1.0  # the key was taken while the refinement ran
    print(f"key -> changed state during refinement: {1000 * (t_changed - sent):.0f} ms (frame budget "
          f"250 ms, bands take half of it); refinement {100 * fraction:.0f}% done; full frame {rested['refine_ms']:.0f} ms")
