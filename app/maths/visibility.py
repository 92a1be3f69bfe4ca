"""The part of a light that a point sees (SPEC §10), numpy twin of glsl/visibility.glsl.

Everything here is relative to the shading point x and works in *direction space*: an
occluder is the convex cone of directions from x that hit it, bounded by planes through x, one
per silhouette edge. A light's visible part A_vis = A minus the union of those cones, and its
boundary is a set of directed edge pieces (SPEC §10): the pieces of the light's edges outside
every occluder cone, and the pieces of every occluder's silhouette edges inside the light's cone
and outside the other occluders' cones, reversed. The closed forms of the pass (solid angle,
clamped-cosine and LTSD form factors) are sums over edges, so they take those pieces as they
are, holes and several occluders included; no polygon is ever clipped or built.

Conventions:
- An occluder is (A, B, on): E edges (A[k] -> B[k]) relative to x, oriented *inward*:
  dot(cross(a, b), v) >= 0 for every direction v in its cone; `on` masks the edges in use.
  Building them is per type: box (its silhouette edges: one adjacent face turned toward x, the
  other away), sphere (its tangent cone as a SPHERE_SIDES-gon of equal area), a convex polygon
  (a rectangle or another light, clipped to x's side of the shadowed light's plane) and a plane
  (a half-space: its line across the light's plane).
- The shadowed light's own cone: sgn * dot(cross(P[i], P[i+1]), v) >= 0, sgn = the sign of its
  plane's distance from x (as in split_measures).
- A horizon (z = 0) splits pieces into upper and lower parts; the horizon chords of the parts
  are summed as one spoke per crossing to a reference point R on the horizon inside the light's
  cone (the chords are collinear on one great circle, so their terms add: chord(X, Y) =
  spoke(X, R) + spoke(R, Y)). No sorting of crossings is needed.

Boxes and spheres are not clipped at the light's plane: the scene check refuses one that
crosses a light's plane (ltsd.scene.checks), and one wholly beyond it is dropped per point.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ltsd.maths.polygon import INV_2PI, atan2_safe, horizon_point

OCCLUDER_EDGES = 12   # edges of one occluder's cone (a box has 12 candidate silhouette edges)
SPHERE_SIDES = 12     # a sphere's tangent cone as a polygon of this many sides, of equal area
SHADOW_CANDIDATES = 8  # occluders per light and pixel (objects and other lights), at most
EMPTY = 2.0           # an empty coverage interval (past the end of every edge, u <= 1)


@dataclass
class Occluder:
    """The cone of directions from x toward an occluder: inward edges A[k] -> B[k] where on[k]."""
    A: np.ndarray
    B: np.ndarray
    on: np.ndarray

    def rotated(self, F) -> "Occluder":
        """The same cone in the frame whose rows are F (a rotation: orientation kept)."""
        return Occluder(self.A @ F.T, self.B @ F.T, self.on.copy())


def _occluder(edges) -> Occluder:
    A = np.zeros((OCCLUDER_EDGES, 3))
    B = np.zeros((OCCLUDER_EDGES, 3))
    on = np.zeros(OCCLUDER_EDGES, bool)
    for k, (a, b) in enumerate(edges):
        A[k], B[k], on[k] = a, b, True
    return Occluder(A, B, on)


def _inward(a, b, inside):
    """The edge (a, b) oriented so that `inside` is in its half-space: cross(a, b) . inside >= 0."""
    return (a, b) if np.dot(np.cross(a, b), inside) >= 0.0 else (b, a)


def box_occluder(x, c, axes) -> Occluder:
    """The silhouette cone of the box (centre c, half-extent vectors axes[0..2]) seen from x:
    its edges whose two faces are turned one toward x and one away. None inside the box."""
    axes = np.asarray(axes, np.float64)
    q = np.array([np.dot(x - c, a) / np.dot(a, a) for a in axes])  # x in box coordinates
    front = np.stack([q < -1.0, q > 1.0], 1)  # front[i, s]: face (axis i, side -1 / +1) faces x
    edges = []
    rel = c - x
    for i in range(3):
        j, k = (i + 1) % 3, (i + 2) % 3
        for sj in (0, 1):
            for sk in (0, 1):
                if front[j, sj] == front[k, sk]:
                    continue
                mid = rel + (2 * sj - 1) * axes[j] + (2 * sk - 1) * axes[k]
                edges.append(_inward(mid - axes[i], mid + axes[i], rel))
    return _occluder(edges)


def sphere_occluder(x, c, r) -> Occluder:
    """The tangent cone of the sphere (c, r) seen from x, as a SPHERE_SIDES-gon of the same
    area in the plane of the tangent circle. None from inside the sphere."""
    rel = np.asarray(c, np.float64) - x
    d = np.linalg.norm(rel)
    if d <= r:
        return _occluder([])
    w = rel / d
    u = np.cross(w, [1.0, 0.0, 0.0] if abs(w[0]) < 0.6 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(w, u)
    n = SPHERE_SIDES
    rho = r * np.sqrt(1.0 - (r / d) ** 2) * np.sqrt(2.0 * np.pi / (n * np.sin(2.0 * np.pi / n)))
    centre = w * (d - r * r / d)
    ang = 2.0 * np.pi * np.arange(n) / n
    V = centre + rho * (np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * v)
    return _occluder([_inward(V[k], V[(k + 1) % n], rel) for k in range(n)])


def polygon_occluder(x, V, light_normal, light_w) -> Occluder:
    """The cone of a convex polygon V (world, counter-clockwise about its normal: a rectangle or
    another light) seen from x, after clipping it to x's side of the shadowed light's plane
    (dot(light_normal, y) = light_w): only its part between x and that plane can cast a shadow.
    None if the polygon is seen edge-on or lies on the plane (a coplanar light)."""
    V = np.asarray(V, np.float64)
    n = len(V)
    side = 1.0 if np.dot(light_normal, x) - light_w > 0.0 else -1.0
    h = side * (V @ light_normal - light_w)
    N = 0.5 * np.sum(np.cross(V[1:-1] - V[0], V[2:] - V[0]), axis=0)
    facing = np.dot(N, x - V[0])
    if h.max() <= 1e-5 * (1.0 + abs(light_w)) or facing == 0.0:
        return _occluder([])
    R = V - x
    edges, X, Y = [], None, None
    for i in range(n):
        a, b, ha, hb = R[i], R[(i + 1) % n], h[i], h[(i + 1) % n]
        if ha >= 0.0 and hb >= 0.0:
            edges.append((a, b))
        elif ha >= 0.0:
            X = a + (ha / (ha - hb)) * (b - a)  # leaves x's side
            edges.append((a, X))
        elif hb >= 0.0:
            Y = a + (ha / (ha - hb)) * (b - a)  # re-enters
            edges.append((Y, b))
    if X is not None:
        edges.append((X, Y))
    if facing > 0.0:  # counter-clockwise seen from x: turn inward
        edges = [(b, a) for a, b in edges]
    return _occluder(edges)


def plane_occluder(x, plane_normal, plane_offset, P_light) -> Occluder:
    """The half-space of directions from x that cross the plane (dot(n, y) = offset) before they
    reach the light P_light (world, vertices): its boundary is the plane's line across the
    light's plane, extended past the light. All of the light when the plane hides it whole."""
    P = np.asarray(P_light, np.float64)
    side = np.dot(plane_normal, x) - plane_offset
    s = P @ plane_normal - plane_offset
    far = s * side < 0.0 if side != 0.0 else np.zeros(len(P), bool)
    if not far.any():
        return _occluder([])
    if far.all():
        return _occluder([(np.zeros(3), np.zeros(3))])  # a zero edge: its cone test passes everywhere
    ends = []
    n = len(P)
    for i in range(n):
        j = (i + 1) % n
        if far[i] != far[j]:
            ends.append(P[i] + (s[i] / (s[i] - s[j])) * (P[j] - P[i]))
    a, b = ends[0], ends[1]
    a, b = a + (a - b), b + (b - a)  # past the light's outline on both sides
    return _occluder([_inward(a - x, b - x, P[np.argmax(far)] - x)])


