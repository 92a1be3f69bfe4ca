"""Issue 10, item 3: the forward peak at high |g|. Does a second LTC lobe on the peak hemisphere
(one more form-factor evaluation), or a single lobe fitted on polygon-integral error, pay for
its cost?

    python -m ltsd.fit_tables.ltsd_peak [--count 1200] [--out fit_tables/reports/ltsd_peak.md]

Models of the peak hemisphere (the lower one for g > 0; the tail hemisphere keeps the shipped
row in every variant), c = cos(theta) there, D_alpha the LTC of ltsd.maths.phase.ltc_eval:

- shipped   a + b D_alpha1, fitted on the relative pointwise L2 norm (the shipped table, read
            through LTSDTable.params exactly as the shader interpolates it);
- two-lobe  a + b1 D_alpha1 + b2 D_alpha2, same norm, same exact energy share
            2 pi a + b1 + b2 = W_peak; (a, b1, b2) by constrained least squares for each
            (alpha1, alpha2), which are searched by Nelder-Mead in log alpha from several
            starts;
- polyfit   a + b D_alpha (one lobe, no extra cost), (alpha, b) chosen to minimise the mean
            squared relative polygon-integral error over a *fitting* quad family (seed 7,
            disjoint from the validation family), energy share kept exact;
- two-polyfit  the two-lobe model fitted the same way on polygon-integral error.

Validation: the fit report's quad family (ltsd.fit_tables.ltsd_validate.quad_family, seed
2025) against the brute-force ltsd.reference.polar_rule.hg_integral_reference, relative error per quad:
median and 95th percentile, overall and for quads on the peak side (entirely below the
horizon) and straddling it. The polygon integrals use the same per-hemisphere parts and batched
form factors as the fit report (ltsd_validate.Prepared / form_factor_batch), so the figures for
the shipped model reproduce the report's table.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

from ltsd import __version__
from ltsd.maths.tables import PEAK_KIND, load_ltsd, load_peak, peak_table_path, save_table
from . import ltsd_model as M
from . import ltsd_validate as V
from .ltsd_validate import default_report_dir

PEAK_G = (0.7, 0.8, 0.9, 0.95)
VALIDATION_SEED = 2025  # the fit report's family
FIT_SEED = 7            # fitting family for the polygon-error fits (disjoint from validation)


# --------------------------------------------------------------------------- pointwise two-lobe fit

def peak_weight(g: float) -> float:
    """Weight lambda of the absolute term in the two-lobe norm (see _two_lobe_solve): 0 up to
    |g| = 0.85 (there the relative norm alone keeps ||q - p|| / ||p|| under 2%), ramping to 1 at
    0.95, where the relative norm alone leaves 11% in the tip of the peak (the narrow lobe's
    height at theta = 0) while its relative RMS is 1.8%."""
    return float(np.clip((abs(g) - 0.85) / 0.1, 0.0, 1.0))


def _two_lobe_solve(f, W, quad, la1, la2, lam=0.0):
    """(a, b1, b2, objective) minimising the pointwise norm
    int ((q - f) / f)^2 dw / 2 pi + lam int (q - f)^2 dw / int f^2 dw
    (squared relative RMS + lam x squared relative L2) with 2 pi a + b1 + b2 = W: a weighted
    least-squares problem in (b1, b2) for fixed lobes, solved in closed form."""
    wr = quad.dw / (f * f) + lam * M.TWO_PI * quad.dw / np.sum(quad.dw * f * f)
    D1, D2 = quad.lobe(np.exp(la1)), quad.lobe(np.exp(la2))
    h1, h2 = D1 - 1.0 / M.TWO_PI, D2 - 1.0 / M.TWO_PI
    base = W / M.TWO_PI - f
    A = np.array([[np.sum(wr * h1 * h1), np.sum(wr * h1 * h2)], [np.sum(wr * h1 * h2), np.sum(wr * h2 * h2)]])
    rhs = -np.array([np.sum(wr * base * h1), np.sum(wr * base * h2)])
    try:
        b1, b2 = np.linalg.solve(A, rhs)
    except np.linalg.LinAlgError:
        b1, b2 = np.linalg.lstsq(A, rhs, rcond=None)[0]
    a = (W - b1 - b2) / M.TWO_PI
    res = a + b1 * D1 + b2 * D2 - f
    return a, b1, b2, float(np.sum(wr * res * res) / M.TWO_PI)


C_OFF = 0.005  # below this share of the peak hemisphere's energy the narrow lobe is dropped (g_on)


def fit_peak_table(progress: bool = True):
    """(g, params (n, 2, 3), lobe2 (n, 2, 3), info): the two-lobe peak table on the shipped grid.

    Walks g from g_max down, each two-lobe fit warm-started from the previous one (lobes sorted
    narrow / wide, so the branch is followed continuously). Going down, the narrow lobe's share
    fades and the wide lobe turns into the shipped one-lobe fit; g_on is the first g (from
    above) where the narrow lobe carries less than C_OFF of the hemisphere's energy. Below g_on
    the rows are the shipped ones and the second lobe is zero; g < 0 is the mirror image."""
    from tqdm import tqdm

    base = load_ltsd("affine")
    g = base.g
    rows = base.rows.copy()
    lobe2 = np.zeros_like(rows)
    lobe2[:, :, 0] = 1.0
    k = len(g)
    pos = np.flatnonzero(g > 0.0)[::-1]
    x = None
    g_on = None
    for i in tqdm(pos, desc="two-lobe peak fit", disable=not progress, unit="g"):
        gi = float(g[i])
        quad = M.quadrature(gi)
        f = M.target(gi, "lower", quad.c)
        W = M.hemisphere_energy(gi)[1]
        lam = peak_weight(gi)
        obj = lambda z: _two_lobe_solve(f, W, quad, z[0], z[1], lam)[3]  # noqa: E731
        starts = [x] if x is not None else [np.log([base.rows[i, 1, 0] * s1, base.rows[i, 1, 0] * s2])
                                              for s1, s2 in ((0.5, 6.0), (0.3, 3.0), (0.8, 8.0))]
        best = None
        for x0 in starts:
            r = minimize(obj, x0, method="Nelder-Mead", options={"xatol": 1e-9, "fatol": 1e-16, "maxiter": 6000})
            if best is None or r.fun < best.fun:
                best = r
        x = np.sort(best.x)  # (narrow, wide)
        a, c, b, _ = _two_lobe_solve(f, W, quad, x[0], x[1], lam)
        if c < C_OFF * W:
            g_on = float(g[i + 1]) if i + 1 < k else None
            break
        rows[i, 1] = [np.exp(x[1]), a, b]
        lobe2[i, 1] = [np.exp(x[0]), c, 0.0]
        j = k - 1 - i
        rows[j] = M.mirror_rows(rows[i])
        lobe2[j] = M.mirror_rows(lobe2[i])
    return g, rows, lobe2, {"g_on": g_on, "c_off": C_OFF}


def save_peak_table(path=None, progress: bool = True) -> dict:
    t0 = time.perf_counter()
    g, rows, lobe2, info = fit_peak_table(progress)
    errs = {"g": [], "peak_rel_rms_one": [], "peak_rel_rms_two": [], "peak_l2_rel_one": [], "peak_l2_rel_two": []}
    base = load_ltsd("affine")
    for i in np.flatnonzero(g >= 0.0):
        gi = float(g[i])
        quad = M.quadrature(gi)
        f = M.target(gi, "lower", quad.c)
        q1 = base.rows[i, 1, 1] + base.rows[i, 1, 2] * quad.lobe(base.rows[i, 1, 0])
        q2 = rows[i, 1, 1] + rows[i, 1, 2] * quad.lobe(rows[i, 1, 0]) + lobe2[i, 1, 1] * quad.lobe(lobe2[i, 1, 0])
        errs["g"].append(gi)
        for name, q in (("one", q1), ("two", q2)):
            e = M.pointwise_errors(f, q, quad)
            errs[f"peak_rel_rms_{name}"].append(e["rel_rms"])
            errs[f"peak_l2_rel_{name}"].append(e["l2_rel"])
    meta = {"kind": PEAK_KIND, "form": "affine", "generator": "ltsd.fit_tables.ltsd_peak", "generator_version": 2,
            "ltsd_version": __version__, "base_table": str(base.path.name if base.path else None),
            "model": "peak hemisphere a S + b E(M^-1 A) + c E(N^-1 A) (wide lobe alpha, narrow lobe beta); "
                     "tail hemisphere and |g| < g_on: the shipped rows, c = 0",
            "norm": "squared relative pointwise L2 (relative RMS, the shipped fit's norm) + lambda(g) x squared "
                    "||q - p|| / ||p||, lambda = clip((|g| - 0.85) / 0.1, 0, 1); energy share exact",
            "optimizer": "Nelder-Mead in (log beta, log alpha), closed-form constrained least squares for (a, b, c), "
                         "warm-started walking g down from g_max",
            **info, "fit_errors": errs, "seconds": time.perf_counter() - t0}
    path = Path(path) if path else peak_table_path()
    save_table(path, {"g": g, "params": rows, "lobe2": lobe2}, meta)
    return meta


# --------------------------------------------------------------------------- polygon-integral fits

class Family:
    """A quad family with its peak-side parts, tail-side closed form and reference integrals."""

    def __init__(self, seed: int, count: int, gs, progress=True):
        self.quads, self.kinds = V.quad_family(seed, count)
        self.prep = V.Prepared(self.quads)
        self.gs = list(gs)
        self.ref = V.references(self.quads, self.gs, progress=progress, desc=f"HG reference (seed {seed})")

    def col(self, g):
        return self.ref[:, self.gs.index(g)]


def peak_integral(prep: V.Prepared, a: float, lobes) -> np.ndarray:
    """a S + sum_k b_k E(M_k^-1 A) over the lower (peak, g > 0) part of every quad."""
    out = a * prep.S[1]
    for alpha, b in lobes:
        out = out + b * V.form_factor_batch(prep.parts[1], alpha)
    return out


def tail_integral(prep: V.Prepared, row) -> np.ndarray:
    alpha, a, b = row
    return a * prep.S[0] + b * V.form_factor_batch(prep.parts[0], alpha)


def total(prep, tail_row, a, lobes):
    # each hemisphere's part clamped at 0, as glsl/ltsd.glsl does
    return np.maximum(tail_integral(prep, tail_row), 0.0) + np.maximum(peak_integral(prep, a, lobes), 0.0)


def fit_polygon(fam: Family, g: float, tail_row, start, n_lobes: int):
    """Minimise mean(((closed form - ref)/ref)^2) over the fitting family, energy kept exact.
    Parameters: log alphas and the free b's (a follows from the energy share)."""
    W = M.hemisphere_energy(g)[1]
    ref = fam.col(g)
    tail = np.maximum(tail_integral(fam.prep, tail_row), 0.0)
    cache = {}

    def E(alpha):
        k = round(float(np.log(alpha)), 12)
        if k not in cache:
            cache[k] = V.form_factor_batch(fam.prep.parts[1], alpha)
        return cache[k]

    def unpack(x):
        las, bs = x[:n_lobes], x[n_lobes:]
        a = (W - np.sum(bs)) / M.TWO_PI
        return a, list(zip(np.exp(las), bs))

    def obj(x):
        a, lobes = unpack(x)
        peak = a * fam.prep.S[1] + sum(b * E(al) for al, b in lobes)
        est = tail + np.maximum(peak, 0.0)
        r = (est - ref) / ref
        if len(cache) > 4000:
            cache.clear()
        return float(np.mean(r * r))

    best = None
    for x0 in start:
        r = minimize(obj, np.asarray(x0, float), method="Nelder-Mead",
                     options={"xatol": 1e-6, "fatol": 1e-12, "maxiter": 3000 * n_lobes})
        if best is None or r.fun < best.fun:
            best = r
    a, lobes = unpack(best.x)
    return a, [(float(al), float(b)) for al, b in lobes], float(best.fun)


