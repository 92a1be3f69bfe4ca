"""numpy twin of glsl/node_rules.glsl: where the air-light quadrature puts its N nodes along a
camera ray, per light (render.nodes). Same names and argument order as the GLSL; see that file
for the maths. x(t) = o + t d, d unit; a rule returns (t, weight)."""

from __future__ import annotations

import numpy as np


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


# the gauss rule's constants (node_rules.glsl's #ifndef defaults, checked equal by a test)
GAUSS_CUTS = 0          # cuts besides the light's own (cut_piece; the renderer asks for 1 with analytic shadows)
GAUSS_SHARE_POW = 0.5   # pieces share the nodes in proportion to (estimated integral)^GAUSS_SHARE_POW


def add_piece(r, tA, tB, h, mode, in_t):
    """Append the piece [tA, tB] (in t if in_t, else in theta), graded from the scale h (in t) at
    tA (mode 1) or tB (mode 2), or not (0): (A, B, lam, L) as in node_rules.glsl."""
    tc, D = r["eq"][0], r["eq"][1]
    A, B = (tA, tB) if in_t else (np.arctan2(tA - tc, D), np.arctan2(tB - tc, D))
    lam = L = 0.0
    if mode:
        u = (tA if mode == 1 else tB) - tc
        ht = h if in_t else h * D / (D * D + u * u)
        lam = (B - A) / max(ht, 1e-3 * (B - A))  # at most 3 decades
        if lam > 0.1:
            L = np.log(1.0 + lam)
        else:
            lam = 0.0
        if mode == 2:
            lam = -lam
    r["piece"].append((A, B, lam, L))
    r["in_t"].append(bool(in_t))


def gauss_share(r, wt, N):
    """One node per piece, the other N - pieces in proportion to wt (cumulative rounding)."""
    P = len(r["piece"])
    extra, total, cum, prev, counts = N - P, float(sum(wt[:P])), 0.0, 0, []
    for j in range(P):
        cum += wt[j]
        upto = extra if j == P - 1 else min(int(extra * cum / max(total, 1e-30) + 0.5), extra)
        counts.append(1 + upto - prev)
        prev = upto
    r["count"] = counts


def add_span(r, A, hA, B, hB, fp):
    """add_span of node_rules.glsl: the pieces of [A, B] between two points of the cut list."""
    if B <= A:
        return
    inside = lambda t: fp[0] < t < fp[1]  # noqa: E731
    if hA > 0.0 and hB > 0.0:
        m = 0.5 * (A + B)
        add_piece(r, A, m, hA, 1, inside(0.5 * (A + m)))
        add_piece(r, m, B, hB, 2, inside(0.5 * (m + B)))
    else:
        add_piece(r, A, B, hA if hA > 0.0 else hB, 1 if hA > 0.0 else (2 if hB > 0.0 else 0), inside(0.5 * (A + B)))


def span_count(seg, cuts):
    """How many pieces add_span makes of the cut list."""
    h0, h1 = cuts[1] < 1e29, cuts[3] < 1e29
    if not h0:
        return 1
    lo, hi = (min(cuts[0], cuts[2]), max(cuts[0], cuts[2])) if h1 else (cuts[0], cuts[0])
    return (lo > seg[0]) + 2 * h1 + (hi < seg[1])


