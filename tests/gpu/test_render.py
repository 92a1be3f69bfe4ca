"""The LTSD pass against its numpy twin, pixel by pixel (issue 5), not golden images.

Pixels are compared with numpy evaluations of the same quadrature, node rule and T(A) rule
(ltsd.maths.airlight): a twin test of the whole pass, not a correctness reference for those
rules. Those are checked independently: the node rules and the fan-rule T(A) against scipy's
adaptive quadrature and brute-force averages (tests/maths/test_node_rules.py), the whole images against
the deterministic references (tests/studies/test_accuracy_pins.py). The shader runs float32: measured,
2.3e-5 relative with g = 0 (where the test replaces the LTSD closed form by the exact isotropic
in-scatter S(A) / 4 pi) and 1.0e-4 to 2.1e-4 with the LTSD closed forms (relative to the pixel,
or to 1e-3 of the brightest); the bounds are about twice that."""

import copy

import numpy as np
import pytest

import ltsd
from ltsd.maths import airlight as al
from ltsd.maths.light_transmittance import light_transmittance_T
from ltsd.maths import raycast as rc
from ltsd.maths.polygon import solid_angle
from ltsd.scene import parse_scene
from ltsd.maths.camera import camera_ray

W, H = 48, 27
SCENES = ["default", "halo", "backscatter", "coloured_lights", "glossy_floor"]  # the showcase scenes


def small(name, **kw):
    return ltsd.load_scene(name).with_overrides(width=W, height=H, **kw)


def _isotropic_airlight(scene, px, py):
    """The scene's quadrature (ltsd.maths.airlight.quadrature_nodes) and T(A) rule with the exact
    isotropic in-scatter Le T(A) S(A) / (4 pi) in place of the LTSD closed form."""
    o, d = camera_ray(scene, W, H, px, py)
    h = rc.ray_cast(scene, o, d)
    iv = rc.medium_interval(scene, o, d, scene.medium.max_distance if h.kind == 0 else h.t)
    if iv[1] <= iv[0]:
        return np.zeros(3)
    acc = np.zeros(3)
    for L in scene.lights:
        for t, w in al.quadrature_nodes(o, d, iv, L, scene.N, scene.nodes):
            x = o + t * d
            if rc.light_reaches(L, x):
                acc += w * L.radiance * light_transmittance_T(scene, L, x, d, 0.0, rule=scene.light_T) \
                    * solid_angle(L.vertices - x) / (4 * np.pi) * rc.transmittance_ray(scene, iv, t)
    return scene.medium.sigma_s * acc


@pytest.mark.parametrize("name,nodes,light_T", [("default", "uniform", "centroid"), ("coloured_lights", "uniform", "centroid"),
                                               ("default", None, None), ("coloured_lights", "mis", "fan-rule")])
def test_isotropic_airlight_matches_exact_in_scatter(name, nodes, light_T):
    s = small(name, g=0.0, mode="airlight", N=12)
    s = s.with_overrides(nodes=nodes or s.nodes, light_T=light_T or s.light_T)
    img = ltsd.render(s)
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(12):
        px, py = int(rng.integers(W)), int(rng.integers(H))
        ref = _isotropic_airlight(s, px, py)
        if ref.max() > 1e-6:
            worst = max(worst, float(np.max(np.abs(img[py, px] / ref - 1))))
    print(f"\n{name}: g = 0 air-light vs exact S/(4 pi) quadrature: max rel. diff {worst:.2e}")
    assert worst <= 5e-5  # measured 2.1e-5 to 2.3e-5


def test_airlight_matches_numpy_algorithm1_on_many_pixels():
    rng = np.random.default_rng(2)
    worst, count = 0.0, 0
    for name, g in zip(SCENES, [0.5, 0.9, -0.6, 0.4, 0.7]):
        s = small(name, mode="airlight", N=8, g=g)
        img = ltsd.render(s)
        for _ in range(11):
            px, py = int(rng.integers(W)), int(rng.integers(H))
            ref = al.pixel(s, px, py)[0]
            if ref.max() > 1e-7:
                worst = max(worst, float(np.max(np.abs(img[py, px] - ref) / np.maximum(ref, 1e-3 * ref.max()))))
                count += 1
    print(f"\nair-light vs numpy Algorithm 1 on {count} pixels of {len(SCENES)} scenes: max rel. diff {worst:.2e}")
    assert count >= 50 and worst <= 4e-4  # measured 1.8e-4


@pytest.mark.parametrize("nodes,light_T,peak,tol", [
    ("equiangular", "centroid", "one", 4e-4),  # measured 1.6e-4
    ("mis", "centroid", "one", 5e-4),  # measured 2.1e-4
    # The mean direction is the normalized vector form factor: near a light's plane (seen edge-on)
    # float32 cancellation in that edge sum limits the shader there (measured 7.2e-3).
    ("uniform", "mean-direction", "one", 1.5e-2),
    ("uniform", "fan-rule", "one", 3e-4),  # no vector form factor: well conditioned (measured 1.3e-4)
    ("uniform", "centroid", "two", 3e-4),  # two-lobe peak table (measured 1.3e-4)
])
def test_accuracy_switches_match_numpy(nodes, light_T, peak, tol):
    from ltsd.gpu.renderer import default_renderer

    rng = np.random.default_rng(3)
    worst, count = 0.0, 0
    for name, g in zip(["default", "halo", "coloured_lights", "stress_big_light"], [0.5, 0.9, 0.4, 0.3]):
        s = small(name, mode="airlight", N=8, g=g)
        img = default_renderer().render(s, nodes=nodes, light_T=light_T, peak=peak)
        for _ in range(13):
            px, py = int(rng.integers(W)), int(rng.integers(H))
            ref = al.pixel(s, px, py, nodes=nodes, light_T=light_T, peak=peak)[0]
            if ref.max() > 1e-7:
                worst = max(worst, float(np.max(np.abs(img[py, px] - ref) / np.maximum(ref, 1e-3 * ref.max()))))
                count += 1
    print(f"\nnodes={nodes}, light_T={light_T}, peak={peak}: {count} pixels, max rel. diff vs numpy twin {worst:.2e}")
    assert count >= 40 and worst <= tol


