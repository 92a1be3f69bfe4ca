"""Henyey-Greenstein phase function, the LTC lobe and the samplers (numpy twin of glsl/phase.glsl),
the LTSD integral of a world-oriented polygon with the table lookup (twin of ltsd_table.glsl's and
ltsd_peak.glsl's analytic_in_scatter; the closed form itself is ltsd.maths.ltsd), and the
brute-force HG reference over polygons. Conventions (SPEC §2): local frame z = wo;
scattering cosine mu = dot(-wi, wo) = -wi.z, so for g > 0 the HG peak is in the lower
hemisphere (z < 0).
"""

from __future__ import annotations

import numpy as np

from ltsd.maths.ltsd import ltsd_integral_local
from ltsd.maths.polygon import vector_form_factor


def hg(mu, g):
    """Henyey-Greenstein p(mu) = (1 - g^2) / (4 pi (1 + g^2 - 2 g mu)^(3/2)); integrates to 1."""
    mu = np.asarray(mu, dtype=np.float64)
    # 1 + g^2 - 2 g mu as (1 - |g|)^2 + 2 |g| (1 - sign(g) mu): no cancellation at the peak
    ag = np.abs(g)
    d = (1.0 - ag) ** 2 + 2.0 * ag * (1.0 - np.copysign(1.0, g) * mu)
    return (1.0 - g * g) / (4.0 * np.pi * d * np.sqrt(d))


def ltc_eval(w, alpha):
    """LTC density D_M(w) for M = diag(alpha, alpha, 1), base D_o = max(cos, 0)/pi; w unit (..., 3)."""
    w = np.asarray(w, dtype=np.float64)
    x, y, z = w[..., 0] / alpha, w[..., 1] / alpha, w[..., 2]
    l2 = x * x + y * y + z * z
    # D_o(M^-1 w / l) * |det M^-1| / l^3 with D_o = max(z/l, 0)/pi  ->  max(z, 0) / (pi alpha^2 l^4)
    return np.maximum(z, 0.0) / (np.pi * alpha * alpha * l2 * l2)


def transform_inv(P, alpha):
    """Apply M^-1 = diag(1/alpha, 1/alpha, 1) to polygon vertices."""
    return np.asarray(P, dtype=np.float64) * np.array([1.0 / alpha, 1.0 / alpha, 1.0])


def ltc_form_factor(P_upper, alpha) -> float:
    """E(M^-1 P) for a polygon already in the upper hemisphere: the integral of D_M over P."""
    if len(P_upper) < 3:
        return 0.0
    return abs(vector_form_factor(transform_inv(P_upper, alpha))[2])


def ltsd_integral(P, params_or_wo, g=None, form: str = "affine", peak: str | None = None) -> float:
    """Closed-form integral_A p over a light polygon; two call forms.

    - `ltsd_integral(P_local, params, form="affine")`: the GLSL twin, with explicit (2, 3)
      per-hemisphere parameters and the polygon already in the wo-frame;
    - `ltsd_integral(P_world, wo, g, form="affine", peak=None)`: world-oriented polygon relative
      to the medium point, parameters looked up in the shipped table exactly as the shader does
      (glsl analytic_in_scatter; with peak="two", the affine form's two-lobe peak table,
      glsl analytic_in_scatter_peak). peak=None: the renderer's default (render.peak).
    """
    if g is None or isinstance(g, str):
        return ltsd_integral_local(P, params_or_wo, g if isinstance(g, str) else form)
    from ltsd.maths.polygon import to_local
    from ltsd.scene import ACCURACY_DEFAULTS, PEAK_LOBES

    peak = ACCURACY_DEFAULTS["peak"] if peak is None else peak
    if peak not in PEAK_LOBES:
        raise ValueError(f"peak must be one of {PEAK_LOBES}, got {peak!r}")
    if peak == "two" and form == "affine":
        from ltsd.maths.ltsd_peak import ltsd_integral_peak_local
        from ltsd.maths.tables import load_peak

        rows, lobe2 = load_peak().params(g)
        return ltsd_integral_peak_local(to_local(P, params_or_wo), rows, lobe2)
    from ltsd.maths.tables import load_ltsd

    params = load_ltsd(form).params(g)
    # table rows are affine (paper-form tables store their affine equivalents), as in the shader
    return ltsd_integral_local(to_local(P, params_or_wo), params, "affine")


