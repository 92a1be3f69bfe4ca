"""Phase function and samplers against independent references (quadrature, chi-square)."""

import numpy as np
import pytest
from scipy import integrate, stats

from ltsd.maths import ltsd as lt
from ltsd.maths import phase as ph


@pytest.mark.parametrize("g", [-0.99, -0.5, 0.0, 0.5, 0.99])
def test_hg_integrates_to_one(g):
    f = lambda mu: 2 * np.pi * ph.hg(mu, g)  # noqa: E731 — azimuth integrated out
    val, err = integrate.quad(f, -1, 1, points=[-1 + 1e-4, 1 - 1e-4], limit=500, epsabs=1e-13, epsrel=1e-12)
    assert val == pytest.approx(1.0, abs=1e-9)


def test_hg_convention_forward_peak():
    # g > 0: light keeps going forward, mu = dot(-wi, wo) = 1 is the peak.
    assert ph.hg(1.0, 0.9) > ph.hg(-1.0, 0.9)
    assert ph.hg(0.3, 0.0) == pytest.approx(1 / (4 * np.pi))


@pytest.mark.parametrize("alpha", [0.05, 0.3, 1.0, 2.5])
def test_ltc_eval_normalized(alpha):
    f = lambda th: 2 * np.pi * np.sin(th) * ph.ltc_eval(  # noqa: E731
        np.stack([np.sin(th), 0 * th, np.cos(th)], -1), alpha)
    val, _ = integrate.quad(f, 0, np.pi / 2, limit=400, epsabs=1e-12, epsrel=1e-10)
    assert val == pytest.approx(1.0, rel=1e-8)


def _chi_square(sampler, cdf_cos, n=1_000_000, bins_theta=16, bins_phi=8, seed=0):
    rng = np.random.default_rng(seed)
    w = sampler(rng.random((n, 2)))
    assert np.all(w[:, 2] >= 0) and np.allclose(np.linalg.norm(w, axis=1), 1.0)
    cos_edges = np.linspace(0, 1, bins_theta + 1)
    phi = np.mod(np.arctan2(w[:, 1], w[:, 0]), 2 * np.pi)
    counts, _, _ = np.histogram2d(w[:, 2], phi, bins=[cos_edges, np.linspace(0, 2 * np.pi, bins_phi + 1)])
    p_cos = np.diff(cdf_cos(cos_edges))  # probability of each cos-theta band
    expected = np.repeat(p_cos[:, None] / bins_phi, bins_phi, axis=1) * n
    return stats.chisquare(counts.ravel(), expected.ravel())


def test_sample_cosine_chi_square():
    # pdf cos/pi: density 2 c in c = cos theta, so P(cos theta <= c) = c^2
    res = _chi_square(ph.sample_cosine, lambda c: c * c)
    print(f"\ncosine sampler: chi2 = {res.statistic:.1f} (127 dof), p = {res.pvalue:.3f}")
    assert res.pvalue > 1e-3


def test_sample_inverse_cosine_chi_square():
    # pdf (1 - cos)/pi: density 2 (1 - c) in c = cos theta, so P(cos theta <= c) = 1 - (1 - c)^2
    res = _chi_square(ph.sample_inverse_cosine, lambda c: 1 - (1 - c) ** 2)
    print(f"\ninverse-cosine sampler: chi2 = {res.statistic:.1f} (127 dof), p = {res.pvalue:.3f}")
    assert res.pvalue > 1e-3


@pytest.mark.parametrize("sampler,pdf", [(ph.sample_cosine, ph.pdf_cosine), (ph.sample_inverse_cosine, ph.pdf_inverse_cosine)])
def test_pdfs_integrate_to_one(sampler, pdf):
    f = lambda th: 2 * np.pi * np.sin(th) * pdf(np.stack([np.sin(th), 0 * th, np.cos(th)], -1))  # noqa: E731
    val, _ = integrate.quad(f, 0, np.pi / 2)
    assert val == pytest.approx(1.0, rel=1e-10)


def test_split_form_factors_equal_the_clipped_parts():
    """The shader's edge-by-edge E of both hemispheres equals E of the explicitly split parts."""
    from ltsd.maths.polygon import solid_angle, split_at_horizon
    from polygon_cases import degenerate_polygons, polygon_family

    rng = np.random.default_rng(4)
    for P in polygon_family(seed=9, count=600) + degenerate_polygons():
        au, al = 10 ** rng.uniform(-1.5, 0.3, 2)
        up, low = split_at_horizon(P)
        Eu, El = lt.split_form_factors(P, au, al)
        assert Eu == pytest.approx(ph.ltc_form_factor(up, au), rel=1e-9, abs=1e-13)
        assert El == pytest.approx(ph.ltc_form_factor(low, al), rel=1e-9, abs=1e-13)
        params = np.array([[au, 0.3, 0.5], [al, 0.2, 0.7]])
        direct = 0.3 * solid_angle(up) + 0.5 * ph.ltc_form_factor(up, au) + 0.2 * solid_angle(low) + 0.7 * ph.ltc_form_factor(low, al)
        assert lt.ltsd_integral(P, params) == pytest.approx(direct, rel=1e-8, abs=1e-12)