@pytest.mark.parametrize("light_T", ["centroid", "fan-rule"])
def test_full_pixels_match_numpy_twin_with_ltc_surfaces(light_T):
    """Air-light + T(0, t_s) x LTC surface shading (diffuse + GGX) against the numpy twins, with
    the paper's T(A) and with the fan rule (phase-weighted in the medium, cosine-weighted on
    surfaces)."""
    rng = np.random.default_rng(5)
    worst, count = 0.0, 0
    for name in ["default", "glossy_floor", "coloured_lights", "stress_big_light"]:
        s = small(name, N=6, light_T=light_T)
        img = ltsd.render(s)
        for _ in range(14):
            px, py = int(rng.integers(W)), int(rng.integers(H))
            ref = al.pixel_total(s, px, py)
            if ref.max() > 1e-7:
                worst = max(worst, float(np.max(np.abs(img[py, px] - ref) / np.maximum(ref, 1e-3 * ref.max()))))
                count += 1
    print(f"\nfull pixels (T(A) {light_T}) vs numpy twins on {count} pixels: max rel. diff {worst:.2e}")
    assert count >= 30 and worst <= 2e-4  # measured 9.8e-5


def test_no_scattering_no_airlight():
    img = ltsd.render(small("default", mode="airlight", **{"medium.sigma_s": 0.0}))
    assert np.all(img == 0.0)


def test_radiance_is_linear_in_le():
    s = small("coloured_lights")
    raw = copy.deepcopy(s.raw)
    for L in raw["lights"]:
        L["intensity"] = L.get("intensity", 1.0) * 3.0
    a, b = ltsd.render(s), ltsd.render(parse_scene(raw))
    assert np.allclose(b, 3.0 * a, rtol=2e-5, atol=1e-7)


def _mirror_x(raw):
    """Mirror the scene through x = 0 (and the camera with it): the image mirrors left-right."""
    raw = copy.deepcopy(raw)
    flip = lambda v: [-v[0], v[1], v[2]]  # noqa: E731
    for k in ("position", "look_at", "up"):
        if k in raw["camera"]:
            raw["camera"][k] = flip(raw["camera"][k])
    for L in raw["lights"]:
        if "vertices" in L:
            L["vertices"] = [flip(v) for v in reversed(L["vertices"])]  # reflection reverses winding
        else:
            r = L["rect"]
            r["center"], r["normal"] = flip(r["center"]), flip(r["normal"])
            if "up" in r:
                r["up"] = flip(r["up"])
    for o in raw.get("objects", []):
        for k in ("center", "point", "normal"):
            if k in o:
                o[k] = flip(o[k])
        if "rotation" in o:
            rx, ry, rz = o["rotation"]
            o["rotation"] = [rx, -ry, -rz]
        if "min" in o:
            o["min"], o["max"] = [-o["max"][0], *o["min"][1:]], [-o["min"][0], *o["max"][1:]]
    if "box" in raw.get("medium", {}):
        b = raw["medium"]["box"]
        b["min"], b["max"] = [-b["max"][0], *b["min"][1:]], [-b["min"][0], *b["max"][1:]]
    return raw


@pytest.mark.parametrize("name", ["default", "coloured_lights"])
def test_mirrored_scene_renders_mirrored_image(name):
    s = small(name)
    a = ltsd.render(s)
    b = ltsd.render(parse_scene(_mirror_x(s.raw)))
    # The camera's `up` flips too, so only its left-right handedness changes: mirror columns.
    err = np.abs(b[:, ::-1] - a).max() / a.max()
    print(f"\n{name}: mirrored render vs mirrored image: max diff {err:.1e} of the image maximum")
    assert err < 1e-3


def test_point_behind_one_sided_light_receives_nothing():
    raw = {
        "camera": {"position": [0, 0, 5], "look_at": [0, 0, 0]},
        "medium": {"sigma_s": 0.5, "g": 0.3, "box": {"min": [-10, -10, -10], "max": [10, 10, 0]}},
        # the light at z = 0.5 faces +z, away from the whole medium box (z <= 0)
        "lights": [{"rect": {"center": [0, 0, 0.5], "size": [2, 2], "normal": [0, 0, 1]}, "intensity": 50}],
        "objects": [{"type": "plane", "normal": [0, 0, 1], "point": [0, 0, -3]}],
        "render": {"width": 32, "height": 24, "N": 8},
    }
    img = ltsd.render(parse_scene(raw))
    # every camera ray first crosses the light plane from its emitting side: pixels that see the
    # light's face see Le (attenuated by nothing); all others get no fog or floor light at all
    lit = img.max(axis=2) > 0
    assert lit.any()
    raw["lights"][0]["two_sided"] = True
    img2 = ltsd.render(parse_scene(raw))
    assert (img2.max(axis=2) > 0).sum() > lit.sum()  # now the fog and the floor behind are lit
    raw["lights"][0]["two_sided"] = False
    raw["camera"] = {"position": [0, 0, -1], "look_at": [0, 0, -3]}  # inside the fog, behind the light
    assert np.all(ltsd.render(parse_scene(raw)) == 0.0)