def may_shadow(c, r, E, V, nl, wl, cl, p0, p1) -> bool:
    """Can the occluder bounded by c + E u + r w (|u_k| <= 1, |w| <= 1: a box with half-extent
    vectors E (rows), a sphere of radius r with E = 0, a rectangle) be between some point of the
    segment p0 p1 (p0 = p1: one surface point) and the light V (world; plane dot(nl, y) = wl,
    centroid cl)? Only if it meets the convex hull of the light and the segment: False when a
    supporting plane of that hull has it wholly outside: the light's plane (the segment on one
    side of it), or for each light edge the plane through it and p0 or p1 that has the other point
    inside. Its reach along a normal m is r |m| + sum_k |m . E_k|."""
    E = np.asarray(E, np.float64).reshape(-1, 3)

    def reach(m):
        return r * np.linalg.norm(m) + float(np.sum(np.abs(E @ m)))

    h0, h1, hc = np.dot(nl, p0) - wl, np.dot(nl, p1) - wl, np.dot(nl, c) - wl
    rl = reach(nl)
    if (h0 > 0 and h1 > 0 and hc < -rl) or (h0 < 0 and h1 < 0 and hc > rl):
        return False
    n = len(V)
    for i in range(n):
        a, e = V[i], V[(i + 1) % n] - V[i]
        for p, other in ((p0, p1), (p1, p0)):
            nk = np.cross(e, p - a)
            if np.dot(nk, cl - a) < 0.0:
                nk = -nk  # the light's inside (its centroid) on the inside
            supporting = np.array_equal(p0, p1) or np.dot(nk, other - a) >= 0.0  # (the same point: not rounding)
            if np.dot(nk, cl - a) != 0.0 and supporting and np.dot(nk, c - a) < -reach(nk):
                return False
    return True


