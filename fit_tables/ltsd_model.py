"""The LTSD (Henyey-Greenstein) fit (SPEC §4): hemisphere targets, quadrature, the two model
forms, the fitting norm, the per-hemisphere optimizer, and the whole table (every g of the
symmetric grid fitted in turn, warm-started, mirrored for g < 0; the paper form's tail-scale
decision; per-g errors). `ltsd fit-ltsd` (fit_ltsd) is its command; the report re-runs it.

Everything here is rotationally symmetric about z = wo, so every hemisphere integral is a 1-D
integral in theta (dw = 2 pi sin(theta) dtheta). Per hemisphere, with c = cos(theta) measured in
that hemisphere (the lower one mirrored, z -> -z):

    upper (z > 0):  f_u(c) = hg(mu = -c, g)     (g > 0: the dim tail, growing toward the horizon)
    lower (mirror): f_l(c) = hg(mu = +c, g)     (g > 0: the forward peak at c = 1)

so f_u(c; g) = f_l(c; -g): the table for g < 0 is the table for |g| with the rows swapped.

Model per hemisphere (SPEC §4): q(w) = a + b D_alpha(w), D_alpha the LTC with
M = diag(alpha, alpha, 1) over max(cos, 0)/pi (ltsd.maths.phase.ltc_eval). Energy share conserved
exactly: integral_H q = 2 pi a + b = W_h, the HG energy in that hemisphere (closed form below).

Norm (decided by measurement, see the fit report): the relative pointwise L2 error over the
hemisphere, uniform in solid angle,

    err_h = sqrt( (1/2pi) integral_H ((q - f) / f)^2 dw ),

so every direction counts by its relative error, dim ones included (an energy-weighted norm
ignores them and over-estimates polygons away from the peak severalfold).

Quadrature: Gauss-Legendre in u with theta = w sinh(u), w = max(1 - |g|, 1e-3), over
u in [0, asinh((pi/2)/w)]. The substitution puts nodes at the scale of the HG peak (half-width
~ (1 - g)) and of the narrow LTC lobe near the pole, and spreads them log-like toward the horizon;
the integrands are smooth in u. 1024 nodes; the report measures the change against 4096.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.polynomial.legendre import leggauss
from scipy.optimize import minimize_scalar
from tqdm import tqdm

from ltsd.maths.phase import hg, ltc_eval
from . import ltsd_validate as V

TWO_PI = 2.0 * np.pi
N_THETA = 1024  # Gauss-Legendre nodes of the hemisphere quadrature
ALPHA_RANGE = (1e-4, 100.0)  # search range of the lobe's alpha
GLOBAL_SCAN = 64  # log-spaced alpha values of the safety scan at every g
BRENT_TOL = 1e-11


# --------------------------------------------------------------------------- targets

def hemisphere_energy(g: float) -> tuple[float, float]:
    """(W_upper, W_lower): exact HG energy in z > 0 (mu in [-1, 0]) and z < 0 (mu in [0, 1]).

    HG's CDF in mu: F(mu) = (1 - g^2) / (2g) [(1 + g^2 - 2 g mu)^(-1/2) - 1/(1 + g)], F(1) = 1.
    """
    g = float(g)
    if abs(g) < 1e-8:  # series: F(0) = 1/2 - 3g/4 + O(g^3)
        wu = 0.5 - 0.75 * g
    else:
        wu = (1.0 - g * g) / (2.0 * g) * (1.0 / np.sqrt(1.0 + g * g) - 1.0 / (1.0 + g))
    return wu, 1.0 - wu


def target(g: float, hemi: str, c) -> np.ndarray:
    """HG on the hemisphere `hemi` ("upper" or "lower", mirrored) at c = cos(theta) there."""
    return hg(-np.asarray(c) if hemi == "upper" else np.asarray(c), g)


@dataclass(frozen=True)
class Quadrature:
    """Nodes of integral_H F(w) dw = sum F(c_i) dw_i over a hemisphere."""

    c: np.ndarray   # cos theta
    s: np.ndarray   # sin theta
    dw: np.ndarray  # solid-angle weights (sum = 2 pi)

    def lobe(self, alpha) -> np.ndarray:
        """D_alpha at the nodes (the shipped ltsd.maths.phase.ltc_eval, the shader's twin)."""
        return ltc_eval(np.stack([self.s, np.zeros_like(self.s), self.c], axis=-1), alpha)


@lru_cache(maxsize=8)
def _gauss(n: int):
    return leggauss(n)


def quadrature(g: float, n: int = N_THETA) -> Quadrature:
    w = max(1.0 - abs(float(g)), 1e-3)
    umax = np.arcsinh(0.5 * np.pi / w)
    x, wt = _gauss(n)
    u = 0.5 * umax * (x + 1.0)
    th = w * np.sinh(u)
    dw = TWO_PI * np.sin(th) * w * np.cosh(u) * (0.5 * umax * wt)
    return Quadrature(np.cos(th), np.sin(th), dw)


# --------------------------------------------------------------------------- errors

def pointwise_errors(f, q, quad: Quadrature) -> dict:
    """rel_rms: the fitted norm sqrt(mean_H ((q-f)/f)^2); l2_rel: ||q - f||_2 / ||f||_2 over H;
    max_rel: max |q - f| / f. Also the pieces needed to combine hemispheres into the sphere."""
    r = (q - f) / f
    return {"rel_rms": float(np.sqrt(np.sum(r * r * quad.dw) / TWO_PI)),
            "l2_rel": float(np.sqrt(np.sum((q - f) ** 2 * quad.dw) / np.sum(f * f * quad.dw))),
            "max_rel": float(np.max(np.abs(r))),
            "_e2": float(np.sum((q - f) ** 2 * quad.dw)), "_f2": float(np.sum(f * f * quad.dw)),
            "_r2": float(np.sum(r * r * quad.dw))}


def sphere_errors(eu: dict, el: dict) -> dict:
    return {"rel_rms": float(np.sqrt((eu["_r2"] + el["_r2"]) / (2 * TWO_PI))),
            "l2_rel": float(np.sqrt((eu["_e2"] + el["_e2"]) / (eu["_f2"] + el["_f2"]))),
            "max_rel": max(eu["max_rel"], el["max_rel"])}


def public(err: dict) -> dict:
    return {k: v for k, v in err.items() if not k.startswith("_")}


def row_errors(g: float, rows, quad: Quadrature | None = None) -> dict:
    """Pointwise errors of affine rows (2, 3) at g, both hemispheres and the whole sphere."""
    quad = quadrature(g) if quad is None else quad
    out = {}
    for hemi, (alpha, a, b) in zip(("upper", "lower"), np.asarray(rows, float)):
        out[hemi] = pointwise_errors(target(g, hemi, quad.c), a + b * quad.lobe(alpha), quad)
    out["sphere"] = sphere_errors(out["upper"], out["lower"])
    return {k: public(v) for k, v in out.items()}


# --------------------------------------------------------------------------- fitting

@dataclass
class HemiFit:
    alpha: float
    a: float
    b: float
    objective: float  # the fitted norm (rel_rms for beta = 0)
    restarted: bool = False  # the global scan found a better basin than the warm start


def _model(mode: str, W: float, tail_scale: float | None):
    """b(alpha-independent constraints) for the fixed-amplitude modes: (a, b) or None (free b)."""
    if mode == "ltc":  # paper peak lobe: pure LTC carrying the whole share
        return 0.0, W
    if mode == "tail_fixed":  # paper tail lobe amp (S - c E): amp (2 pi - c) = W
        amp = W / (TWO_PI - tail_scale)
        return amp, -tail_scale * amp
    return None


def fit_hemisphere(f, W: float, quad: Quadrature, mode: str = "affine", *, alpha0: float = 1.0,
                   tail_scale: float | None = None, beta: float = 0.0) -> HemiFit:
    """Fit q = a + b D_alpha to f on one hemisphere with 2 pi a + b = W.

    mode: "affine" (b free: closed-form least squares for each alpha, then 1-D search over
    log alpha), "tail_fitted" (affine with b <= 0: the paper's amp (S - c E) with a fitted
    c >= 0), "tail_fixed" (paper tail with the given tail_scale c), "ltc" (paper peak: a = 0,
    b = W). Weight of the squared relative error: dw f^beta (beta = 0: the shipped norm; the
    report's norm study uses beta = 1, energy-weighted, and 2, absolute L2).
    Search: from the warm start alpha0 a bracket is walked downhill and refined by Brent; a
    log-spaced scan over ALPHA_RANGE guards against a better basin elsewhere.
    """
    wr = quad.dw * f ** (beta - 2.0)
    fixed = _model(mode, W, tail_scale)
    base = W / TWO_PI - f  # the residual of b = 0 (a = W / 2pi)

    def solve(la):
        D = quad.lobe(np.exp(la))
        if fixed is not None:
            a, b = fixed
        else:
            h = D - 1.0 / TWO_PI
            b = -np.sum(wr * base * h) / np.sum(wr * h * h)
            if mode == "tail_fitted":
                b = min(b, 0.0)
            a = (W - b) / TWO_PI
        res = a + b * D - f
        return a, b, float(np.sum(wr * res * res) / np.sum(quad.dw * f ** beta))

    obj = lambda la: solve(la)[2]  # noqa: E731
    lo, hi = np.log(ALPHA_RANGE[0]), np.log(ALPHA_RANGE[1])

    def local(la0):
        la0 = float(np.clip(la0, lo, hi))
        h = 0.02
        f0 = obj(la0)
        fl, fr = obj(la0 - h), obj(la0 + h)
        if fl >= f0 <= fr:
            bracket = (la0 - h, la0, la0 + h)
        else:
            step = -h if fl < fr else h
            x0, x1, f1 = la0, la0 + step, min(fl, fr)
            while True:
                step *= 2.0
                x2 = float(np.clip(x1 + step, lo, hi))
                f2 = obj(x2)
                if f2 >= f1 or x2 in (lo, hi):
                    break
                x0, x1, f1 = x1, x2, f2
            bracket = tuple(sorted((x0, x1, x2)))
            if not (obj(bracket[1]) <= min(obj(bracket[0]), obj(bracket[2]))):
                return min(bracket, key=obj)
        r = minimize_scalar(obj, bracket=bracket, method="brent", tol=BRENT_TOL)
        return float(r.x)

    la = local(np.log(alpha0))
    grid = np.linspace(lo, hi, GLOBAL_SCAN)
    vals = np.array([obj(x) for x in grid])
    restarted = False
    if vals.min() < obj(la) * (1.0 - 1e-6) - 1e-300:
        la2 = local(grid[int(np.argmin(vals))])
        if obj(la2) < obj(la):
            la, restarted = la2, True
    a, b, e = solve(la)
    return HemiFit(float(np.exp(la)), float(a), float(b), float(np.sqrt(e)), restarted)


def rows_of(fit_u: HemiFit, fit_l: HemiFit) -> np.ndarray:
    return np.array([[fit_u.alpha, fit_u.a, fit_u.b], [fit_l.alpha, fit_l.a, fit_l.b]])


TAIL_SCALES = {"1": 1.0, "pi": np.pi, "fitted": None}


def fit_g(g: float, form: str, *, warm=None, tail_scale: str = "fitted", beta: float = 0.0,
          quad: Quadrature | None = None) -> tuple[np.ndarray, np.ndarray | None, dict]:
    """Fit both hemispheres at g >= 0. Returns (affine rows (2, 3), paper rows or None, info).

    warm: previous rows (2, 3) for the warm start (alpha of each hemisphere), or None.
    Paper rows are (alpha, amplitude, tail_scale) with tail_scale = -1 marking the peak lobe
    (ltsd.maths.ltsd.paper_to_affine). At g = 0 HG is the constant 1/4pi: the affine fit is exact
    with b = 0 (alpha is then arbitrary and kept at the g -> 0 limit 1, where D_1 = cos/pi is
    HG's first-order term); the paper form still fits its peak lobe.
    """
    if g < 0:
        raise ValueError("fit_g fits g >= 0; g < 0 is the mirror image")
    quad = quadrature(g) if quad is None else quad
    Wu, Wl = hemisphere_energy(g)
    fu, fl = target(g, "upper", quad.c), target(g, "lower", quad.c)
    au0, al0 = (1.0, 1.0) if warm is None else (float(warm[0][0]), float(warm[1][0]))
    info = {"restarts": 0}
    if form == "affine":
        if g == 0.0:
            return np.array([[1.0, 1.0 / (4 * np.pi), 0.0]] * 2), None, info
        up = fit_hemisphere(fu, Wu, quad, "affine", alpha0=au0, beta=beta)
        low = fit_hemisphere(fl, Wl, quad, "affine", alpha0=al0, beta=beta)
        info["restarts"] = int(up.restarted) + int(low.restarted)
        return rows_of(up, low), None, info
    if form != "paper":
        raise ValueError(form)
    c = TAIL_SCALES[tail_scale]
    if c is None:
        if g == 0.0:
            up = HemiFit(1.0, Wu / TWO_PI, 0.0, 0.0)
        else:
            up = fit_hemisphere(fu, Wu, quad, "tail_fitted", alpha0=au0, beta=beta)
        c_fit = -up.b / up.a
    else:
        up = fit_hemisphere(fu, Wu, quad, "tail_fixed", alpha0=au0, tail_scale=c, beta=beta)
        c_fit = c
    low = fit_hemisphere(fl, Wl, quad, "ltc", alpha0=al0, beta=beta)
    info["restarts"] = int(up.restarted) + int(low.restarted)
    paper = np.array([[up.alpha, up.a, c_fit], [low.alpha, low.b, -1.0]])
    return rows_of(up, low), paper, info


def symmetric_grid(g_max: float, k: int) -> np.ndarray:
    """Uniform grid over [-g_max, g_max], exactly antisymmetric (g[k-1-i] == -g[i])."""
    g = g_max * np.linspace(-1.0, 1.0, k)
    half = k // 2
    g[:half] = -g[::-1][:half]
    if k % 2:
        g[half] = 0.0
    return g


def mirror_rows(rows) -> np.ndarray:
    """Rows at -g from rows at g: the hemispheres swap (f_u(c; g) = f_l(c; -g))."""
    return np.asarray(rows)[::-1].copy()


# --------------------------------------------------------------------------- the whole table

G_MAX = 0.99
K_FULL = 257
K_QUICK = 9  # a subset of the full grid: (K_FULL - 1) is a multiple of (K_QUICK - 1)
TAIL_DECISION = {"g": [0.3, 0.6, 0.9], "seed": 77, "count": 240,
                 "rule": "lowest mean (over g) of the median relative error of the polygon integral; "
                         "ties by the mean 95th percentile"}


def fit_table(form: str, k: int = K_FULL, g_max: float = G_MAX, tail_scale: str = "fitted", *,
              progress: bool = True):
    """(g (k,), rows (k, 2, 3), paper rows or None, info). Fits g >= 0 upward, mirrors g < 0."""
    g = symmetric_grid(g_max, k)
    rows = np.zeros((k, 2, 3))
    paper = np.zeros((k, 2, 3)) if form == "paper" else None
    pos = np.flatnonzero(g >= 0.0)  # ascending, starts at g = 0 (k odd)
    warm, restarts = None, 0
    for i in tqdm(pos, desc=f"fit-ltsd {form}", disable=not progress, unit="g"):
        r, p, info = fit_g(float(g[i]), form, warm=warm, tail_scale=tail_scale)
        restarts += info["restarts"]
        if k - 1 - i != i:  # g = 0 keeps the g >= 0 rows (Algorithm 1's "g >= 0" branch)
            rows[k - 1 - i] = mirror_rows(r)
            if paper is not None:
                paper[k - 1 - i] = mirror_rows(p)
        rows[i] = r
        if paper is not None:
            paper[i] = p
        warm = r
    return g, rows, paper, {"global_restarts": restarts}


def per_g_errors(g, rows) -> dict:
    """Pointwise errors of the stored rows at each grid g (computed at g < 0 too, not mirrored)."""
    out = {"g": [float(x) for x in g]}
    for hemi in ("upper", "lower", "sphere"):
        out[hemi] = {key: [] for key in ("rel_rms", "l2_rel", "max_rel")}
    for gi, r in zip(g, rows):
        e = row_errors(float(gi), r)
        for hemi in ("upper", "lower", "sphere"):
            for key in ("rel_rms", "l2_rel", "max_rel"):
                out[hemi][key].append(float(f"{e[hemi][key]:.5g}"))
    return out


def decide_tail_scale(progress: bool = True) -> tuple[str, dict]:
    """Fit the paper form's tail with c = 1, c = pi and a fitted c at TAIL_DECISION['g'] and
    measure the relative error of the polygon integral on a fixed quad family (brute-force
    reference); return the winner by TAIL_DECISION['rule'] and the measurements."""
    quads, kinds = V.quad_family(TAIL_DECISION["seed"], TAIL_DECISION["count"])
    prep = V.Prepared(quads)
    ref = V.references(quads, TAIL_DECISION["g"], progress=progress, desc="tail-scale reference")
    measured = {}
    for name in TAIL_SCALES:
        meds, p95s, per_g = [], [], []
        for j, gj in enumerate(TAIL_DECISION["g"]):
            rows, paper, _ = fit_g(gj, "paper", tail_scale=name)
            s = V.summarize(V.quad_errors(prep, ref[:, j], rows))
            tail_err = row_errors(gj, rows)["upper"]["rel_rms"]
            meds.append(s["median"])
            p95s.append(s["p95"])
            per_g.append({"g": gj, "quad_median": round(s["median"], 5), "quad_p95": round(s["p95"], 5),
                          "tail_rel_rms": round(tail_err, 5), "c": round(float(paper[0, 2]), 5)})
        measured[name] = {"mean_median": round(float(np.mean(meds)), 5), "mean_p95": round(float(np.mean(p95s)), 5),
                          "per_g": per_g}
    choice = min(measured, key=lambda n: (measured[n]["mean_median"], measured[n]["mean_p95"]))
    return choice, measured
