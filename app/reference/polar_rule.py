"""Brute-force integration over a light polygon's solid angle, in polar coordinates about an axis
(the HG peak, or a BRDF's lobe): the independent numerical reference that the LTSD table fits
(fit_tables) and the deterministic image reference (ltsd.reference.deterministic) rest on.

In the local frame the axis is +z; a direction is (sin t cos phi, sin t sin phi, cos t) and
d omega = sin t dt dphi. Azimuth runs over [0, 2 pi) in pieces between the vertex azimuths (and
their opposites), each split into panels graded toward both ends; per azimuth node the polar angle
runs over the polygon's exact extent [t0, t1], with t = w sinh(u) and Gauss-Legendre nodes in u,
which resolves a lobe of half-width ~ w about the axis. Nothing of the LTSD machinery is used.
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial.legendre import leggauss

from ltsd.maths.phase import hg
from ltsd.maths.polygon import to_local


def polar_grade(levels: int = 8, panels: int = 2) -> np.ndarray:
    """Panel ends in [0, 1]: `panels` equal panels, plus panels graded geometrically toward both
    ends down to 0.5 x 10^-levels (an edge passing close to the axis makes the extent change
    steeply right next to a vertex azimuth)."""
    e = 0.5 * 10.0 ** -np.arange(1, levels + 1)
    return np.unique(np.concatenate([np.linspace(0.0, 1.0, panels + 1), e, 1.0 - e]))


def polar_extent(Q, n_phi: int, grade=None):
    """Azimuth nodes about +z and, per node, the polar-angle interval the polygon covers.

    Q: (..., n, 3) convex planar polygons relative to the integration point, in the local frame.
    Returns phi, w_phi, t0, t1, each (..., M): nodes where the half-plane at phi misses the polygon
    carry w_phi = 0 (and t0 = t1 = 0), so every polygon gets the same node count M.

    The half-plane {r (cos t z + sin t e(phi))} meets the planar polygon in a segment; its end
    points are where the plane crosses the polygon's edges."""
    grade = polar_grade() if grade is None else np.asarray(grade, np.float64)
    Q = np.asarray(Q, np.float64)
    phi_v = np.arctan2(Q[..., 1], Q[..., 0])
    br = np.sort(np.mod(np.concatenate([phi_v, phi_v + np.pi], -1), 2 * np.pi), -1)
    lo, hi = br, np.concatenate([br[..., 1:], br[..., :1] + 2 * np.pi], -1)  # the last piece wraps
    pl = (lo[..., None] + (hi - lo)[..., None] * grade[:-1]).reshape(*lo.shape[:-1], -1)
    pr = (lo[..., None] + (hi - lo)[..., None] * grade[1:]).reshape(*lo.shape[:-1], -1)
    xg, wg = leggauss(n_phi)
    phi = (0.5 * (pl + pr)[..., None] + 0.5 * (pr - pl)[..., None] * xg).reshape(*pl.shape[:-1], -1)
    wphi = (0.5 * (pr - pl)[..., None] * wg).reshape(phi.shape)
    c, s = np.cos(phi)[..., None], np.sin(phi)[..., None]
    qx, qy, qz = (Q[..., None, :, k] for k in range(3))  # (..., 1, n)
    sv = -s * qx + c * qy  # signed distance of each vertex from the plane at phi
    ev = c * qx + s * qy  # component along e(phi)
    zv = np.broadcast_to(qz, sv.shape)
    sj, ej, zj = np.roll(sv, -1, -1), np.roll(ev, -1, -1), np.roll(zv, -1, -1)
    cross = sv * sj < 0.0
    t = np.where(cross, sv / np.where(cross, sv - sj, 1.0), 0.0)
    ang = np.concatenate([np.where(cross, np.arctan2(ev + t * (ej - ev), zv + t * (zj - zv)), np.nan),
                          np.where(sv == 0.0, np.arctan2(ev, zv), np.nan)], axis=-1)
    has = ~np.isnan(ang)
    valid = has.any(axis=-1)
    amin = np.where(valid, np.min(np.where(has, ang, np.inf), axis=-1), 0.0)
    amax = np.where(valid, np.max(np.where(has, ang, -np.inf), axis=-1), 0.0)
    wrap = amax - amin > np.pi  # the segment passes the -z axis: its arc runs amax -> amin + 2 pi
    a0 = np.where(wrap, amax, amin)
    a1 = np.where(wrap, amin + 2 * np.pi, amax)
    t0, t1 = np.clip(a0, 0.0, np.pi), np.clip(a1, 0.0, np.pi)  # the half-plane holds t in [0, pi]
    m = valid & (t1 > t0)
    return phi, np.where(m, wphi, 0.0), np.where(m, t0, 0.0), np.where(m, t1, 0.0)