def _spherical(phi, cos_theta):
    sin_theta = np.sqrt(np.maximum(0.0, 1.0 - cos_theta * cos_theta))
    return np.stack([np.cos(phi) * sin_theta, np.sin(phi) * sin_theta, cos_theta], axis=-1)


def sample_cosine(u):
    """Cosine-weighted direction on the upper hemisphere from u in [0,1)^2 (..., 2) -> (..., 3)."""
    u = np.asarray(u, dtype=np.float64)
    return _spherical(2.0 * np.pi * u[..., 0], np.sqrt(1.0 - u[..., 1]))


def pdf_cosine(w):
    """Solid-angle pdf of sample_cosine: max(cos theta, 0) / pi."""
    return np.maximum(np.asarray(w, dtype=np.float64)[..., 2], 0.0) / np.pi


def sample_inverse_cosine(u):
    """Inverse-cosine distribution (supplement §1): phi = 2 pi u1, theta = acos(1 - sqrt(u2))."""
    u = np.asarray(u, dtype=np.float64)
    return _spherical(2.0 * np.pi * u[..., 0], 1.0 - np.sqrt(u[..., 1]))


def pdf_inverse_cosine(w):
    """Solid-angle pdf of sample_inverse_cosine on the upper hemisphere: (1 - cos theta) / pi."""
    z = np.asarray(w, dtype=np.float64)[..., 2]
    return np.where(z >= 0.0, (1.0 - z) / np.pi, 0.0)


# --------------------------------------------------------------------------- brute-force reference

def _polar_grade():
    e = 0.5 * 10.0 ** -np.arange(1, 9)
    return np.unique(np.concatenate([[0.0, 0.5, 1.0], e, 1.0 - e]))


_GRADE = _polar_grade()


def _polar_extent(Q, n_phi):
    """Azimuth nodes phi_k (weights wphi_k) about +z and, per node, the polar-angle interval
    [t0_k, t1_k] that the half-plane at phi_k cuts out of the polygon's spherical projection.

    The half-plane {r (cos t z + sin t e(phi))} meets the planar polygon in a segment; its end
    points are where the plane crosses the polygon's edges. Breakpoints at every vertex azimuth
    (and its opposite) make the extent smooth between them; each piece is split into panels
    graded geometrically toward both ends (down to 5e-9 of its width), since an edge passing
    close to the axis makes the extent change steeply right next to a vertex azimuth.
    """
    from numpy.polynomial.legendre import leggauss

    phi_v = np.arctan2(Q[:, 1], Q[:, 0])
    br = np.unique(np.concatenate([[0.0, 2 * np.pi], np.mod(np.concatenate([phi_v, phi_v + np.pi]), 2 * np.pi)]))
    lo, hi = br[:-1], br[1:]
    keep = hi - lo > 1e-15
    lo, hi = lo[keep], hi[keep]
    pl = (lo[:, None] + (hi - lo)[:, None] * _GRADE[None, :-1]).ravel()
    pr = (lo[:, None] + (hi - lo)[:, None] * _GRADE[None, 1:]).ravel()
    xg, wg = leggauss(n_phi)
    phi = ((0.5 * (pl + pr))[:, None] + 0.5 * (pr - pl)[:, None] * xg).ravel()
    wphi = (0.5 * (pr - pl)[:, None] * wg).ravel()
    c, s = np.cos(phi)[:, None], np.sin(phi)[:, None]
    sv = -s * Q[:, 0] + c * Q[:, 1]  # signed distance of each vertex from the plane at phi
    ev = c * Q[:, 0] + s * Q[:, 1]  # component along e(phi)
    zv = np.broadcast_to(Q[:, 2], sv.shape)
    sj, ej, zj = np.roll(sv, -1, 1), np.roll(ev, -1, 1), np.roll(zv, -1, 1)
    cross = sv * sj < 0.0
    t = np.where(cross, sv / np.where(cross, sv - sj, 1.0), 0.0)
    ang = np.concatenate([np.where(cross, np.arctan2(ev + t * (ej - ev), zv + t * (zj - zv)), np.nan),
                          np.where(sv == 0.0, np.arctan2(ev, zv), np.nan)], axis=1)
    has = ~np.isnan(ang)
    valid = has.any(axis=1)
    amin = np.where(valid, np.min(np.where(has, ang, np.inf), axis=1), 0.0)
    amax = np.where(valid, np.max(np.where(has, ang, -np.inf), axis=1), 0.0)
    wrap = amax - amin > np.pi  # the segment passes the -z axis: its arc runs amax -> amin + 2 pi
    a0 = np.where(wrap, amax, amin)
    a1 = np.where(wrap, amin + 2 * np.pi, amax)
    t0, t1 = np.clip(a0, 0.0, np.pi), np.clip(a1, 0.0, np.pi)  # the half-plane holds t in [0, pi]
    m = valid & (t1 > t0)
    return t0[m], t1[m], wphi[m]


