"""Brute-force references for GGX over polygons and the hemisphere (what the LTC fit and its tests
are measured against): directional moments by a quadrature in visible-normal space, and the
polygon integral of f_r cos by an adaptive, bisection-refined cubature over spherical triangles."""

from __future__ import annotations

import numpy as np

from ltsd.maths.brdf import COS_MIN, ggx_alpha, ggx_brdf_cos, sample_vndf, view_vector
from ltsd.maths.polygon import clip_to_upper, faces_origin, polygon_normal


def _moment_rule(n_phi=128, order=8):
    """(u (k, 2), w (k,)) on [0,1)^2 for VNDF-space integrals: midpoint in u2 (periodic) and, in
    u1, the substitution 1 - u1 = exp(-tau) with composite Gauss-Legendre in tau. GGX's heavy
    tail lives in a sliver 1 - u1 < ~alpha^2 that a uniform rule would not resolve."""
    x, w = np.polynomial.legendre.leggauss(order)
    edges = np.concatenate([np.linspace(0.0, 8.0, 81), np.linspace(8.0, 48.0, 21)[1:]])
    a, b = edges[:-1, None], edges[1:, None]
    tau = (0.5 * (b - a) * x + 0.5 * (a + b)).ravel()
    wt = (0.5 * (b - a) * w).ravel() * np.exp(-tau)
    u1 = -np.expm1(-tau)
    u2 = (np.arange(n_phi) + 0.5) / n_phi
    U1, U2 = np.meshgrid(u1, u2, indexing="ij")
    W = np.repeat(wt, n_phi) / n_phi
    return np.stack([U1.ravel(), U2.ravel()], -1), W


_MOMENT_RULE = None


def directional_moments(cos_theta_v, roughness):
    """(A, B, mean direction) of f_r cos over the hemisphere, by a quadrature in VNDF space.

    A = integral f_r cos (F = 1), B = integral f_r cos (1 - v.h)^5, mean = integral l f_r cos / A.
    The VNDF weight G2/G1 is smooth and vanishes at the horizon; see _moment_rule."""
    global _MOMENT_RULE
    if _MOMENT_RULE is None:
        _MOMENT_RULE = _moment_rule()
    u, wq = _MOMENT_RULE
    v = view_vector(max(float(cos_theta_v), COS_MIN))
    alpha = float(ggx_alpha(roughness))
    l, w = sample_vndf(u, v, alpha)
    w = w * wq
    h = l + v
    h /= np.maximum(np.linalg.norm(h, axis=-1, keepdims=True), 1e-300)
    vh = np.clip(h @ v, 0.0, 1.0)
    A = w.sum()
    B = (w * (1.0 - vh) ** 5).sum()
    mean = (w[:, None] * l).sum(0) / A
    return float(A), float(B), mean


# --------------------------------------------------------------------------------------------
# Brute-force polygon integral of f_r cos (the reference)

# collapsed (Duffy) Gauss-Legendre rule on a triangle (p0, p1, p2): points concentrate at p0
_GL_X, _GL_W = np.polynomial.legendre.leggauss(4)
_GL_X = 0.5 * (_GL_X + 1.0)
_GL_W = 0.5 * _GL_W
_TU, _TW = np.meshgrid(_GL_X, _GL_X, indexing="ij")
_TU, _TW = _TU.ravel(), _TW.ravel()
_TWT = np.outer(_GL_W, _GL_W).ravel() * _TU  # includes the Duffy Jacobian u


def _unit_tris(T):
    """Vertices pushed to the unit sphere: the cone (the set of directions) is unchanged, and
    the plane through unit vertices keeps dw = |h| dA / r^3 mild (r in [~0.5, 1])."""
    return T / np.linalg.norm(T, axis=-1, keepdims=True)


def _tri_rule(T, integrand):
    """Estimates of integral over the solid angle (cone) of planar triangles T (k, 3, 3), unit
    vertices, p0 first: on the triangle's plane at distance h, dw = |h| / |y|^3 dA."""
    p0, p1, p2 = T[:, 0], T[:, 1], T[:, 2]
    e1, e2 = p1 - p0, p2 - p1
    cr = np.cross(e1, e2)
    twice_area = np.linalg.norm(cr, axis=-1)
    h = np.abs(np.sum(cr * p0, axis=-1))  # = |h| * twice_area
    y = p0[:, None] + _TU[None, :, None] * e1[:, None] + (_TU * _TW)[None, :, None] * e2[:, None]
    r = np.linalg.norm(y, axis=-1)
    l = y / r[..., None]
    g = integrand(l)  # (k, q)
    return h * np.sum(g * _TWT / r ** 3, axis=-1)


