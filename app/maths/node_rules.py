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


def pull_cdf(c2, gp, s, th):
    psi = 2.0 * np.sin(0.5 * (0.5 * np.pi + s * th))
    return psi / np.sqrt(c2 + gp * psi * psi)


def pull_pdf(r, th):
    """The HG pull's density in theta on the lit segment."""
    phi = 0.5 * np.pi + r["s"] * th
    psi = 2.0 * np.sin(0.5 * phi)
    q = r["c2"] + r["gp"] * psi * psi
    return r["c2"] * q ** -1.5 * np.cos(0.5 * phi) / abs(r["y1"] - r["y0"])


def phase_setup(o, d, iv, c, radius, plane, two_sided, g, N):
    """(constants, lit segment) of the "phase" rule for one light (PhaseNodes in the GLSL)."""
    seg = lit_segment(o, d, iv, plane, two_sided)
    eq = equiangular_setup(o, d, seg, c, radius)
    ag = min(abs(g), 0.999)
    r = {"eq": eq, "s": -1.0 if g < 0.0 else 1.0, "c2": (1.0 - ag) ** 2, "gp": ag * (1.0 + radius * radius / eq[1] ** 2)}
    r["y0"], r["y1"] = pull_cdf(r["c2"], r["gp"], r["s"], eq[2]), pull_cdf(r["c2"], r["gp"], r["s"], eq[3])
    r["Nh"] = N // 2 if ag >= PHASE_G_MIN and abs(r["y1"] - r["y0"]) > 1e-6 else 0
    return r, seg


def phase_node(r, k, N):
    """(t, weight) of node k of N: equiangular midpoints, then the pull's (balance heuristic)."""
    tc, D, a, b = r["eq"]
    Ne, Nh = N - r["Nh"], r["Nh"]
    if k < Ne:
        th = a + (k + 0.5) * (b - a) / Ne
    else:
        y = r["y0"] + (k - Ne + 0.5) * (r["y1"] - r["y0"]) / Nh
        psi = np.sqrt(r["c2"]) * y / np.sqrt(max(1.0 - r["gp"] * y * y, 1e-30))
        th = float(np.clip(r["s"] * (2.0 * np.arcsin(min(0.5 * psi, 1.0)) - 0.5 * np.pi), min(a, b), max(a, b)))
    dens = Ne / (b - a) + (Nh * pull_pdf(r, th) if Nh > 0 else 0.0)
    return tc + D * np.tan(th), D / np.cos(th) ** 2 / dens