def hg_integral_reference(P_world, wo, g, *, n_phi: int = 16, n_theta: int = 64):
    """Brute-force numerical integral of HG over a light polygon: integral_A p(wo, wi) dwi.

    P_world: (n, 3) convex planar polygon relative to the medium point, world orientation; wo the
    unit direction toward the camera; g a scalar or a 1-D array (then an array is returned).
    A 2-D tensor-product Gauss-Legendre quadrature in polar coordinates (t, phi) about the HG
    peak direction (-wo for g >= 0, +wo for g < 0), in which the integrand p(cos t) sin t is
    rotationally symmetric: phi over [0, 2 pi) in pieces between vertex azimuths (graded panels
    of n_phi nodes, see _polar_extent), t over the exact extent of the polygon at each phi with
    t = w sinh(u), w = max(1 - |g|, 1e-12), n_theta nodes in u — which resolves the peak (half-
    width ~ (1 - |g|)) at any |g| < 1. Nothing of the LTSD machinery is used.

    Accuracy (measured; tests/test_ltsd_table.py and the fit report re-measure it): relative
    error <= 1e-9 against a run with 2x the azimuth and 2.5x the polar nodes on 700 random
    polygons (tiny, huge, edge-on, straddling, vertex on the axis, the report's quads) at
    g in {0, 0.5, 0.9, 0.99, -0.999}; at g = 0 it equals the exact S/4pi to ~1e-9. Stated
    bound: 1e-8 relative for non-degenerate polygons and |g| <= 0.999.
    """
    from ltsd.maths.polygon import to_local

    P = to_local(P_world, wo)
    gs = np.atleast_1d(np.asarray(g, dtype=np.float64))
    if gs.ndim != 1 or np.any(np.abs(gs) >= 1.0):
        raise ValueError("g must be a scalar or 1-D array with |g| < 1")
    from numpy.polynomial.legendre import leggauss

    xt, wt = leggauss(n_theta)
    out = np.zeros(gs.shape)
    geometry = {}
    for k, gk in enumerate(gs):
        peak_down = bool(gk >= 0.0)  # mu = -wi.z: the g >= 0 peak is at wi = -wo; mirror it onto +z
        if peak_down not in geometry:
            Q = P * np.array([1.0, 1.0, -1.0]) if peak_down else P
            geometry[peak_down] = _polar_extent(Q, n_phi) if len(P) >= 3 else None
        geo = geometry[peak_down]
        if geo is None or len(geo[0]) == 0:
            continue
        t0, t1, wphi = geo
        gam = abs(float(gk))
        w = max(1.0 - gam, 1e-12)
        u0, u1 = np.arcsinh(t0 / w), np.arcsinh(t1 / w)
        u = (0.5 * (u0 + u1))[:, None] + 0.5 * (u1 - u0)[:, None] * xt
        th = w * np.sinh(u)
        inner = 0.5 * (u1 - u0) * np.sum(hg(np.cos(th), gam) * np.sin(th) * (w * np.cosh(u)) * wt, axis=1)
        out[k] = float(np.dot(inner, wphi))
    return out if np.ndim(g) else float(out[0])