def _bisect(T):
    """Longest-edge bisection: (k, 2, 3, 3) children with unit vertices, and (k, 2) flags telling
    which children keep p0 as their first vertex. Unlike a 1 -> 4 midpoint split it does not
    preserve slivers: their long edges are cut first, so aspect ratios stay bounded."""
    p0, p1, p2 = T[:, 0], T[:, 1], T[:, 2]
    L0 = np.sum((p2 - p1) ** 2, -1)  # opposite p0
    L1 = np.sum((p0 - p2) ** 2, -1)
    L2 = np.sum((p1 - p0) ** 2, -1)
    c0 = (L0 >= L1) & (L0 >= L2)
    c1 = ~c0 & (L1 >= L2)
    s = lambda m: m[:, None]  # noqa: E731
    m0, m1, m2 = 0.5 * (p1 + p2), 0.5 * (p2 + p0), 0.5 * (p0 + p1)
    a = np.where(s(c0)[..., None], np.stack([p0, p1, m0], 1),
                 np.where(s(c1)[..., None], np.stack([p0, p1, m1], 1), np.stack([p0, m2, p2], 1)))
    b = np.where(s(c0)[..., None], np.stack([p0, m0, p2], 1),
                 np.where(s(c1)[..., None], np.stack([m1, p1, p2], 1), np.stack([m2, p1, p2], 1)))
    C = _unit_tris(np.stack([a, b], 1))
    keeps = np.stack([np.ones_like(c0), c0], 1)
    return C, keeps


def _refine(T):
    """Two rounds of longest-edge bisection: (k, 4, 3, 3) grandchildren and their (k, 4) flags."""
    C1, k1 = _bisect(T)
    C2, k2 = _bisect(C1.reshape(-1, 3, 3))
    k = len(T)
    return C2.reshape(k, 4, 3, 3), (k1[:, :, None] & k2.reshape(k, 2, 2)).reshape(k, 4)


def _closest_point_in_polygon(Q, c, nrm):
    """Closest point to c (in the polygon's plane) of the convex planar polygon Q."""
    E = np.roll(Q, -1, axis=0) - Q
    if np.all(np.cross(E, c - Q) @ nrm >= 0.0):
        return c
    best, bd = Q[0], np.inf
    for a, e in zip(Q, E):
        ee = e @ e
        t = 0.0 if ee == 0 else np.clip((c - a) @ e / ee, 0.0, 1.0)
        q = a + t * e
        d = np.linalg.norm(q - c)
        if d < bd:
            best, bd = q, d
    return best


def _fan(P, peak):
    """Upper part of P as a fan of triangles (unit vertices, apex first) around the point of P
    nearest the direction `peak`."""
    Q = clip_to_upper(P)
    if len(Q) < 3:
        return None
    N = polygon_normal(Q)
    nn = np.linalg.norm(N)
    if nn == 0.0:
        return None
    nrm = N / nn
    h = float(nrm @ Q.mean(0))
    if h == 0.0:
        return None  # seen edge-on: no solid angle
    if h < 0.0:
        nrm, h = -nrm, -h
    den = float(nrm @ peak)
    if den > 0.0:
        apex = _closest_point_in_polygon(Q if N @ nrm > 0 else Q[::-1], (h / den) * peak, nrm)
    else:
        apex = Q[int(np.argmax((Q / np.linalg.norm(Q, axis=1, keepdims=True)) @ peak))]
    apex = apex - (nrm @ apex - h) * nrm  # exactly in the plane
    tris = []
    for i in range(len(Q)):
        a, b = Q[i], Q[(i + 1) % len(Q)]
        if np.linalg.norm(np.cross(a - apex, b - apex)) > 1e-12 * np.linalg.norm(b - a) * (np.linalg.norm(a - apex) + np.linalg.norm(b - apex)):
            tris.append([apex, a, b])
    if not tris:
        return None
    T = _unit_tris(np.array(tris))
    return T[np.linalg.norm(np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 1]), axis=-1) > 0]


def integrate_polygons(polys, integrand_factory, peaks, widths=None, *, rtol=1e-7, max_level=60,
                       max_tris=4_000_000, groups=None):
    """Adaptive integral over the solid angle of each polygon's upper (z >= 0) part.

    integrand_factory(idx) -> callable(l (k, q, 3)) for triangles of the polygons idx (k,).
    The polygon is fanned around its point nearest the direction peaks[i] (the integrand's peak);
    triangles are split in 4 by two rounds of longest-edge bisection (no slivers survive) until
    the children's sum agrees with the parent's estimate
    within rtol x the polygon's running total. A triangle touching the peak is refined at least
    until it is smaller than widths[i] (radians; the peak's width), so a narrow peak cannot be
    missed by both estimates alike. With `groups` (an int per polygon), the tolerance is relative
    to the running total of the polygon's group instead (polygons tiling one domain)."""
    groups = np.arange(len(polys)) if groups is None else np.asarray(groups, dtype=int)
    tris, owner = [], []
    for i, P in enumerate(polys):
        T = _fan(np.asarray(P, dtype=np.float64), np.asarray(peaks[i], dtype=np.float64))
        if T is None or len(T) == 0:
            continue
        tris.append(T)
        owner.append(np.full(len(T), i))
    total = np.zeros(len(polys))
    if not tris:
        return total
    widths = np.zeros(len(polys)) if widths is None else np.broadcast_to(np.asarray(widths, dtype=np.float64), (len(polys),))
    T = np.concatenate(tris)
    own = np.concatenate(owner)
    apex = widths[own] > 0  # p0 is the point nearest the peak (refined to the peak width)
    est = _tri_rule(T, integrand_factory(own))
    for level in range(max_level):
        C, keeps = _refine(T)
        C = C.reshape(-1, 3, 3)
        own2 = np.repeat(own, 4)
        cest = _tri_rule(C, integrand_factory(own2)).reshape(-1, 4)
        csum = cest.sum(1)
        running = total + np.bincount(own, weights=csum, minlength=len(polys))
        running = np.bincount(groups, weights=running, minlength=groups.max() + 1)[groups]
        err = np.abs(csum - est)
        size = np.max(np.linalg.norm(T - np.roll(T, 1, axis=1), axis=-1), axis=-1)
        small = ~apex | (size < widths[own])
        done = ((err <= rtol * np.abs(running[own])) & small) | (level == max_level - 1) | (len(C) > max_tris)
        total += np.bincount(own[done], weights=csum[done], minlength=len(polys))
        keep = np.repeat(~done, 4)
        if not keep.any():
            break
        T, own, est = C[keep], own2[keep], cest.reshape(-1)[keep]
        apex = (np.repeat(apex, 4) & keeps.reshape(-1))[keep]
    return total


