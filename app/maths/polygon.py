"""Spherical-polygon toolbox (SPEC §3), numpy twin of glsl/polygon.glsl.

Polygons are (n, 3) arrays of vertices *relative to the shading point*, in the local frame
(`z = wo` for the medium, `z = normal` for surfaces). They are convex and planar. Functions
that return measures (`solid_angle`, `form_factor`) return non-negative numbers whatever the
winding; orientation (which side of a light faces the point) is decided by the caller from
the unclipped polygon's plane (`faces_origin`).

Numerics (mirrored one-to-one in GLSL, which runs in float32):
- Edge angles are `atan2(|a x b|, a . b)`, never `acos` (Mesa's acos is off by up to 1.6e-4).
- Cross products are taken as `a x (b - a)`: for the short edges of small or distant lights
  `b - a` is nearly exact (Sterbenz), while `a x b` would cancel catastrophically.
- Zero-length edges and vertices at the origin contribute nothing instead of NaN.
"""

from __future__ import annotations

import numpy as np

INV_2PI = 1.0 / (2.0 * np.pi)


def _as_poly(P) -> np.ndarray:
    P = np.asarray(P, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] != 3:
        raise ValueError(f"a polygon is an (n, 3) array of vertices, got shape {P.shape}")
    return P


def local_frame(wo) -> np.ndarray:
    """Orthonormal basis (rows x, y, z) with z = wo, branchless (Duff et al. 2017)."""
    z = np.asarray(wo, dtype=np.float64)
    z = z / np.linalg.norm(z)
    s = 1.0 if z[2] >= 0.0 else -1.0
    a = -1.0 / (s + z[2])
    b = z[0] * z[1] * a
    x = np.array([1.0 + s * z[0] * z[0] * a, s * b, -s * z[0]])
    y = np.array([b, s + z[1] * z[1] * a, -z[1]])
    return np.stack([x, y, z])


def to_local(P_world, wo) -> np.ndarray:
    """Express world-oriented vectors (n, 3) in the local frame whose z axis is `wo`."""
    return _as_poly(P_world) @ local_frame(wo).T


def clip_to_upper(P) -> np.ndarray:
    """Sutherland-Hodgman clip of a convex polygon against z >= 0 (n vertices -> 0 or 3..n+1).

    Vertices with z == 0 count as inside; an intersection is added only on a strict sign
    change, so no duplicate vertices appear for vertices lying on the horizon.
    """
    P = _as_poly(P)
    n = len(P)
    out = []
    for i in range(n):
        a, b = P[i], P[(i + 1) % n]
        if a[2] >= 0.0:
            out.append(a)
        if (a[2] > 0.0 and b[2] < 0.0) or (a[2] < 0.0 and b[2] > 0.0):
            t = a[2] / (a[2] - b[2])
            q = a + t * (b - a)
            out.append(np.array([q[0], q[1], 0.0]))
    Q = np.array(out, dtype=np.float64).reshape(-1, 3)
    return Q if len(Q) >= 3 else np.zeros((0, 3))


def horizon_point(a, b) -> np.ndarray:
    """Where the edge (a, b) meets the horizon z = 0, for a and b on different sides (z >= 0
    counts as upper, as in clip_to_upper): a or b itself when it lies on the horizon."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    if a[2] == 0.0:
        return a.copy()
    if b[2] == 0.0:
        return b.copy()
    q = a + (a[2] / (a[2] - b[2])) * (b - a)
    q[2] = 0.0
    return q


def polygon_closest_point(P, n, nhat, h) -> np.ndarray:
    """The point of the convex polygon P[:n] closest to the origin: the foot h nhat of the
    perpendicular if it falls inside, else the closest point of the closest edge (nhat: unit
    normal by the right-hand rule, h = dot(nhat, P[0]))."""
    foot = h * np.asarray(nhat, np.float64)
    inside, best, q = True, np.inf, foot
    for i in range(n):
        a = P[i]
        e = P[(i + 1) % n] - a
        if np.dot(np.cross(e, foot - a), nhat) < 0.0:
            inside = False
        p = a + np.clip(np.dot(foot - a, e) / max(np.dot(e, e), 1e-30), 0.0, 1.0) * e
        dist = np.dot(p - foot, p - foot)
        if dist < best:
            best, q = dist, p
    return foot if inside else q


def mirror_z(P) -> np.ndarray:
    """Mirror through the horizon plane (z -> -z) and reverse the winding to keep orientation."""
    P = _as_poly(P) * np.array([1.0, 1.0, -1.0])
    return P[::-1].copy()


def split_at_horizon(P) -> tuple[np.ndarray, np.ndarray]:
    """(upper part, lower part mirrored into the upper hemisphere), same orientation as P."""
    return clip_to_upper(P), clip_to_upper(mirror_z(P))


def atan2_safe(y, x):
    """atan2 with atan2(0, +-0) = 0, as glsl/polygon.glsl's atan2_safe (numpy gives pi for (0, -0))."""
    y, x = np.asarray(y, dtype=np.float64), np.asarray(x, dtype=np.float64)
    return np.where((y == 0.0) & (x == 0.0), 0.0, np.arctan2(y, x))


