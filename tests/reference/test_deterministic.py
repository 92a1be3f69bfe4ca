"""The deterministic whole-image references (ltsd.reference.deterministic; committed in
docs/accuracy_refs/deterministic/ by `ltsd ground-truth`) are accurate, shown three ways:

- they are what this code renders: a sample of pixels re-rendered at the committed orders matches
  the stored images (float32 storage);
- their quadrature has converged: a run with every order doubled (Orders.refined) agrees at the
  pixels where that is hardest (the brightest air-light: a g = 0.9 lobe looking into a light;
  the brightest surfaces: glossy reflections) and at random ones, to <= 0.05 % rel. RMSE.
  `ltsd ground-truth --check` measures the same at 64 pixels per scene (its record,
  docs/accuracy_refs/deterministic/refinement.json, is data: the command is the check);
- they agree with the converged Monte Carlo estimate of the same quantity (docs/accuracy_refs/mc/,
  256 spp in 8 batches; `ltsd ground-truth --mc`) within its standard error: per block of 6 x 8
  pixels, z = mean difference / its standard error must look like a standard normal sample
  (every |z| < 4.5: at 108 blocks a 4.5-sigma block has probability ~1e-3; rms z in [0.7, 1.4];
  |mean z| < 0.4, i.e. 4 standard errors of the mean of 108 z-scores).
"""


import numpy as np
import pytest

from ltsd.reference.deterministic import Orders, load_reference, reference_pixels
from ltsd.scene import shipped_scenes
from ltsd.studies.reference_accuracy import check_pixels, mc_block_z, reference_path, reference_scene, rel_rmse
from paths import REPO

DOCS = REPO / "docs" / "accuracy_refs"
REFS, MC = DOCS / "deterministic", DOCS / "mc"


@pytest.mark.parametrize("name", shipped_scenes())
def test_committed_reference_is_what_this_code_renders(name):
    scene = reference_scene(name)
    images = load_reference(reference_path(REFS, name), scene)
    pix = check_pixels(scene, images, 8, rng_seed=1)
    got = reference_pixels(scene, pix, Orders(**images["meta"]["orders"]), workers=1)
    for key in ("air", "surface", "air_centroid", "surface_centroid"):
        want = np.array([images[key][py, px] for px, py in pix])
        assert np.allclose(got[key], want, rtol=1e-6, atol=1e-9), (key, got[key], want)


@pytest.mark.slow
@pytest.mark.parametrize("name", shipped_scenes())
def test_reference_quadrature_has_converged(name):
    scene = reference_scene(name)
    images = load_reference(reference_path(REFS, name), scene)
    pix = check_pixels(scene, images, 4, rng_seed=2)
    fine = reference_pixels(scene, pix, Orders(**images["meta"]["orders"]).refined())
    base = {k: np.array([images[k][py, px] for px, py in pix]) for k in ("air", "surface")}
    e_air = rel_rmse(base["air"], fine["air"])
    e_all = rel_rmse(base["air"] + base["surface"], fine["air"] + fine["surface"])
    print(f"\n{name}: refined vs committed at {len(pix)} pixels: air {e_air:.2e}, whole {e_all:.2e}")
    assert e_air <= 5e-4 and e_all <= 5e-4


@pytest.mark.parametrize("name", shipped_scenes())
def test_reference_agrees_with_converged_monte_carlo(name):
    z = mc_block_z(name, REFS, MC)
    rms, mean = float(np.sqrt(np.mean(z ** 2))), float(z.mean())
    print(f"\n{name}: {z.size} blocks, max |z| {np.abs(z).max():.2f}, rms z {rms:.2f}, mean z {mean:+.2f}")
    assert np.all(np.abs(z) < 4.5)
    assert 0.7 <= rms <= 1.4 and abs(mean) < 0.4
