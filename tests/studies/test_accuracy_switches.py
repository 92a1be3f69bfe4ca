"""The accuracy switches beyond the paper (docs/accuracy.md).

- twins: the two-lobe peak table against its numpy twin (the switches on full pixels and on
  the air-light: tests/gpu/test_render.py);
- the peak table itself: structure, energy shares, and its polygon-integral accuracy against the
  brute-force HG integral (bounds from the measured table in fit_tables/reports/ltsd_peak.md);
- each switch's gain over the paper's rule on the scene built to stress it, and the defaults'
  together, against the committed deterministic references (docs/accuracy_refs/deterministic);
  the defaults' own errors are bounded and pinned on every scene by tests/studies/test_accuracy_pins.py.
"""


import numpy as np
import pytest

import ltsd
from ltsd.scene import ACCURACY_DEFAULTS, SceneError
from ltsd.scene.limits import PAPER
from paths import DOCS

W, H = 48, 27


def small(name, **kw):
    return ltsd.load_scene(name).with_overrides(width=W, height=H, **kw)


def test_scene_keys_and_defaults():
    s = ltsd.load_scene("default")
    assert (s.nodes, s.light_T, s.peak) == (ACCURACY_DEFAULTS["nodes"], ACCURACY_DEFAULTS["light_T"], ACCURACY_DEFAULTS["peak"])
    t = s.with_overrides(nodes="equiangular", light_T="mean-direction", peak="one")
    assert (t.nodes, t.light_T, t.peak) == ("equiangular", "mean-direction", "one")
    with pytest.raises(SceneError, match="light_T"):
        s.with_overrides(light_T="exact")


def test_compare_reference_key_ignores_ltsd_switches():
    """`ltsd compare --light-T ...` reuses the MC reference: the switches do not enter its key."""
    from ltsd.reference.mc import MCSettings
    from ltsd.reference.converged import reference_key
    from ltsd.reference.deterministic import reference_hash

    s = small("default")
    t = s.with_overrides(nodes="equiangular", light_T="fan-rule", peak="two", N=7)
    assert reference_key(s, MCSettings(), 64, 8, 1) == reference_key(t.with_overrides(N=s.N), MCSettings(), 64, 8, 1)
    assert reference_hash(s) == reference_hash(t)
    assert reference_key(s, MCSettings(), 64, 8, 1) != reference_key(s.with_overrides(g=0.3), MCSettings(), 64, 8, 1)


# --------------------------------------------------------------------------- the peak table

def test_peak_table_structure():
    from ltsd.fit_tables import ltsd_model as M
    from ltsd.maths.tables import load_peak
    from ltsd.maths.tables import load_ltsd

    pk, base = load_peak(), load_ltsd("affine")
    assert np.array_equal(pk.g, base.g)
    g_on = pk.meta["g_on"]
    assert 0.55 < g_on < 0.75
    two = np.abs(pk.g) >= g_on - 1e-12
    # below g_on: exactly the shipped rows and no second lobe
    assert np.array_equal(pk.rows[~two], base.rows[~two]) and np.all(pk.lobe2[~two, :, 1] == 0.0)
    # tail side unchanged everywhere; the peak side carries the second lobe above g_on
    for i in np.flatnonzero(two):
        peak = 1 if pk.g[i] > 0 else 0
        assert np.array_equal(pk.rows[i, 1 - peak], base.rows[i, 1 - peak]) and pk.lobe2[i, 1 - peak, 1] == 0.0
        alpha, a, b = pk.rows[i, peak]
        beta, c, _ = pk.lobe2[i, peak]
        assert beta < alpha and c > 0.0
        W_peak = M.hemisphere_energy(abs(float(pk.g[i])))[1]
        assert abs(2 * np.pi * a + b + c - W_peak) <= 1e-9  # exact energy share
    # mirror symmetry: the table at -g is the table at g with the hemispheres swapped
    assert np.allclose(pk.rows[::-1], pk.rows[:, ::-1]) and np.allclose(pk.lobe2[::-1], pk.lobe2[:, ::-1])


@pytest.mark.parametrize("g", [0.9, 0.95])
def test_peak_table_polygon_integrals(g):
    """Relative error of integral_A p over 120 quads of the fit report's family (brute-force HG
    reference). Measured on these quads: two lobes p95 2.4% / 3.2% and max 3.6% / 6.2% at g = 0.9
    / 0.95 (one lobe: p95 13% / 18%, max 26% / 41%). Bounds: p95 <= 3.5%, max <= 7%."""
    from ltsd.fit_tables import ltsd_validate as V
    from ltsd.fit_tables.ltsd_peak import total
    from ltsd.maths.tables import load_peak
    from ltsd.maths.tables import load_ltsd

    quads, _ = V.quad_family(2025, 120)
    prep = V.Prepared(quads)
    ref = V.references(quads, [g], progress=False)[:, 0]
    r2, l2 = load_peak().params(g)
    e2 = np.abs(total(prep, r2[0], r2[1, 1], [(r2[1, 0], r2[1, 2]), (l2[1, 0], l2[1, 1])]) - ref) / ref
    r1 = load_ltsd("affine").params(g)
    e1 = np.abs(total(prep, r1[0], r1[1, 1], [(r1[1, 0], r1[1, 2])]) - ref) / ref
    print(f"\ng = {g}: two lobes p95 {np.percentile(e2, 95):.2%} max {e2.max():.2%}; "
          f"one lobe p95 {np.percentile(e1, 95):.2%} max {e1.max():.2%}")
    assert np.percentile(e2, 95) <= 0.035 and e2.max() <= 0.07
    assert np.percentile(e1, 95) > 0.035  # the bound separates the two models