def ggx_polygon_reference(P_local, cos_theta_v, roughness, f0=None, *, two_sided=True, rtol=1e-7, groups=None):
    """Brute-force integral over the polygon's directions of f_r cos (F = 1, or Schlick f0).

    Adaptive cubature over the directions of the polygon clipped to z >= 0: the polygon is
    fanned around its point nearest the mirror direction (the peak), each triangle is taken on
    the plane through its unit vertices (dw = |h| dA / r^3) and split in 4 by two longest-edge
    bisections, with a collapsed 4x4 Gauss-Legendre rule, until the parent and children
    estimates agree within rtol of the running total; triangles touching the peak are refined
    at least to 1/8 of the lobe's width, and near grazing incidence the integration runs in a
    space stretched across the plane of incidence by min(1/cos, 1/alpha), where the lobe is
    round. Accuracy, measured (tests/maths/test_ltc.py): relative error <= 3e-8 against the analytic
    E for a cosine integrand over 400 random polygons; the albedo from the five faces of a half
    cube agrees with an independent VNDF-space quadrature within 2e-5 (the latter's own error);
    at the hardest node (roughness 0, cos theta_v = 0.001) rtol 1e-6 and 1e-8 agree within 1e-5.
    Per polygon (quads of both validation families, default rtol 1e-7 against rtol 1e-10): at
    most 5e-6 relative for roughness >= 0.05, 7e-5 at the smooth, grazing corner.

    cos theta_v below COS_MIN is taken as COS_MIN (as in the fit and the table lookup).
    P_local, cos_theta_v and roughness may also be a list of polygons and arrays (vectorised).
    One-sided (two_sided=False): 0 when the polygon does not face the point. `groups`: see
    integrate_polygons (tolerance relative to a group's total, for polygons tiling a domain)."""
    single = isinstance(P_local, np.ndarray) and P_local.ndim == 2
    polys = [P_local] if single else list(P_local)
    m = len(polys)
    ct = np.maximum(np.broadcast_to(np.asarray(cos_theta_v, dtype=np.float64), (m,)), COS_MIN)
    al = np.broadcast_to(ggx_alpha(roughness), (m,))
    v = view_vector(ct)
    peaks = v * np.array([-1.0, -1.0, 1.0])  # mirror direction
    fac = None if f0 is None else np.broadcast_to(np.asarray(f0, dtype=np.float64), (m,))
    # Near grazing the lobe is anisotropic: a half-vector tilt d maps to 2 d in elevation but
    # to 2 cos(theta_v) d in azimuth. Integrating over K P, K = diag(1, k, 1) with
    # k = min(1/cos, 1/alpha), makes it round again; dl = |det K^-1| / |K^-1 y|^3 dy.
    k = 1.0 / np.maximum(np.maximum(ct, al), 1e-12)
    k = np.minimum(k, 1.0 / np.maximum(ct, 1e-12))
    width = 0.125 * np.minimum(al, np.maximum(ct, 1e-12) * al * k)

    def factory(idx):
        vv, aa, kk = v[idx][:, None, :], al[idx][:, None], k[idx][:, None]
        ff = None if fac is None else fac[idx][:, None]

        def integrand(y):
            x = y * np.stack([np.ones_like(kk), 1.0 / kk, np.ones_like(kk)], -1)
            r = np.linalg.norm(x, axis=-1)
            return ggx_brdf_cos(x / r[..., None], vv, aa, ff) / (kk * r ** 3)
        return integrand

    Pk = [np.asarray(P, dtype=np.float64) * np.array([1.0, k[i], 1.0]) for i, P in enumerate(polys)]
    out = integrate_polygons(Pk, factory, peaks, width, rtol=rtol, groups=groups)
    if not two_sided:
        out = out * np.array([faces_origin(P) for P in polys], dtype=np.float64)
    return float(out[0]) if single else out


# --------------------------------------------------------------------------------------------
# The LTC closed form (numpy twin of glsl/ltc.glsl)