def plane_may_shadow(pn, off, V, p0, p1) -> bool:
    """Can the plane dot(pn, y) = off hide part of the light V from a point of the segment p0 p1?
    Only if it separates some of those points."""
    s = np.concatenate([[np.dot(pn, p0) - off, np.dot(pn, p1) - off], np.asarray(V) @ pn - off])
    return bool((s > 0).any() and (s < 0).any())


VIS_APART, VIS_PARTIAL, VIS_COVERS = 0, 1, 2


def cone_overlap(occ: Occluder, P, sgn) -> int:
    """How the occluder's cone meets the light P's cone (both relative to x, one frame; sgn = the
    sign of the light plane's distance): VIS_APART if a plane through x of an edge of one has the
    other wholly outside (for convex cones in a half-space such a plane exists whenever they are
    disjoint: the separating axis theorem in the gnomonic projection), VIS_COVERS if every light
    vertex is inside the cone (both are convex), else VIS_PARTIAL."""
    if not occ.on.any():
        return VIS_APART
    N = np.cross(occ.A, occ.B)
    used = occ.on & np.any(N != 0.0, axis=1)
    f = np.asarray(P) @ N[used].T  # (light vertices, used edges)
    if np.any(np.all(f < 0.0, axis=0)):
        return VIS_APART
    if np.all(f >= 0.0):
        return VIS_COVERS
    if occ.on.sum() < 3:  # a plane's half-space: not spanned by its edge's ends
        return VIS_PARTIAL
    n = len(P)
    starts = occ.A[used]  # the edges run around the cone in a closed loop: their starts span it
    for i in range(n):
        ni = sgn * np.cross(P[i], P[(i + 1) % n])
        if np.all(starts @ ni < 0.0):
            return VIS_APART
    return VIS_PARTIAL


def cone_interval(occ: Occluder, a, b) -> tuple[float, float]:
    """The part [lo, hi] of the segment a + u (b - a), u in [0, 1], inside the occluder's cone
    (Cyrus-Beck against the planes through x of its edges); (EMPTY, EMPTY) if none."""
    lo, hi = 0.0, 1.0
    if not occ.on.any():
        return EMPTY, EMPTY
    for k in range(OCCLUDER_EDGES):
        if not occ.on[k]:
            continue
        nk = np.cross(occ.A[k], occ.B[k])
        f0 = np.dot(nk, a)
        df = np.dot(nk, b - a)
        if df == 0.0:
            if f0 < 0.0:
                return EMPTY, EMPTY
        elif df > 0.0:
            lo = max(lo, -f0 / df)
        else:
            hi = min(hi, -f0 / df)
    return (lo, hi) if lo < hi else (EMPTY, EMPTY)


