"""The shadowed deterministic references (ltsd.reference.deterministic with shadows=True, SPEC
§10's ground truth; committed in docs/accuracy_refs/deterministic_shadowed/ by `ltsd
ground-truth --shadows`): every direction of the light rules weighted by the visibility of the
light point it aims at (quadrature.visible's shadow rays, the MC's convention). Shown four ways:

- the switch: off, nothing changes (the unshadowed references' hashes and images are what they
  were); on, it changes nothing where nothing occludes, blackens an umbra, and the visibility
  cull (occluder_candidates) gives the shadow rays' own answer;
- the committed images are what this code renders (a few pixels, float32 storage);
- their quadrature has converged: `ltsd ground-truth --shadows --check` re-renders 32 pixels per
  scene at doubled orders (the brightest air-light and surfaces, the strongest shadow edges by
  ground_truth.shadow_edges, random ones; pixels that see a light directly leave out their exact
  surface term) and records it in docs/accuracy_refs/deterministic_shadowed/refinement.json
  (that command is the check; its record is data, not a test): shadow_float, so far the one
  scene checked, is within 3e-3 rel. RMSE over all those pixels and over the edges alone. V is a
  step inside the light: the polar rule converges about as 1 / order there, so this is looser
  than the unshadowed 5e-4 (at Orders() the edges miss it:
  refinement_default_orders.json);
- they agree with shadowed Monte Carlo: committed 96 x 54 images (docs/accuracy_refs/mc_shadowed/,
  256 spp in 8 batches, `ltsd ground-truth --mc --shadows`) per block of 6 x 8 pixels, with the
  criteria of tests/reference/test_deterministic.py; and, rendered here, a few 3 x 3 blocks of a
  small shadow_float image against a fresh shadowed MC image (where the unshadowed reference is
  many standard errors off: the test sees shadows).
"""


import numpy as np
import pytest

from ltsd.reference import deterministic as det
from ltsd.reference.deterministic import SHADOW_ORDERS, Orders, load_reference, reference_hash, reference_pixels
from ltsd.reference.quadrature import visible
from ltsd.studies.reference_accuracy import (SHADOWED_SCENES, block_z, check_pixel_groups, light_seen, mc_block_z,
                                       reference_path, reference_scene, shadow_edges)
from paths import REPO

DOCS = REPO / "docs" / "accuracy_refs"
REFS, MC = DOCS / "deterministic_shadowed", DOCS / "mc_shadowed"

def committed(name):
    """name as a parameter, an expected failure while its reference is not written yet (about 50
    min on one core each: `ltsd ground-truth --shadows NAME`); strict, so a written one must pass."""
    if reference_path(REFS, name).is_file():
        return name
    return pytest.param(name, marks=pytest.mark.xfail(strict=True, reason="shadowed reference not written yet"))


SCENES = [committed(n) for n in SHADOWED_SCENES]


def test_switch_off_keeps_the_unshadowed_hashes_and_on_changes_them():
    scene = reference_scene("shafts")
    assert reference_hash(scene) == reference_hash(scene, False) != reference_hash(scene, True)
    # the committed unshadowed reference still loads; the shadowed loader refuses it
    load_reference(reference_path(DOCS / "deterministic", "shafts"), scene)
    from ltsd.errors import UserError

    with pytest.raises(UserError, match="--shadows"):
        load_reference(reference_path(DOCS / "deterministic", "shafts"), scene, shadows=True)


def test_shadows_change_nothing_where_nothing_occludes():
    """Two coplanar lights above a floor: no segment from the fog or the floor to a light point is
    blocked (the other light lies in the same plane), so the shadowed pixels are the unshadowed
    ones, bit for bit."""
    scene = reference_scene("stress_light_gap")
    pix = [(48, 10), (20, 30), (70, 45), (5, 52)]
    a = reference_pixels(scene, pix, Orders(), workers=1)
    b = reference_pixels(scene, pix, Orders(), workers=1, shadows=True)
    for k in a:
        assert np.array_equal(a[k], b[k]), k


def test_umbra_is_black_and_shadows_only_remove_light():
    """The floor straight under shadow_float's box sees none of the light (the box subtends
    ~0.2 rad there, the light ~0.15 rad behind it); beside the box the light is whole."""
    scene = reference_scene("shadow_float")
    n, v = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.6, 0.8])
    floor = next(i for i, o in enumerate(scene.objects) if o.type == "plane")
    under = det.surface(scene, np.array([0.1, 0.0, 0.0]), n, v, floor, SHADOW_ORDERS, shadows=True)
    lit = det.surface(scene, np.array([0.1, 0.0, 0.0]), n, v, floor, SHADOW_ORDERS)
    assert np.all(under == 0.0) and np.all(lit > 0.0)
    aside = [det.surface(scene, np.array([2.5, 0.0, 0.5]), n, v, floor, SHADOW_ORDERS, shadows=s) for s in (False, True)]
    assert np.array_equal(*aside)
    o, d = np.array([0.4, 1.3, 5.0]), np.array([-0.1, -0.3, -1.0]) / np.linalg.norm([-0.1, -0.3, -1.0])
    air = [det.airlight(scene, o, d, (0.0, 5.0), Orders(), shadows=s)[0] for s in (False, True)]
    assert np.all(air[1] < air[0]) and np.all(air[1] > 0.5 * air[0])  # the ray crosses the shadow volume