# --------------------------------------------------------------------------- the study

def summarize(err, kinds):
    s = V.summarize(err, kinds)
    return {"median": s["median"], "p95": s["p95"], "peak_median": s["lower"]["median"], "peak_p95": s["lower"]["p95"],
            "straddling_p95": s["straddling"]["p95"]}


def study(count: int = 1200, fit_count: int = 600, progress: bool = True, peak_path=None) -> dict:
    t0 = time.perf_counter()
    table = load_ltsd("affine")
    peak = load_peak(peak_path)
    val = Family(VALIDATION_SEED, count, PEAK_G, progress)
    fit = Family(FIT_SEED, fit_count, PEAK_G, progress)
    out = {"count": count, "fit_count": fit_count, "g": {}}
    for g in PEAK_G:
        rows = table.params(g)
        tail_row = rows[0]
        alpha1, a1, b1 = rows[1]
        res = {"shipped": {"alpha": alpha1, "a": a1, "b": b1}}
        variants = {"shipped": (a1, [(alpha1, b1)])}
        prow, plobe = peak.params(g)  # the shipped two-lobe table, interpolated as the shader does
        tw = {"alpha1": prow[1, 0], "a": prow[1, 1], "b1": prow[1, 2], "alpha2": plobe[1, 0], "b2": plobe[1, 1]}
        res["two_lobe"] = dict(tw)
        variants["two_lobe"] = (tw["a"], [(tw["alpha1"], tw["b1"]), (tw["alpha2"], tw["b2"])])
        a, lobes, f = fit_polygon(fit, g, tail_row, [[np.log(alpha1), b1], [np.log(alpha1 * 0.7), b1], [np.log(alpha1 * 1.4), b1]], 1)
        res["polyfit"] = {"alpha": lobes[0][0], "a": a, "b": lobes[0][1], "fit_objective": f}
        variants["polyfit"] = (a, lobes)
        starts = [[np.log(tw["alpha1"]), np.log(tw["alpha2"]), tw["b1"], tw["b2"]],
                  [np.log(alpha1), np.log(alpha1 * 0.3), b1 * 0.7, b1 * 0.3]]
        a, lobes, f = fit_polygon(fit, g, tail_row, starts, 2)
        res["two_polyfit"] = {"alpha1": lobes[0][0], "b1": lobes[0][1], "alpha2": lobes[1][0], "b2": lobes[1][1],
                              "a": a, "fit_objective": f}
        variants["two_polyfit"] = (a, lobes)
        quad = M.quadrature(g)
        fl = M.target(g, "lower", quad.c)
        for name, (a, lobes) in variants.items():
            q = a + sum(b * quad.lobe(al) for al, b in lobes)
            pw = M.pointwise_errors(fl, q, quad)
            err = np.abs(total(val.prep, tail_row, a, lobes) - val.col(g)) / val.col(g)
            res[name]["validation"] = summarize(err, val.kinds)
            res[name]["peak_pointwise"] = {"rel_rms": pw["rel_rms"], "l2_rel": pw["l2_rel"]}
        out["g"][str(g)] = res
        if progress:
            print(f"g = {g}: " + ", ".join(f"{k} p95 {v['validation']['p95']:.2%}" for k, v in res.items()), flush=True)
    out["seconds"] = time.perf_counter() - t0
    return out