def gauss_setup(o, d, seg, c, radius, V, plane, two_sided, N):
    """The gauss rule's pieces (GaussPieces in the GLSL): {'eq', 'piece': [(A, B, lam, L)], 'in_t',
    'count'}; see node_rules.glsl for the cuts. V: the light's vertices relative to o (world
    space, counter-clockwise about the plane's normal)."""
    r = {"eq": equiangular_setup(o, d, seg, c, radius), "piece": [], "in_t": [], "count": []}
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
    cuts, fp = [0.0, 1e30, 0.0, 1e30], (1e30, -1e30)
    if t_in < t_out:
        h_in, h_out = abs(h0 + t_in * dn), abs(h0 + t_out * dn)
        if seg[0] < t_in < seg[1] and h_in < radius:
            cuts[0:2], fp = [t_in, h_in], (t_in, t_out)
        if seg[0] < t_out < seg[1] and h_out < radius:
            cuts[2:4] = [t_out, h_out]
        if cuts[3] < cuts[1]:
            cuts[:] = cuts[2:4] + cuts[0:2]
    tp = -h0 / dn if dn != 0.0 else np.inf
    if span_count(seg, cuts) > N:
        cuts[2:4] = [0.0, 1e30]
    if span_count(seg, cuts) > N:
        cuts[0:2] = [0.0, 1e30]
    if cuts[3] < 1e29 and cuts[2] < cuts[0]:
        cuts[:] = cuts[2:4] + cuts[0:2]
    if cuts[1] < 1e29:
        if cuts[3] < 1e29:
            add_span(r, seg[0], 0.0, cuts[0], cuts[1], fp)
            add_span(r, cuts[0], cuts[1], cuts[2], cuts[3], fp)
            add_span(r, cuts[2], cuts[3], seg[1], 0.0, fp)
        else:
            add_span(r, seg[0], 0.0, cuts[0], cuts[1], fp)
            add_span(r, cuts[0], cuts[1], seg[1], 0.0, fp)
    elif two_sided and seg[0] < tp < seg[1] and np.linalg.norm(o + tp * d - c) < 2.0 * radius and N >= 2:
        add_piece(r, seg[0], tp, 0.0, 0, False)
        add_piece(r, tp, seg[1], 0.0, 0, False)
    else:
        add_piece(r, seg[0], seg[1], 0.0, 0, False)
    gauss_share(r, [1.0] * 4, N)
    return r


def cut_piece(r, t):
    """Cut r's piece that holds t there (not within 1 % of its span of either end), in the
    piece's variable, as node_rules.glsl's cut_piece: the part at a graded end keeps its grading
    scale, the other is plain. The counts are stale: gauss_share them again."""
    tc, D = r["eq"][:2]
    for j, (A, B, lam, L) in enumerate(r["piece"]):
        c = t if r["in_t"][j] else np.arctan2(t - tc, D)
        e = 0.01 * (B - A)
        if A + e < c < B - e:
            break
    else:
        return
    ht = (B - A) / abs(lam) if lam != 0.0 else 0.0  # the grading scale, in the piece's variable
    lo, hi = (A, c, 0.0, 0.0), (c, B, 0.0, 0.0)
    if lam > 0.0 and (c - A) / ht > 0.1:
        lo = (A, c, (c - A) / ht, np.log(1.0 + (c - A) / ht))
    if lam < 0.0 and (B - c) / ht > 0.1:
        hi = (c, B, -(B - c) / ht, np.log(1.0 + (B - c) / ht))
    r["piece"][j:j + 1] = [lo, hi]
    r["in_t"][j:j + 1] = [r["in_t"][j]] * 2


def gauss_piece_map(r, j, s, w):
    """(t, weight) of piece j of r at (s, w), a node of a rule on [0, 1] in the piece's variable."""
    A, B, lam, L = r["piece"][j]
    span = B - A
    if L == 0.0:
        th, dth = A + span * s, span * w
    else:
        e = np.exp(s * L)
        u = span * (e - 1.0) / abs(lam)
        th, dth = (A + u if lam > 0 else B - u), span * L * e / abs(lam) * w
    if r["in_t"][j]:
        return th, dth
    tc, D = r["eq"][:2]
    return tc + D * np.tan(th), dth * D / np.cos(th) ** 2


def gauss_pieces_node(r, k):
    """(t, weight) of node k of the gauss rule with pieces r (gauss_setup)."""
    start = 0
    for j, n in enumerate(r["count"]):
        if k < start + n or j == len(r["count"]) - 1:
            break
        start += n
    return gauss_piece_map(r, j, *gauss_unit(k - start, n))