def test_peak_integral_twin_matches_closed_form_pieces():
    """ltsd_integral_peak_local = the shipped closed form plus c E(N^-1 A) on the peak side."""
    from ltsd.maths.ltsd_peak import ltsd_integral_peak_local
    from ltsd.maths.tables import load_peak
    from ltsd.maths.ltsd import ltsd_integral, split_form_factors
    from ltsd.maths.polygon import clip_to_upper, solid_angle

    rng = np.random.default_rng(5)
    rows, lobe2 = load_peak().params(0.9)
    for _ in range(50):
        c = rng.normal(size=3)
        c *= rng.uniform(0.5, 4.0) / np.linalg.norm(c)
        u, v = np.cross(c, rng.normal(size=3)), None
        u /= np.linalg.norm(u)
        v = np.cross(c / np.linalg.norm(c), u)
        P = np.array([c - u - v, c + u - v, c + u + v, c - u + v]) * 1.0
        if np.dot(np.cross(P[1] - P[0], P[2] - P[0]), -P[0]) < 0:
            P = P[::-1]
        S_u = solid_angle(clip_to_upper(P))
        S_l = max(solid_angle(P) - S_u, 0.0)
        E = split_form_factors(P, rows[0, 0], rows[1, 0])
        E2 = split_form_factors(P, lobe2[0, 0], lobe2[1, 0])
        # per hemisphere, clamped at 0 as the closed form is; g > 0: only the lower (peak) side
        # has a second lobe, so the upper part is the one-lobe closed form's
        up = max(rows[0, 1] * S_u + rows[0, 2] * E[0], 0.0)
        lo = max(rows[1, 1] * S_l + rows[1, 2] * E[1] + lobe2[1, 1] * E2[1], 0.0)
        assert lobe2[0, 1] == 0.0 and lobe2[1, 1] != 0.0
        assert up == pytest.approx(max(ltsd_integral(P, rows) - max(rows[1, 1] * S_l + rows[1, 2] * E[1], 0.0), 0.0), abs=1e-12)
        assert ltsd_integral_peak_local(P, rows, lobe2) == pytest.approx(up + lo, rel=1e-12, abs=1e-15)


# --------------------------------------------------------------------------- accuracy gains
# Against the committed deterministic references (96x54; no noise), each switch must keep its
# measured gain over the paper's rule on the scene built to stress it (whole image, N = 32 as in
# the paper, or N = 8 for the node rule), and the defaults together must keep theirs. Measured
# ratios (paper rel. RMSE / switch rel. RMSE) in the comments; bounds ~20 % below them.

REFS = DOCS / "accuracy_refs" / "deterministic"
GAINS = [
    # (scene, N, the options that differ from the paper's, bound on paper / switch)
    ("stress_big_light", 32, {"light_T": "fan-rule"}, 4.9),     # 10.2% -> 1.65%, 6.17
    ("stress_grazing", 32, {"light_T": "fan-rule"}, 5.3),       # 17.3% -> 2.58%, 6.68
    ("stress_dense", 32, {"nodes": "equiangular"}, 3.4),        # 3.13% -> 0.74%, 4.24
    ("halo", 32, {"peak": "two"}, 3.0),                         # 7.61% -> 1.99%, 3.82
    ("halo", 8, {"nodes": "gauss"}, 1.7),                       # 12.0% -> 5.71%, 2.11
    ("stress_halo_close", 32, dict(ACCURACY_DEFAULTS), 115.0),  # 6.19% -> 0.04%, 145
    ("stress_big_light", 32, dict(ACCURACY_DEFAULTS), 59.0),    # 10.2% -> 0.14%, 74
]


def whole_image_error(renderer, name, N, **switches):
    from ltsd.reference.deterministic import load_reference
    from ltsd.studies.reference_accuracy import reference_path, reference_scene, rel_rmse

    scene = reference_scene(name, N=N, **switches)
    ref = load_reference(reference_path(REFS, name), scene)
    return rel_rmse(renderer.render(scene), ref["air"] + ref["surface"])


@pytest.mark.parametrize("name,N,options,bound", GAINS, ids=[f"{n}-N{N}-{'+'.join(o.values())}" for n, N, o, _ in GAINS])
def test_switch_keeps_its_gain(name, N, options, bound):
    from ltsd.gpu.renderer import default_renderer

    r = default_renderer()
    paper = whole_image_error(r, name, N, **PAPER)
    new = whole_image_error(r, name, N, **{**PAPER, **options})
    ratio = paper / new
    print(f"\n{name} N={N} {options}: rel. RMSE {paper:.4f} (paper) -> {new:.4f}, ratio {ratio:.2f}")
    assert ratio >= bound