def markdown(res: dict, cost: dict | None = None) -> str:
    lines = ["| g | model | lobes on the peak side | quad median | quad 95th | peak-side quads median / 95th | "
             "straddling 95th | peak pointwise rel. RMS / L2 |", "|---|---|---|---|---|---|---|---|"]
    names = {"shipped": "shipped (one lobe, pointwise fit)", "two_lobe": "two lobes, pointwise fit (ltsd_hg_peak2.npz)",
             "polyfit": "one lobe, fitted on polygon error", "two_polyfit": "two lobes, fitted on polygon error"}
    for g, r in res["g"].items():
        for k, label in names.items():
            v = r[k]["validation"]
            pw = r[k]["peak_pointwise"]
            n = 2 if k.startswith("two") else 1
            lines.append(f"| {float(g):.2f} | {label} | {n} | {v['median']:.2%} | {v['p95']:.2%} | "
                         f"{v['peak_median']:.2%} / {v['peak_p95']:.2%} | {v['straddling_p95']:.2%} | "
                         f"{pw['rel_rms']:.2%} / {pw['l2_rel']:.2%} |")
    return "\n".join(lines)


REPORT_NAME = "ltsd_peak.md"


def report_markdown(res: dict, render: dict | None) -> str:
    """fit_tables/reports/ltsd_peak.md: the before/after table, the render-level effect and cost,
    the decision."""
    pk = load_peak()
    L = ["# Peak lobe at high |g| (issue 10, item 3)", "",
         "Generated by `python -m ltsd.fit_tables.ltsd_peak --report` (fit_tables/ltsd_peak.py). The HG forward "
         "peak falls as theta^-3, one LTC lobe as theta^-4: at g >= 0.7 the polygon-integral error of the shipped "
         "one-lobe table concentrates on the peak side. Variants of the peak hemisphere (the tail hemisphere keeps "
         "the shipped row in all of them):", "",
         "- **shipped**: one lobe `a + b D_alpha`, relative pointwise L2 fit (`ltsd_hg_affine.npz`);",
         "- **two lobes, pointwise fit** (`ltsd_hg_peak2.npz`, shipped as `render.peak = \"two\"`): "
         "`a + b D_alpha + c D_beta`, exact energy share, norm: the shipped fit's squared relative RMS + lambda(g) x "
         "squared ||q - p|| / ||p|| (lambda = 0 up to |g| = 0.85, ramping to 1 at 0.95, so the tip of the peak is "
         "fitted too); fitted walking g down from 0.99 with warm "
         "starts, so the narrow lobe fades continuously and the wide one becomes the one-lobe fit; the second lobe "
         f"is dropped (c = 0, shipped rows) below g_on = {pk.meta.get('g_on'):.4f}, where it carries < "
         f"{100 * pk.meta.get('c_off', 0):.1f}% of the peak hemisphere's energy. Cost: one more form factor "
         "(the horizon-split edge sum) per polygon evaluation, only for |g| >= g_on;",
         "- **one lobe, fitted on polygon error**: (alpha, b) minimising the mean squared relative error of the "
         "polygon integral over a *fitting* family of quads (seed 7, disjoint from the validation family); no "
         "extra cost;",
         "- **two lobes, fitted on polygon error**: the two-lobe model fitted the same way.", "",
         f"Validation: the fit report's quad family (seed {VALIDATION_SEED}, {res['count']} quads; polygon-error "
         f"fits on {res['fit_count']} quads of seed {FIT_SEED}), relative error of `integral_A p` against the "
         "brute-force `hg_integral_reference`; tables read through their interpolation at each g (between grid "
         "points), as the shader reads them. Peak-side quads: entirely below the horizon (g > 0).", "",
         markdown(res), "",
         "## Decision", "",
         "The two-lobe table, fitted pointwise, is kept and is the default (`render.peak = \"two\"`) for the "
         "affine form: at g = 0.9 it cuts the 95th percentile of the polygon-integral error from 13% to 2.2% and at "
         "0.95 from 16% to 3.2%, for one more form factor per evaluation only where |g| >= g_on (frame time "
         "1.03-1.06x on the g = 0.9 scenes, below). Fitting one lobe on polygon error instead costs nothing but "
         "does not help (11-19% 95th percentile at g >= 0.9: the single lobe's theta^-4 tail is the limit, not the "
         "norm). Two lobes fitted on polygon error are about as good as the pointwise two-lobe fit on this family "
         "but need a quad family to fit on (their figures depend on its choice) and are worse in the peak's "
         "pointwise shape at 0.95 (9.4% vs 3.0% ||q - p|| / ||p||), so the pointwise fit is shipped.", ""]
    if render:
        L += ["## Render level (docs/accuracy.md)", "",
              "LTSD N = 32 uniform, centroid T(A), against `ltsd compare`'s unshadowed MC references "
              f"({render['size'][0]}x{render['size'][1]}, {render['spp']} spp); frame CPU time of the LTSD pass "
              "relative to the one-lobe table (process CPU time, llvmpipe):", "",
              "| scene | g | lobes | vs T(A) MC rel. RMSE (debiased) | vs exact-T MC rel. RMSE (debiased) | p99 (exact-T) | frame CPU |",
              "|---|---|---|---|---|---|---|"]
        for name, sc in render["scenes"].items():
            V = sc["variants"]
            for v, lab in (("paper", "one"), ("peak two-lobe", "two")):
                if v not in V:
                    continue
                a, b = V[v]["errors"]["phase_fit_and_quadrature"], V[v]["errors"]["plus_centroid_transmittance"]
                L.append(f"| {name} | {sc['g']:g} | {lab} | {a['rel_rmse']:.2%} ({a['rel_rmse_debiased']:.2%}) | "
                         f"{b['rel_rmse']:.2%} ({b['rel_rmse_debiased']:.2%}) | {b['p99_rel_error']:.2%} | "
                         f"{V[v]['frame']['cpu_ratio']:.2f}x |")
        L.append("")
    return "\n".join(L)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fit", action="store_true", help="refit the two-lobe peak table (app/data/ltsd_hg_peak2.npz)")
    ap.add_argument("--out", default=None, help="--fit: table file to write (default: the shipped one)")
    ap.add_argument("--report", action="store_true", help="measure the variants and write fit_tables/reports/ltsd_peak.md")
    ap.add_argument("--count", type=int, default=1200, help="validation quads (the fit report's family)")
    ap.add_argument("--fit-count", type=int, default=600, help="fitting quads for the polygon-error fits")
    ap.add_argument("--render-json", default="docs/accuracy_study.json",
                    help="render-level figures to quote (python -m ltsd.studies.switch_study)")
    args = ap.parse_args(argv)
    if args.fit:
        meta = save_peak_table(args.out)
        print(f"wrote {args.out or 'app/data/' + 'ltsd_hg_peak2.npz'}: g_on = {meta['g_on']}, {meta['seconds']:.0f} s")
    if args.report or not args.fit:
        res = study(args.count, args.fit_count)
        print(markdown(res))
        if args.report:
            rj = Path(args.render_json)
            render = json.loads(rj.read_text()) if rj.is_file() else None
            out = default_report_dir()
            (out / REPORT_NAME).write_text(report_markdown(res, render) + "\n")
            (out / "ltsd_peak.json").write_text(json.dumps(res, indent=1) + "\n")
            print(f"wrote {out / REPORT_NAME} and ltsd_peak.json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
