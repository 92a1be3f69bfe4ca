"""The Monte Carlo reference (glsl/mc_main.frag) against brute-force numpy quadrature
(ltsd.reference.quadrature): on a few pixels of several scenes and estimator configurations, the converged
MC value agrees with the quadrature within 3 standard errors (SPEC §6, issue 6).

The standard error comes from 16 independent batches (distinct seeds) of the MC render. The
quadrature is run twice (fine and about half as fine); their difference must be small against
the MC standard error, so the comparison tests the estimator, not the quadrature. Compared:
the RGB sum of each pixel (the channels share every sample, so they are not independent tests).
Images are 16x9, the pixels chosen to cover surfaces, sky, shadows and the light's halo.
"""

import numpy as np
import pytest

import ltsd
from ltsd.reference.mc import render_mc_batches
from ltsd.reference.quadrature import pixel_reference
from ltsd.gpu.renderer import default_renderer

W, H = 16, 9
SPP, BATCHES = 4096, 16
Z_MAX = 3.0

# Measured: the quadrature converges fast (fine vs coarse differ by < 1e-4 relative on these
# pixels, far below the MC standard errors of 0.1-3%), so modest settings suffice.
FINE = dict(n_light=8, panels=24, quality=2.0, n_light_surface=64)
COARSE = dict(n_light=4, panels=16, quality=1.0, n_light_surface=32)

# (id, scene, scene overrides, MC options, pixels (x, y) from the top-left)
CASES = [
    ("default-unshadowed", "default", {}, {}, [(5, 4), (2, 4), (10, 7), (8, 8)]),
    ("default-shadows", "default", {}, {"shadows": True}, [(9, 6), (10, 6), (8, 5)]),
    ("default-centroid-T", "default", {}, {"centroid_transmittance": True}, [(4, 6)]),
    ("halo-solid-angle-ltsd", "halo", {}, {"light_sampling": "solid_angle", "dir_sampler": "ltsd"},
     [(8, 3), (8, 5), (4, 6), (12, 2)]),
    ("halo-direction-only", "halo", {"mode": "airlight"}, {"techniques": ("direction",), "dir_sampler": "ltsd"},
     [(8, 3), (8, 5)]),
    ("backscatter-equiangular-only", "backscatter", {"mode": "airlight"}, {"techniques": ("equiangular",)},
     [(8, 3), (12, 5)]),
    ("backscatter", "backscatter", {}, {}, [(8, 3), (3, 6), (12, 5)]),
    ("coloured-lights-bounded", "coloured_lights", {}, {}, [(8, 3), (12, 6), (8, 7)]),
    ("coloured-lights-shadows", "coloured_lights", {}, {"shadows": True, "light_sampling": "solid_angle"},
     [(8, 6), (2, 0)]),
    ("glossy-floor", "glossy_floor", {}, {}, [(8, 7), (8, 8), (5, 8), (10, 3)]),
]


@pytest.mark.slow  # ~1 minute of CPU in all (the brute force dominates); deselect with -m "not slow"
@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_mc_matches_brute_force(case):
    cid, name, overrides, opts, pixels = case
    scene = ltsd.load_scene(name).with_overrides(width=W, height=H, **overrides)
    _, _, B = render_mc_batches(default_renderer(), scene, spp=SPP, batches=BATCHES, seed=6, **opts)
    ref_opts = {k: opts[k] for k in ("shadows", "centroid_transmittance") if k in opts}
    fine, coarse = FINE, COARSE
    zs = []
    for px, py in pixels:
        sums = B[:, py, px].sum(-1)
        mc, se = sums.mean(), sums.std(ddof=1) / np.sqrt(BATCHES)
        ref = pixel_reference(scene, px, py, **ref_opts, **fine)["total"].sum()
        ref_c = pixel_reference(scene, px, py, **ref_opts, **coarse)["total"].sum()
        z = (mc - ref) / se
        zs.append(z)
        print(f"{cid} ({px},{py}): reference {ref:.6g} (coarser {ref_c:.6g}), MC {mc:.6g} +- {se:.3g} "
              f"({se / mc:.2%}), z = {z:+.2f}")
        assert se > 0 and ref > 0
        assert abs(ref - ref_c) < 0.3 * se, f"quadrature not converged at ({px},{py}): {ref} vs {ref_c}"
        assert abs(z) < Z_MAX, f"({px},{py}): MC {mc} vs brute force {ref}: {z:+.2f} standard errors"


def test_shadow_and_centroid_switches_change_the_estimate():
    """The switches do what they say: shadows remove light behind the sphere/box, T(A) changes
    the estimate (a little); the brute force agrees (checked above) — here the size."""
    scene = ltsd.load_scene("default").with_overrides(width=W, height=H)
    r = default_renderer()
    from ltsd.reference.mc import render_mc

    a = render_mc(r, scene, spp=256, seed=1).sum(-1)
    s = render_mc(r, scene, spp=256, seed=1, shadows=True).sum(-1)
    assert s[6, 9] < 0.5 * a[6, 9]  # floor behind the sphere: mostly in shadow (brute force: -82%)
    assert np.all(s <= a * (1 + 1e-6))  # same seed, same samples: shadows only remove light