def light_interval(P, sgn, a, b) -> tuple[float, float]:
    """The part [lo, hi] of the segment a + u (b - a) inside the light P's cone; lo >= hi if none."""
    lo, hi = 0.0, 1.0
    n = len(P)
    for i in range(n):
        nk = sgn * np.cross(P[i], P[(i + 1) % n])
        f0 = np.dot(nk, a)
        df = np.dot(nk, b - a)
        if df == 0.0:
            if f0 < 0.0:
                return 1.0, 0.0
        elif df > 0.0:
            lo = max(lo, -f0 / df)
        else:
            hi = min(hi, -f0 / df)
    return lo, hi


def uncovered_pieces(lo, hi, s0, s1) -> list[tuple[float, float]]:
    """The parts of [lo, hi] outside every interval [s0[k], s1[k]), without sorting: a piece
    starts at lo or at an interval's end that no interval covers (each start once) and ends at
    the next interval's start, or hi. One candidate start per interval, plus lo."""
    starts = [lo] + list(s1)
    out = []
    for i, u in enumerate(starts):
        ok = lo <= u < hi and not any(s0[k] <= u < s1[k] for k in range(len(s0)))
        ok = ok and not any(starts[j] == u for j in range(i))
        end = min([hi] + [s for s in s0 if s > u])
        out.append((u, end) if ok else (0.0, 0.0))
    return out


def _lerp(a, b, u):
    """a (1 - u) + b u: exactly a and b at u = 0 and 1, so pieces that share a light's vertex
    agree on its side of the horizon."""
    return a * (1.0 - u) + b * u


def boundary_pieces(P, sgn, occs) -> list[tuple[np.ndarray, np.ndarray, bool]]:
    """The boundary of the light P's visible part as directed pieces (p, q, is_light_edge),
    oriented as P (SPEC §10). P and the occluders relative to x, in one frame."""
    n = len(P)
    pieces = []
    for i in range(n):
        a, b = P[i], P[(i + 1) % n]
        iv = [cone_interval(o, a, b) for o in occs]
        for u0, u1 in uncovered_pieces(0.0, 1.0, [v[0] for v in iv], [v[1] for v in iv]):
            pieces.append((_lerp(a, b, u0), _lerp(a, b, u1), True))
    for j, occ in enumerate(occs):
        for k in range(OCCLUDER_EDGES):
            if not occ.on[k]:
                continue
            a, b = (occ.B[k], occ.A[k]) if sgn > 0.0 else (occ.A[k], occ.B[k])  # a hole: reversed
            lo, hi = light_interval(P, sgn, a, b)
            if not lo < hi:
                continue
            iv = [cone_interval(o, a, b) if m != j else (EMPTY, EMPTY) for m, o in enumerate(occs)]
            for u0, u1 in uncovered_pieces(lo, hi, [v[0] for v in iv], [v[1] for v in iv]):
                pieces.append((_lerp(a, b, u0), _lerp(a, b, u1), False))
    return pieces


def _tri(a, b, c) -> float:
    la, lb, lc = np.linalg.norm(a), np.linalg.norm(b), np.linalg.norm(c)
    num = np.dot(a, np.cross(b - a, c - a))
    den = la * lb * lc + np.dot(a, b) * lc + np.dot(a, c) * lb + np.dot(b, c) * la
    return 2.0 * float(atan2_safe(num, den))


def _edge_z(a, b) -> float:
    c = np.cross(b - a, a)
    s = np.linalg.norm(c)
    return c[2] * (np.arctan2(s, np.dot(a, b)) / s) if s > 0.0 else 0.0


def horizon_reference(P) -> np.ndarray:
    """A point of the light's outline on the horizon z = 0 (where it leaves z >= 0), or 0."""
    n = len(P)
    for i in range(n):
        a, b = P[i], P[(i + 1) % n]
        if a[2] >= 0.0 > b[2]:
            return horizon_point(a, b)
    return np.zeros(3)


