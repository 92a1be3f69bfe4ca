"""render.airlight_scale (issue 14): the air-light at 1/s resolution, upsampled by the joint
bilateral filter of glsl/airlight_upsample.frag, surfaces at full resolution.

- GLSL twin: the upsampling pass against ltsd.maths.airlight_upsample.upsample_airlight on the renderer's own
  intermediate images (coarse air-light and guides, full-resolution surface term and guide).
- The coarse pass draws the centres of s x s pixel blocks: at a pixel that is the centre of its
  block (odd s has one; here s = 1 is the check) the camera rays agree, so the air-light at
  scale 1 equals the plain render bit for bit.
- A regression bound on the error it adds against the full-resolution render (measured figures:
  docs/performance.md), and mode "airlight" / "surface" keep their meaning."""

import numpy as np
import pytest

import ltsd
from ltsd.gpu.renderer import default_renderer
from ltsd.maths.airlight_upsample import upsample_airlight


def _gl_order(img):  # the renderer reads images top-down; the shader's textures are bottom-up
    return img[::-1]


@pytest.mark.parametrize("name,s", [("default", 2), ("default", 4), ("halo", 2), ("coloured_lights", 4)])
def test_upsample_pass_matches_numpy_twin(name, s):
    r = default_renderer()
    scene = ltsd.load_scene(name).with_overrides(width=90, height=51, N=8, airlight_scale=s)
    img = r.render(scene)
    # the passes' intermediate targets, as guided_target returns them while their size is unchanged
    _, (air, air_guide) = r.guided_target("airlight", -(-90 // s), -(-51 // s))
    _, (surface, guide) = r.guided_target("surface", 90, 51)

    def tex(t):
        return np.frombuffer(t.read(), np.float32).reshape(t.size[1], t.size[0], 4)

    ref = upsample_airlight(tex(air)[..., :3], tex(air_guide)[..., :3], tex(guide), tex(surface)[..., :3], s)
    assert air.size == (-(-90 // s), -(-51 // s))
    d = np.abs(_gl_order(img) - ref)
    tol = 1e-5 * np.abs(ref) + 1e-6 * ref.max()
    print(f"\n{name} s={s}: upsample pass vs numpy twin, max diff {d.max():.2e} (max value {ref.max():.3g})")
    assert np.all(d <= tol)


def test_scale_one_overrides_the_scenes_scale():
    """airlight_scale=1 on a scene that sets 2 is the plain render (and 2 is not: the override is
    what decides)."""
    plain = ltsd.load_scene("default").with_overrides(width=64, height=36, N=4)
    scaled = plain.with_overrides(airlight_scale=2)
    assert np.array_equal(ltsd.render(scaled, airlight_scale=1), ltsd.render(plain))
    assert not np.array_equal(ltsd.render(scaled), ltsd.render(plain))


@pytest.mark.parametrize("name", ["default", "backscatter"])
def test_scaled_airlight_error_regression_bound(name):
    """Regression check, not correctness: the error the scale-2 air-light adds against the
    full-resolution render (rel. RMSE over pixels x channels) stays at its measured level
    (measured: default 0.93 %, backscatter 0.32 % at 160x90, N = 8; bound 1.3x that)."""
    scene = ltsd.load_scene(name).with_overrides(width=160, height=90, N=8)
    full = ltsd.render(scene)
    half = ltsd.render(scene, airlight_scale=2)
    rel = np.sqrt(np.mean((half - full) ** 2)) / np.mean(full)
    print(f"\n{name}: airlight_scale 2 vs 1, rel. RMSE {rel:.3%}")
    assert rel < 1.3 * {"default": 0.0093, "backscatter": 0.0032}[name]


def test_modes_keep_their_meaning():
    scene = ltsd.load_scene("default").with_overrides(width=64, height=36, N=4, airlight_scale=2)
    full, air, surf = (ltsd.render(scene, mode=m) for m in ("full", "airlight", "surface"))
    assert np.allclose(full, air + surf, rtol=1e-5, atol=1e-7)
    assert not np.array_equal(full, ltsd.render(scene, airlight_scale=1))  # the scaled air-light path ran
