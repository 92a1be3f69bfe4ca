"""Validation of LTSD tables on real polygons: a fixed random family of quads, their brute-force
HG integrals (ltsd.reference.polar_rule.hg_integral_reference) and a vectorized evaluation of the closed form.

Quad family (`quad_family(seed, count)`): rectangles (aspect 0.25-1) in the local frame z = wo,
centre direction uniform on the sphere (or near the horizon), distance log-uniform in [0.1, 10],
plane tilted 0-75 degrees from facing the point, emitting side toward it, scaled to a target
solid angle log-uniform in [0.01, 6] sr (a planar polygon subtends less than 2 pi, so the
issue's "0.01-10 sr" is capped at 6 sr). Thirds: entirely above the horizon, entirely below it,
straddling it (`kinds` 0, 1, 2).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ltsd.reference.polar_rule import hg_integral_reference
from ltsd.maths.polygon import solid_angle, split_at_horizon

KIND_NAMES = ("upper", "lower", "straddling")
MAX_SR = 6.0
Z = np.array([0.0, 0.0, 1.0])


def _tri_sa(a, b, c):
    la, lb, lc = (np.sqrt(np.sum(x * x, axis=-1)) for x in (a, b, c))
    det = np.sum(a * np.cross(b, c), axis=-1)
    den = la * lb * lc + np.sum(a * b, -1) * lc + np.sum(a * c, -1) * lb + np.sum(b * c, -1) * la
    return 2.0 * np.arctan2(det, den)


def _quad_sa(P):  # (..., 4, 3): solid angle of a planar convex quad (two signed triangles)
    return np.abs(_tri_sa(P[..., 0, :], P[..., 1, :], P[..., 2, :]) + _tri_sa(P[..., 0, :], P[..., 2, :], P[..., 3, :]))


def quad_family(seed: int = 2025, count: int = 1200):
    """(list of (4, 3) quads in the local frame, kinds (count,)). Deterministic for a seed."""
    rng = np.random.default_rng(seed)
    quads, kinds = [], []
    scales = np.geomspace(1e-3, 1e3, 400)
    corners = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    while len(quads) < count:
        kind = len(quads) % 3
        target = 10.0 ** rng.uniform(-2.0, np.log10(MAX_SR))
        dist = 10.0 ** rng.uniform(-1.0, 1.0)
        aspect = rng.uniform(0.25, 1.0)
        for _ in range(400):
            d = rng.normal(size=3)
            d /= np.linalg.norm(d)
            if kind == 2:
                d[2] *= 0.3
                d /= np.linalg.norm(d)
            elif (d[2] > 0.0) != (kind == 0):
                d[2] = -d[2]
            tilt = np.radians(rng.uniform(0.0, 75.0))
            q = np.cross(d, rng.normal(size=3))
            q /= np.linalg.norm(q)
            n = -(np.cos(tilt) * d + np.sin(tilt) * q)  # emitting side faces the point
            t = np.cross(n, q)
            t /= np.linalg.norm(t)
            b = np.cross(n, t)
            unit = (corners[:, :1] * t + corners[:, 1:] * aspect * b)  # CCW about n
            sa = _quad_sa(d * dist + scales[:, None, None] * dist * unit)
            i = int(np.searchsorted(sa, target))
            if i == 0 or i >= len(scales):
                continue
            fine = np.geomspace(scales[i - 1], scales[i], 200)
            j = min(int(np.searchsorted(_quad_sa(d * dist + fine[:, None, None] * dist * unit), target)), 199)
            P = d * dist + fine[j] * dist * unit
            z = P[:, 2]
            if (kind == 0 and z.min() > 0) or (kind == 1 and z.max() < 0) or (kind == 2 and z.min() < 0 < z.max()):
                quads.append(P)
                kinds.append(kind)
                break
    return quads, np.array(kinds)


# --------------------------------------------------------------------------- closed form, batched

K_PAD = 6


class Prepared:
    """Per quad: the two horizon parts (padded to K_PAD vertices by repeating the last one, which
    adds zero-length edges that contribute nothing) and their exact solid angles."""

    def __init__(self, quads):
        m = len(quads)
        self.parts = np.zeros((2, m, K_PAD, 3))
        self.S = np.zeros((2, m))
        for i, P in enumerate(quads):
            for h, part in enumerate(split_at_horizon(P)):
                if len(part) >= 3:
                    self.parts[h, i, :len(part)] = part
                    self.parts[h, i, len(part):] = part[-1]
                    self.S[h, i] = solid_angle(part)


def form_factor_batch(parts, alpha) -> np.ndarray:
    """E(M^-1 part) for parts (m, K, 3) in the upper hemisphere, M = diag(alpha, alpha, 1)."""
    Q = parts * np.array([1.0 / alpha, 1.0 / alpha, 1.0])
    a, b = Q, np.roll(Q, -1, axis=-2)
    c = np.cross(b - a, a)
    s = np.sqrt(np.sum(c * c, axis=-1))
    th = np.arctan2(s, np.sum(a * b, axis=-1))
    fz = np.where(s > 0.0, c[..., 2] * th / np.where(s > 0.0, s, 1.0), 0.0)
    return np.abs(fz.sum(-1)) / (2.0 * np.pi)


def ltsd_batch(prep: Prepared, rows) -> np.ndarray:
    """sum_h a_h S(A_h) + b_h E(M_h^-1 A_h) for every quad (affine rows (2, 3))."""
    out = np.zeros(prep.S.shape[1])
    for h, (alpha, a, b) in enumerate(np.asarray(rows, float)):
        out += a * prep.S[h] + b * form_factor_batch(prep.parts[h], alpha)
    return out


def references(quads, gs, *, progress: bool = True, desc: str = "HG reference") -> np.ndarray:
    """(len(quads), len(gs)) brute-force integrals of HG over each quad (wo = +z)."""
    gs = np.asarray(gs, float)
    out = np.empty((len(quads), len(gs)))
    for i, P in enumerate(tqdm(quads, desc=desc, disable=not progress, leave=False)):
        out[i] = hg_integral_reference(P, Z, gs)
    return out


def quad_errors(prep: Prepared, ref_col, rows) -> np.ndarray:
    """Relative error |closed form - reference| / reference per quad."""
    return np.abs(ltsd_batch(prep, rows) - ref_col) / ref_col


def summarize(err, kinds=None) -> dict:
    d = {"median": float(np.median(err)), "p95": float(np.percentile(err, 95)), "max": float(np.max(err))}
    if kinds is not None:
        for k, name in enumerate(KIND_NAMES):
            e = err[kinds == k]
            d[name] = {"median": float(np.median(e)), "p95": float(np.percentile(e, 95))}
    return d


def default_report_dir() -> Path:
    return Path(str(resources.files("ltsd.fit_tables"))) / "reports"