@pytest.mark.parametrize("name", ["shafts", "shadow_overlap", "shadow_plate"])
def test_visibility_cull_is_the_shadow_rays_answer(name):
    scene = reference_scene(name)
    rng = np.random.default_rng(3)
    lo, hi = np.array([-3.0, 0.01, -2.5]), np.array([3.0, 3.5, 4.0])
    X = lo + (hi - lo) * rng.random((60, 3))
    for light in scene.lights:
        omega = light.vertices[rng.integers(0, len(light.vertices), (60, 40))] - X[:, None]
        omega += 0.3 * rng.standard_normal(omega.shape)
        omega /= np.linalg.norm(omega, axis=-1, keepdims=True)
        valid = (omega @ light.normal) * ((light.vertices[0] - X) @ light.normal)[:, None] > 0
        V = det.visibility_toward_light(scene, light, X, omega, valid)
        r = np.abs(det.plane_distances(light, X, omega, valid))
        k, m = np.nonzero(valid)
        full = visible(scene, X[k], X[k] + r[k, m, None] * omega[k, m])
        assert np.array_equal(V[k, m], full.astype(float)) and np.all(V[~valid] == 0.0)
        assert full.any() and not full.all()  # the sample has blocked and unblocked rays


@pytest.mark.parametrize("name", SCENES)
def test_committed_shadowed_reference_is_what_this_code_renders(name):
    scene = reference_scene(name)
    images = load_reference(reference_path(REFS, name), scene, shadows=True)
    assert images["meta"]["shadows"] is True
    bare = load_reference(reference_path(DOCS / "deterministic", name), scene)
    groups = check_pixel_groups(scene, images, 4, rng_seed=1, edges=shadow_edges(images, bare, light_seen(scene)))
    pix = groups["edges"] + groups["random"]  # a shadow edge and a random pixel
    got = reference_pixels(scene, pix, Orders(**images["meta"]["orders"]), workers=1, shadows=True)
    for key in ("air", "surface", "air_centroid", "surface_centroid"):
        want = np.array([images[key][py, px] for px, py in pix])
        assert np.allclose(got[key], want, rtol=1e-6, atol=1e-9), (key, got[key], want)


@pytest.mark.parametrize("name", SCENES)
def test_shadowed_reference_agrees_with_shadowed_monte_carlo(name):
    z = mc_block_z(name, REFS, MC, shadows=True)
    rms, mean = float(np.sqrt(np.mean(z ** 2))), float(z.mean())
    print(f"\n{name} (shadowed): {z.size} blocks, max |z| {np.abs(z).max():.2f}, rms z {rms:.2f}, mean z {mean:+.2f}")
    assert np.all(np.abs(z) < 4.5)
    assert 0.7 <= rms <= 1.4 and abs(mean) < 0.4


LIVE_SIZE = (32, 18)
LIVE_BLOCKS = ((15, 12), (12, 11), (15, 8), (22, 5))  # top-left (px, py) of 3 x 3 blocks: see the test's docstring


def test_shadowed_reference_against_fresh_shadowed_monte_carlo():
    """shadow_float at 32 x 18, MC with shadow rays (1024 spp in 8 batches) against the shadowed
    reference on four 3 x 3 blocks: the floor's umbra (the shadowed image 0.2-0.7 of the
    unshadowed one) and penumbra (0.4-0.9), the shadow volume in the fog under the box (0.85-0.9),
    and lit fog and floor beside it (1). Each |z| < 4; and the unshadowed reference is > 8 standard
    errors off on the shadowed blocks (so the agreement is not trivial)."""
    from ltsd.gpu.renderer import default_renderer
    from ltsd.reference.converged import LUMA, converged_reference
    from ltsd.reference.mc import MCSettings

    scene = reference_scene("shadow_float").with_overrides(width=LIVE_SIZE[0], height=LIVE_SIZE[1])
    mc, se, _ = converged_reference(default_renderer(), scene, MCSettings(shadows=True), 1024, 8, use_cache=False)
    pix = [(x + i, y + j) for x, y in LIVE_BLOCKS for j in range(3) for i in range(3)]
    got = {s: reference_pixels(scene, pix, SHADOW_ORDERS if s else Orders(), workers=1, shadows=s) for s in (True, False)}
    idx = (np.array([p[1] for p in pix]), np.array([p[0] for p in pix]))
    m, s = np.asarray(mc, np.float64)[idx] @ LUMA, np.asarray(se, np.float64)[idx]

    def z(ref):
        return block_z(((ref["air"] + ref["surface"]) @ LUMA).reshape(-1, 9), m.reshape(-1, 9), s.reshape(-1, 9), (1, 9))[:, 0]

    z_sh, z_un = z(got[True]), z(got[False])
    print(f"\nblocks {LIVE_BLOCKS}: z shadowed {np.round(z_sh, 2)}, z unshadowed {np.round(z_un, 2)}")
    assert np.all(np.abs(z_sh) < 4.0)
    assert np.all(z_un[:3] > 8.0)
