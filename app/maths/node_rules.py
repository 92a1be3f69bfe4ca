"""numpy twin of glsl/node_rules.glsl: where the air-light quadrature puts its N nodes along a
camera ray, per light (render.nodes). Same names and argument order as the GLSL; see that file
for the maths. x(t) = o + t d, d unit; a rule returns (t, weight)."""

from __future__ import annotations

import numpy as np

PHASE_G_MIN = 0.3


def equiangular_setup(o, d, iv, c, radius):
    """(tc, D, a, b): the ray parameter closest to c, the distance there (widened by R^2 / 4) and
    the angles subtended at c by the segment's ends."""
    tc = float(np.dot(c - o, d))
    D = float(np.sqrt(max(float(np.dot(c - o, c - o)) - tc * tc, 0.0) + 0.25 * radius * radius))
    return np.array([tc, D, np.arctan2(iv[0] - tc, D), np.arctan2(iv[1] - tc, D)])


def equiangular_node(eq, k, N):
    """(t, weight) of node k of N: the midpoint rule in the angle subtended at c (Kulla & Fajardo)."""
    tc, D, a, b = eq
    th = a + (k + 0.5) * (b - a) / N
    return tc + D * np.tan(th), (b - a) / N * D / np.cos(th) ** 2


def mis_node(o, d, iv, c, radius, k, N):
    """(t, weight) of node k of N of the "mis" rule: N/2 uniform midpoints, then N - N/2
    equiangular midpoints, each weighted by the balance heuristic."""
    Nu, Ne = N // 2, N - N // 2
    tc, D, a, b = equiangular_setup(o, d, iv, c, radius)
    L = iv[1] - iv[0]
    t = iv[0] + (k + 0.5) * L / Nu if k < Nu else tc + D * np.tan(a + (k - Nu + 0.5) * (b - a) / Ne)
    u = t - tc
    return t, 1.0 / (Nu / L + Ne * D / ((b - a) * (D * D + u * u)))


def lit_segment(o, d, iv, plane, two_sided):
    """The part of iv where x(t) is more than 1e-5 (1 + |w|) in front of the light's plane."""
    if two_sided:
        return np.array(iv, np.float64)
    a = float(np.dot(plane[:3], o)) - plane[3] - 1e-5 * (1.0 + abs(plane[3]))
    b = float(np.dot(plane[:3], d))
    if b > 0.0:
        return np.array([max(iv[0], -a / b), iv[1]])
    if b < 0.0:
        return np.array([iv[0], min(iv[1], -a / b)])
    return np.array(iv, np.float64) if a > 0.0 else np.array([iv[0], iv[0]])


def gauss_rules(max_order: int = 16):
    """(GAUSS_X, GAUSS_W) of node_rules.glsl: the Gauss-Legendre rules of orders 1..max_order on
    [-1, 1], one after the other (order q starts at q (q - 1) / 2)."""
    rules = [np.polynomial.legendre.leggauss(q) for q in range(1, max_order + 1)]
    return np.concatenate([x for x, _ in rules]), np.concatenate([w for _, w in rules])


GAUSS_X, GAUSS_W = gauss_rules()


def gauss_unit(k, N):
    """(u, weight) of node k of N of composite Gauss-Legendre on [0, 1], ceil(N / 16) equal panels."""
    if N <= 16:
        off = N * (N - 1) // 2
        return 0.5 + 0.5 * GAUSS_X[off + k], 0.5 * GAUSS_W[off + k]
    P = (N + 15) // 16
    base, extra = N // P, N % P
    if k < extra * (base + 1):
        q = base + 1
        j, i = divmod(k, q)
    else:
        q = base
        j, i = divmod(k - extra * (base + 1), q)
        j += extra
    off = q * (q - 1) // 2
    return (j + 0.5 + 0.5 * GAUSS_X[off + i]) / P, 0.5 * GAUSS_W[off + i] / P


def gauss_node(eq, k, N):
    """(t, weight) of node k of N of Gauss-Legendre in theta with equiangular constants eq."""
    tc, D, a, b = eq
    u, w = gauss_unit(k, N)
    th = a + (b - a) * u
    return tc + D * np.tan(th), (b - a) * w * D / np.cos(th) ** 2


def gauss_setup(o, d, seg, c, radius, V, plane, two_sided, N):
    """The gauss rule's pieces (GaussPieces in the GLSL): {'eq', 'piece': [(A, B, h, mode)],
    'count'}; mode 0: A, B are theta ends, else t ends. V: the light's vertices relative to o (world space, counter-clockwise about the
    plane's normal)."""
    eq = equiangular_setup(o, d, seg, c, radius)
    t_in, t_out = -1e30, 1e30
    n = len(V)
    for i in range(n):
        m = np.cross(plane[:3], V[(i + 1) % n] - V[i])
        dm, qm = float(np.dot(d, m)), float(np.dot(V[i], m))
        if dm > 0.0:
            t_in = max(t_in, qm / dm)
        elif dm < 0.0:
            t_out = min(t_out, qm / dm)
        elif qm > 0.0:
            t_out = -1e30
    dn, h0 = float(np.dot(plane[:3], d)), float(np.dot(plane[:3], o)) - plane[3]
    h_in, h_out = abs(h0 + t_in * dn), abs(h0 + t_out * dn)
    cut_in = seg[0] < t_in < seg[1] and h_in < radius
    cut_out = seg[0] < t_out < seg[1] and h_out < radius and t_out > t_in
    need = 2 * cut_in + 2 * cut_out
    if need and N >= need:  # graded pieces on both sides of each cut
        pieces, A = [], seg[0]
        if cut_in:
            B = 0.5 * (t_in + t_out) if cut_out else seg[1]
            pieces += [(A, t_in, h_in, 2), (t_in, B, h_in, 1)]
            A = B
        if cut_out:
            pieces += [(A, t_out, h_out, 2), (t_out, seg[1], h_out, 1)]
        k = len(pieces)
        return {"eq": eq, "piece": pieces, "count": [N // k + (j < N % k) for j in range(k)]}
    tp = -h0 / dn if dn != 0.0 else np.inf
    if two_sided and seg[0] < tp < seg[1] and np.linalg.norm(o + tp * d - c) < 2.0 * radius and N >= 2:
        thp = np.arctan2(tp - eq[0], eq[1])
        n0 = int(np.clip(int(N * (thp - eq[2]) / (eq[3] - eq[2]) + 0.5), 1, N - 1))
        return {"eq": eq, "piece": [(eq[2], thp, 0.0, 0), (thp, eq[3], 0.0, 0)], "count": [n0, N - n0]}
    return {"eq": eq, "piece": [(eq[2], eq[3], 0.0, 0)], "count": [N]}


def gauss_pieces_node(r, k):
    """(t, weight) of node k of the gauss rule with pieces r (gauss_setup)."""
    start = 0
    for j, n in enumerate(r["count"]):
        if k < start + n or j == len(r["count"]) - 1:
            break
        start += n
    A, B, h, mode = r["piece"][j]
    tc, D = r["eq"][:2]
    if mode == 0:  # A, B: theta ends
        return gauss_node((tc, D, A, B), k - start, n)
    s, w = gauss_unit(k - start, n)
    length = B - A
    lam = length / max(h, 1e-6 * length)
    L = np.log1p(lam)
    e = np.exp(s * L)
    u = length * (e - 1.0) / lam
    return (A + u if mode == 1 else B - u), length * L * e / lam * w