def visible_split_measures(P, m, sgn, alpha, beta, occs):
    """split_measures (glsl/ltsd.glsl) of the visible part of P: S = (upper solid angle, total),
    E = the hemispheres' LTSD form factors, E2 = the second lobes'. P (n, 3) and the occluders
    relative to the medium point in the frame z = wo; m = P's closest point (the fan apex)."""
    su = np.array([1.0 / alpha[0], 1.0 / alpha[0], 1.0])
    sl = np.array([1.0 / alpha[1], 1.0 / alpha[1], -1.0])
    tu = np.array([1.0 / beta[0], 1.0 / beta[0], 1.0])
    tl = np.array([1.0 / beta[1], 1.0 / beta[1], -1.0])
    R = horizon_reference(P)
    Sp = Su = Fu = Fl = Gu = Gl = 0.0
    for p, q, is_light in boundary_pieces(P, sgn, occs):
        om = sgn * _tri(m, p, q)
        Sp += max(om, 0.0) if is_light else om
        up, uq = p[2] >= 0.0, q[2] >= 0.0
        if up and uq:
            Su += max(om, 0.0) if is_light else om
            Fu += _edge_z(p * su, q * su)
            Gu += _edge_z(p * tu, q * tu)
        elif not up and not uq:
            Fl += _edge_z(p * sl, q * sl)
            Gl += _edge_z(p * tl, q * tl)
        else:
            h = horizon_point(p, q)
            a, b = (p, h) if up else (h, q)      # the upper part
            c, d = (h, q) if up else (p, h)      # the lower part
            Su += sgn * _tri(m, a, b)
            Fu += _edge_z(a * su, b * su)
            Gu += _edge_z(a * tu, b * tu)
            Fl += _edge_z(c * sl, d * sl)
            Gl += _edge_z(c * tl, d * tl)
            # the horizon chord, as a spoke to R: leaving the upper part (X, R), entering (R, Y)
            x0, x1 = (h, R) if up else (R, h)
            Su += sgn * _tri(m, x0, x1)
            Fu += _edge_z(x0 * su, x1 * su)
            Gu += _edge_z(x0 * tu, x1 * tu)
            Fl += _edge_z(x1 * sl, x0 * sl)
            Gl += _edge_z(x1 * tl, x0 * tl)
    Sp = 2.0 * np.pi if np.linalg.norm(m) == 0.0 else min(max(Sp, 0.0), 2.0 * np.pi)
    S = (float(np.clip(Su, 0.0, Sp)), float(Sp))
    E = (min(abs(Fu) * INV_2PI, 1.0), min(abs(Fl) * INV_2PI, 1.0))
    E2 = (min(abs(Gu) * INV_2PI, 1.0), min(abs(Gl) * INV_2PI, 1.0))
    return S, E, E2


def _upper_terms(p, q, R):
    """The z-edge terms of the piece (p, q) clipped to z >= 0, with its horizon spoke to R."""
    up, uq = p[2] >= 0.0, q[2] >= 0.0
    if up and uq:
        return _edge_z(p, q)
    if not up and not uq:
        return 0.0
    h = horizon_point(p, q)
    return _edge_z(p, h) + _edge_z(h, R) if up else _edge_z(R, h) + _edge_z(h, q)


def visible_form_factor(P, sgn, occs, Minv=None) -> float:
    """E(M^-1 clip_H(A_vis)) clipped again to z >= 0 (ltc_evaluate of the visible part), or with
    Minv None the clamped-cosine E(clip_H(A_vis)) (ltc_diffuse). P and the occluders relative to
    the surface point in its tangent frame (z = normal)."""
    R1 = horizon_reference(P)
    F = 0.0
    if Minv is None:
        for p, q, _ in boundary_pieces(P, sgn, occs):
            F += _upper_terms(p, q, R1)
        return min(abs(F) * INV_2PI, 1.0)
    Mi = np.asarray(Minv, np.float64)
    det = np.linalg.det(Mi)
    # the second clip's reference: the middle of the horizon z' = 0 inside M^-1's image of z >= 0
    R2 = np.array([1.0 if -Mi[2, 0] * det >= 0.0 else -1.0, 0.0, 0.0])

    def clip_transformed(a, b):
        ta, tb = Mi @ a, Mi @ b
        la, lb = np.linalg.norm(ta), np.linalg.norm(tb)
        return _upper_terms(ta / la if la > 0 else ta, tb / lb if lb > 0 else tb, R2)

    for p, q, _ in boundary_pieces(P, sgn, occs):
        up, uq = p[2] >= 0.0, q[2] >= 0.0
        if up and uq:
            F += clip_transformed(p, q)
        elif up != uq:
            h = horizon_point(p, q)
            if up:
                F += clip_transformed(p, h) + clip_transformed(h, R1)
            else:
                F += clip_transformed(R1, h) + clip_transformed(h, q)
    return abs(F) * INV_2PI
