"""Volumetric shadows by the ratio estimator (issue 9, ltsd.reference.shadows).

- shadow-free scene: numerator and denominator take the same samples, so the ratio is exactly 1
  and the estimate equals the unshadowed LTSD image bit for bit (with and without the denoiser);
- shaft scene: the numerator never exceeds the denominator (same samples, occluded ones zeroed),
  and the ratio estimate converges to LTSD_term x (true shadowed / unshadowed) with the true
  ratio from the numpy quadrature (ltsd.reference.quadrature, shadows=True/False), within 4 jackknife
  standard errors on pixels in and at the edge of the shafts, for air-light and surface;
- the CLI: `ltsd render --shadows ratio`.
"""

import subprocess
import sys

import numpy as np
import pytest

from ltsd.reference.quadrature import pixel_reference
from ltsd.gpu.renderer import default_renderer
from ltsd.scene import load_scene
from ltsd.reference.shadows import RatioEstimator, joint_bilateral, safe_ratio

FINE = dict(n_light=8, panels=24, quality=2.0, n_light_surface=64)
COARSE = dict(n_light=4, panels=16, quality=1.0, n_light_surface=32)


@pytest.fixture(scope="module")
def r():
    return default_renderer()


def test_shadow_free_scene_equals_unshadowed_ltsd_exactly(r):
    s = load_scene("halo").with_overrides(width=32, height=18)
    e = RatioEstimator(r, s)
    e.add(4)
    e.add(3)
    for denoise in (False, True):
        q = e.ratios(denoise=denoise)
        for m in q:
            assert np.all(q[m] == 1.0), (m, denoise, q[m].min(), q[m].max())
        assert np.array_equal(e.image(denoise=denoise), r.render(s))
    assert np.any(e.den["airlight"] > 0) and np.any(e.den["surface"] > 0)


def test_samples_shared_numerator_never_exceeds_denominator(r):
    s = load_scene("shafts").with_overrides(width=32, height=18)
    e = RatioEstimator(r, s)
    e.add(4)
    for m in ("airlight", "surface"):
        assert np.all(e.num[m] <= e.den[m]), m
        q = e.ratios()[m]
        assert q.min() < 0.2 and np.mean(q < 0.99) > 0.2, m  # the scene has shadows in both terms


def test_safe_ratio_and_filter_basics():
    assert np.array_equal(safe_ratio(np.array([0.0, 1.0]), np.array([0.0, 2.0])), [1.0, 0.5])
    rng = np.random.default_rng(0)
    img = rng.random((9, 11, 3))
    const = np.full((9, 11, 3), 2.5)
    g = rng.random((9, 11))
    out_img, out_const = joint_bilateral([img, const], [g], radius=2)
    assert np.allclose(out_const, 2.5)
    assert out_img.std() < img.std()  # it smooths
    # a guide edge stops the filter: two flat halves stay apart
    step = np.zeros((9, 11, 1)); step[:, 6:] = 1.0
    gd = np.zeros((9, 11)); gd[:, 6:] = 10.0
    (f,) = joint_bilateral([step], [gd], radius=3, sigma_r=0.25)
    assert np.allclose(f, step, atol=1e-9)


# (term, pixel (x, y) from the top-left) at 16x9 on the shaft scene
PIXELS = [("air", "airlight", (7, 4)), ("air", "airlight", (4, 6)), ("air", "airlight", (9, 2)),
          ("surface", "surface", (3, 7)), ("surface", "surface", (8, 8)), ("surface", "surface", (1, 6))]