def solid_angle(P) -> float:
    """Exact solid angle of a convex polygon seen from the origin.

    A fan of Van Oosterom-Strackee triangles, tan(omega/2) = det[a,b,c] / (|a||b||c| +
    (a.b)|c| + (a.c)|b| + (b.c)|a|). Two float32 hazards are avoided:
    - when the origin projects inside the polygon (a point close to a big light's plane),
      fan diagonals through that projection make det and denominator both ~0; the fan is then
      taken from the foot point p itself, where the formula divides through by |p| exactly;
    - all fan triangles of a convex polygon share one side of the origin, so their sign is
      taken once from their sum and a determinant that rounding flipped is clamped;
    - a point within rounding of the plane and on the outline (a camera on a light's edge or
      vertex) makes terms 0/0: atan2_safe gives 0 there, as in GLSL, and the sum is clamped to
      2 pi, the largest solid angle of a planar polygon (unclamped it reached 3 pi; issue 8).
    """
    P = _as_poly(P)
    n = len(P)
    if n < 3:
        return 0.0
    N = polygon_normal(P)
    nn = np.linalg.norm(N)
    if nn == 0.0:
        return 0.0
    nhat = N / nn
    h = float(np.dot(nhat, P.mean(axis=0)))  # signed distance of the plane from the origin
    foot = h * nhat
    E = np.roll(P, -1, axis=0) - P
    inside = np.all(np.cross(E, foot - P) @ nhat >= 0.0)
    L = np.linalg.norm(P, axis=1)
    if inside:  # fan from the foot point: tan(omega_i/2) = sign(h) A_i / (|b||c| + b.c + |h|(|b|+|c|))
        if h == 0.0:
            return 2.0 * np.pi  # on the light itself: the limit from either side
        num, den = [], []
        for i in range(n):
            j = (i + 1) % n
            b, c = P[i], P[j]
            num.append(np.dot(nhat, np.cross(b - foot, c - foot)))
            den.append(L[i] * L[j] + np.dot(b, c) + abs(h) * (L[i] + L[j]))
        return float(min(np.sum(2.0 * atan2_safe(np.maximum(num, 0.0), den)), 2.0 * np.pi))
    a, la = P[0], L[0]
    num = np.empty(n - 2)
    den = np.empty(n - 2)
    for i in range(1, n - 1):
        b, c, lb, lc = P[i], P[i + 1], L[i], L[i + 1]
        num[i - 1] = np.dot(a, np.cross(b - a, c - a))
        den[i - 1] = la * lb * lc + np.dot(a, b) * lc + np.dot(a, c) * lb + np.dot(b, c) * la
    sign = 1.0 if h > 0.0 else -1.0  # det[a,b,c] = 2 h * area for a polygon wound about N
    return float(min(np.sum(2.0 * atan2_safe(np.maximum(sign * num, 0.0), den)), 2.0 * np.pi))


def vector_form_factor(P) -> np.ndarray:
    """(1/2pi) sum_edges theta_e * unit(v_{i+1} x v_i): the vector irradiance of a polygon.

    Unclipped and signed: positive along the directions of a polygon that faces the origin
    (counter-clockwise seen from its emitting side). Its z component, for a polygon in z >= 0,
    is the clamped-cosine integral E.
    """
    P = _as_poly(P)
    n = len(P)
    F = np.zeros(3)
    for i in range(n):
        a, b = P[i], P[(i + 1) % n]
        c = np.cross(b - a, a)  # = b x a, without cancellation for short edges
        s = np.linalg.norm(c)
        if s == 0.0:
            continue
        theta = np.arctan2(s, np.dot(a, b))
        F += c * (theta / s)
    return F * INV_2PI


def form_factor(P) -> float:
    """E(P) = (1/pi) * integral of max(cos theta, 0) over the polygon; E(hemisphere) = 1."""
    Q = clip_to_upper(P)
    if len(Q) < 3:
        return 0.0
    return min(abs(vector_form_factor(Q)[2]), 1.0)  # at most the hemisphere, as in GLSL


def faces_origin(P) -> bool:
    """True if the origin is on the emitting side of the polygon's plane (CCW seen from it)."""
    P = _as_poly(P)
    n = polygon_normal(P)
    return bool(np.dot(n, -P[0]) > 0.0)


def polygon_normal(P) -> np.ndarray:
    """Area vector (fan from vertex 0, so no cancellation far from the origin), right-hand rule."""
    P = _as_poly(P)
    E = P[1:] - P[0]
    return 0.5 * np.sum(np.cross(E[:-1], E[1:]), axis=0)


def triangle_solid_angle(a, b, c, la, lb, lc) -> float:
    """Signed solid angle of the triangle (a, b, c) seen from the origin (Van Oosterom-Strackee)."""
    num = np.dot(a, np.cross(b - a, c - a))
    den = la * lb * lc + np.dot(a, b) * lc + np.dot(a, c) * lb + np.dot(b, c) * la
    return 0.0 if num == 0.0 and den == 0.0 else 2.0 * float(np.arctan2(num, den))