def polar_rule(Q, width: float, n_phi: int, n_theta: int, grade=None, extent=None):
    """Directions and weights integrating over the solid angle of each polygon Q (..., n, 3):
    integral f(omega) d omega ~ sum_k w_k f(omega_k). width: the polar scale w of t = w sinh(u)
    (a lobe's half-width; large = plain Gauss in t); extent: polar_extent(Q, n_phi, grade) if
    already computed. Returns (omega (..., M * n_theta, 3) local, weights (..., M * n_theta))."""
    phi, wphi, t0, t1 = polar_extent(Q, n_phi, grade) if extent is None else extent
    xt, wt = leggauss(n_theta)
    u0, u1 = np.arcsinh(t0 / width), np.arcsinh(t1 / width)
    u = 0.5 * (u0 + u1)[..., None] + 0.5 * (u1 - u0)[..., None] * xt
    th = width * np.sinh(u)
    w = (wphi * 0.5 * (u1 - u0))[..., None] * wt * width * np.cosh(u) * np.sin(th)
    st = np.sin(th)
    omega = np.stack([st * np.cos(phi)[..., None], st * np.sin(phi)[..., None], np.cos(th)], -1)
    return omega.reshape(*phi.shape[:-1], -1, 3), w.reshape(*phi.shape[:-1], -1)


def hg_integral_reference(P_world, wo, g, *, n_phi: int = 16, n_theta: int = 64):
    """Brute-force numerical integral of HG over a light polygon: integral_A p(wo, wi) dwi.

    P_world: (n, 3) convex planar polygon relative to the medium point, world orientation; wo the
    unit direction toward the camera; g a scalar or a 1-D array (then an array is returned).
    The polar rule (polar_rule) about the HG peak direction (-wo for g >= 0, +wo for g < 0), in
    which the integrand p(cos t) sin t is rotationally symmetric, with w = max(1 - |g|, 1e-12) —
    which resolves the peak (half-width ~ (1 - |g|)) at any |g| < 1.

    Accuracy (measured; tests/maths/test_ltsd_table.py and the fit report re-measure it): relative
    error <= 1e-9 against a run with 2x the azimuth and 2.5x the polar nodes on 700 random
    polygons (tiny, huge, edge-on, straddling, vertex on the axis, the report's quads) at
    g in {0, 0.5, 0.9, 0.99, -0.999}; at g = 0 it equals the exact S/4pi to ~1e-9. Stated
    bound: 1e-8 relative for non-degenerate polygons and |g| <= 0.999.
    """
    P = to_local(P_world, wo)
    gs = np.atleast_1d(np.asarray(g, dtype=np.float64))
    if gs.ndim != 1 or np.any(np.abs(gs) >= 1.0):
        raise ValueError("g must be a scalar or 1-D array with |g| < 1")
    out = np.zeros(gs.shape)
    if len(P) < 3:
        return out if np.ndim(g) else 0.0
    extents = {}
    for k, gk in enumerate(gs):
        peak_down = bool(gk >= 0.0)  # mu = -wi.z: the g >= 0 peak is at wi = -wo; mirror it onto +z
        Q = P * np.array([1.0, 1.0, -1.0]) if peak_down else P
        if peak_down not in extents:
            extents[peak_down] = polar_extent(Q, n_phi)
        gam = abs(float(gk))
        omega, w = polar_rule(Q, max(1.0 - gam, 1e-12), n_phi, n_theta, extent=extents[peak_down])
        out[k] = float(np.sum(hg(omega[:, 2], gam) * w))
    return out if np.ndim(g) else float(out[0])