def test_ratio_converges_to_ltsd_times_true_visibility_ratio(r):
    s = load_scene("shafts").with_overrides(width=16, height=9)
    e = RatioEstimator(r, s, seed=7)
    B, per = 8, 64
    nums, dens = {m: [] for m in ("airlight", "surface")}, {m: [] for m in ("airlight", "surface")}
    for _ in range(B):
        before = {m: (e.num[m].copy(), e.den[m].copy()) for m in nums}
        e.add(per)
        for m in nums:
            nums[m].append(e.num[m] - before[m][0])
            dens[m].append(e.den[m] - before[m][1])
    for key, m, (px, py) in PIXELS:
        refs = {}
        for name, q in (("fine", FINE), ("coarse", COARSE)):
            sh = pixel_reference(s, px, py, shadows=True, **q)[key].sum()
            un = pixel_reference(s, px, py, shadows=False, **q)[key].sum()
            refs[name] = sh / un
        n = np.array([x[py, px].sum() for x in nums[m]])
        d = np.array([x[py, px].sum() for x in dens[m]])
        est = n.sum() / d.sum()
        jack = np.array([(n.sum() - n[i]) / (d.sum() - d[i]) for i in range(B)])
        se = np.sqrt((B - 1) / B * np.sum((jack - jack.mean()) ** 2))
        assert abs(refs["fine"] - refs["coarse"]) < 0.3 * se + 1e-4, (key, px, py, refs)
        assert 0.02 < refs["fine"] < 0.98, (key, px, py, refs)  # a partly shadowed pixel
        assert abs(est - refs["fine"]) < 4 * se, (key, px, py, est, refs["fine"], se)
        # the estimator's image at that pixel is the LTSD term times that ratio
        ltsd_term = e.ltsd[m][py, px].sum()
        img_term = (e.ltsd[m] * e.ratios()[m])[py, px].sum()
        assert img_term == pytest.approx(ltsd_term * est, rel=1e-3)


def test_cli_render_shadows_ratio(tmp_path):
    out = tmp_path / "s.npy"
    cmd = [sys.executable, "-m", "ltsd.cli", "render", "shafts", "--shadows", "ratio", "--spp", "2",
           "--width", "32", "--height", "18", "-o", str(out)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    img = np.load(out)
    assert img.shape == (18, 32, 3) and np.all(np.isfinite(img)) and img.max() > 0
    bad = subprocess.run(cmd[:-2] + ["--method", "mc", "-o", str(out)], capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "--shadows" in bad.stderr


def test_cli_compare_shadows_ratio(tmp_path):
    import json
    import os

    out = tmp_path / "cmp"
    cmd = [sys.executable, "-m", "ltsd.cli", "compare", "shafts", "--shadows", "ratio", "--width", "32", "--height", "18",
           "--spp", "32", "--batches", "2", "--ratio-spp", "4", "--out", str(out)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env={**os.environ, "LTSD_CACHE": str(tmp_path / "c")})
    assert p.returncode == 0, p.stderr
    fig = json.loads((out / "compare.json").read_text())
    e = fig["errors"]
    # the shaft scene is mostly shadow: the unshadowed LTSD is far off, the ratio estimate much closer
    assert e["ltsd_unshadowed"]["rel_rmse"] > 2.0 and e["ratio"]["rel_rmse"] < 0.5 * e["ltsd_unshadowed"]["rel_rmse"]
    assert (out / "compare.png").is_file() and (out / "ratio_denoised.npy").is_file()


def test_viewer_progress_channel_accumulates(r):
    from ltsd.reference.progress import ShadowProgress

    s = load_scene("shafts").with_overrides(width=32, height=18)
    p = ShadowProgress(denoise=False)
    assert p.mean() is None
    p.step(r, s)
    img = p.step(r, s)
    assert p.spp == p.est.spp >= 2 and p.steps == 2
    assert np.array_equal(img, p.est.image()) and np.array_equal(p.mean(), img)
    # independently of the estimator: shadows only remove light (each ratio is a sample subset over
    # the full set), and shafts is mostly shadow, so much of the image is darker than the LTSD's
    ltsd = r.render(s)
    assert np.all(img <= ltsd * (1 + 1e-4) + 1e-6) and (img < 0.9 * ltsd).mean() > 0.1
    p.reset()
    assert p.spp == 0 and p.est is None and p.mean() is None


def test_viewer_shadows_ratio_screenshot_equals_cli(xdisplay, tmp_path):
    import viewer_helpers as tv
    W, H = tv.W, tv.H
    script = """
        display mc
        wait-mc 4
        print
        screenshot m.npy
        quit
    """
    r = tv.run_viewer(xdisplay, script, tmp_path, "shafts", "--width", W, "--height", H, "--scale", 1,
                      "--size", f"{W}x{H}", "--no-panel", "--shadows", "ratio")
    tv.assert_clean_exit(r)
    (s1,) = tv.states(r.stdout)
    spp = s1["mc_spp"]
    assert spp >= 4
    c = subprocess.run([sys.executable, "-m", "ltsd.cli", "render", "shafts", "--width", str(W), "--height", str(H),
                        "--shadows", "ratio", "--spp", str(spp), "-o", "c.npy"], capture_output=True, text=True,
                       cwd=tmp_path, timeout=300)
    assert c.returncode == 0, c.stderr
    assert np.array_equal(np.load(tmp_path / "m.npy"), np.load(tmp_path / "c.npy"))


