"""Analytic shadows in the LTSD pass (render.shadows = "analytic"; SPEC §10, glsl/shadows.glsl).

- against the independent brute-force quadrature with shadow rays (ltsd.reference.quadrature,
  shadows=True) on pixels of a box floating under a light above a floor, in and around its
  shadow on the floor and in the fog: the shadow error fraction ||LTSD - ref|| / ||ref_unshadowed
  - ref|| (1.0 for an unshadowed image) and the relative error;
- a scene whose objects cannot shadow its light renders as the unshadowed pass does;
- two renders are identical bit for bit;
- the gauss rule's cut where a ray leaves the candidates' shadow span (GAUSS_CUTS): on shafts,
  against the committed deterministic shadowed reference, it brings the air-light within the
  acceptance line at N = 16 where the uncut rule is not;
- bad input: a box through a light's plane, a flag the method cannot honour.
"""

import subprocess
import sys

import numpy as np
import pytest

from ltsd.gpu.renderer import default_renderer
from ltsd.reference.quadrature import pixel_reference
from ltsd.reference.deterministic import load_reference
from ltsd.scene import SceneError, parse_scene
from ltsd.studies.reference_accuracy import DEFAULT_SHADOWED_REF_DIR, reference_path, reference_scene, rel_rmse
from ltsd.studies.shadow_cuts import UncutRenderer

FLOAT_BOX = {
    "camera": {"position": [0.0, 1.4, 4.0], "look_at": [0.0, 0.6, 0.0], "fov": 50.0},
    "medium": {"sigma_s": 0.3, "sigma_a": 0.02, "g": 0.4, "max_distance": 12.0},
    "render": {"width": 32, "height": 18, "N": 16},
    "lights": [{"rect": {"center": [0.0, 2.2, 0.0], "size": [1.0, 0.8], "normal": [0.0, -1.0, 0.0]}, "intensity": 10.0}],
    "objects": [{"type": "plane", "normal": [0.0, 1.0, 0.0], "point": [0.0, 0.0, 0.0], "material": {"albedo": 0.6, "roughness": 0.4}},
                {"type": "box", "center": [0.1, 1.2, 0.0], "size": [0.6, 0.1, 0.5], "material": {"albedo": 0.5}}],
}
REF = dict(n_light=12, panels=24, quality=2.0, n_light_surface=96)


def scene(raw=FLOAT_BOX, **over):
    return parse_scene(raw, "<float box>").with_overrides(**over)


@pytest.fixture(scope="module")
def r():
    return default_renderer()


def test_shadows_against_shadow_rays(r):
    """Shadow error fraction <= 0.15 and rel. error <= 2% on 10 pixels: the 5 that the shadow
    changes most (floor under the box, fog below it) and 5 others, at N = 16 (LTSD's own
    quadrature and fitted lobes are part of the error; the unshadowed image scores ~1.0)."""
    s = scene()
    img = {sh: r.render(s.with_overrides(shadows=sh)) for sh in ("none", "analytic")}
    change = np.abs(img["none"] - img["analytic"]).sum(-1)
    order = np.argsort(change.ravel())[::-1]
    picks = list(order[:5]) + list(order[len(order) // 4::len(order) // 5][:5])
    ref, bare, got, none = [], [], [], []
    for k in picks:
        py, px = divmod(int(k), s.width)
        ref.append(pixel_reference(s, px, py, shadows=True, **REF)["total"])
        bare.append(pixel_reference(s, px, py, shadows=False, **REF)["total"])
        got.append(img["analytic"][py, px])
        none.append(img["none"][py, px])
    ref, bare, got, none = map(np.asarray, (ref, bare, got, none))
    assert np.linalg.norm(bare - ref) > 0.2 * np.linalg.norm(ref), "the test pixels are not shadowed: it could not fail"
    fraction = np.linalg.norm(got - ref) / np.linalg.norm(bare - ref)
    fraction_none = np.linalg.norm(none - ref) / np.linalg.norm(bare - ref)
    rel = np.linalg.norm(got - ref) / np.linalg.norm(ref)
    print(f"\nshadow error fraction {fraction:.3f} (unshadowed LTSD {fraction_none:.3f}), rel. error {rel:.2%}")
    assert fraction <= 0.15 and rel <= 0.02


def test_objects_that_cannot_shadow_change_nothing(r):
    """Objects above a downward light, or beside and behind it, are culled: the image equals the
    unshadowed pass's to float32 rounding (the same sums, another program)."""
    raw = dict(FLOAT_BOX, objects=[
        {"type": "box", "center": [0.0, 3.0, 0.0], "size": [0.6, 0.4, 0.5], "material": {"albedo": 0.5}},
        {"type": "sphere", "center": [3.0, 2.6, -2.0], "radius": 0.3, "material": {"albedo": 0.5}}])
    s = scene(raw)
    a, b = r.render(s.with_overrides(shadows="none")), r.render(s.with_overrides(shadows="analytic"))
    assert np.max(np.abs(a - b)) <= 1e-6 * max(float(a.max()), 1e-6)


def test_deterministic(r):
    s = scene(shadows="analytic")
    assert np.array_equal(r.render(s), r.render(s))


def test_box_through_a_light_plane_is_refused(r):
    raw = dict(FLOAT_BOX, objects=[{"type": "box", "center": [2.0, 2.2, 0.0], "size": [0.5, 0.5, 0.5]}])
    s = scene(raw, shadows="analytic")
    with pytest.raises(SceneError, match=r"objects\[0\] \(box\) crosses the plane of lights\[0\]"):
        r.render(s)


def test_cli_refuses_analytic_with_mc(tmp_path):
    p = subprocess.run([sys.executable, "-m", "ltsd.cli", "render", "default", "--shadows", "analytic", "--method", "mc",
                        "-o", str(tmp_path / "x.png")], capture_output=True, text=True)
    assert p.returncode == 2 and "--shadows analytic works with --method ltsd" in p.stderr


def test_shadow_cut_resolves_the_shafts_air_light(r):
    """Measured: 0.89 % with the cut, 3.38 % without (the pixels that look through the window)."""
    scene = reference_scene("shafts", shadows="analytic").with_overrides(mode="airlight", N=16)
    ref = load_reference(reference_path(DEFAULT_SHADOWED_REF_DIR, "shafts"), reference_scene("shafts"), shadows=True)["air"]
    cut, uncut = (rel_rmse(x.render(scene), ref) for x in (r, UncutRenderer(r.ctx)))
    assert cut < 0.012 and uncut > 0.03, (cut, uncut)

