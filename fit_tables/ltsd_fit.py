"""The LTSD table fit itself (SPEC §4): every g of the symmetric grid fitted in turn (warm-started),
mirrored for g < 0; the paper form's tail-scale decision; per-g errors. Used by `ltsd fit-ltsd`
(fit_ltsd) and by the fit report's re-run (ltsd_report)."""

from __future__ import annotations

import numpy as np
from tqdm import tqdm

from . import ltsd_model as M
from . import ltsd_validate as V

G_MAX = 0.99


K_FULL = 257


K_QUICK = 9  # a subset of the full grid: (K_FULL - 1) is a multiple of (K_QUICK - 1)


TAIL_DECISION = {"g": [0.3, 0.6, 0.9], "seed": 77, "count": 240,
                 "rule": "lowest mean (over g) of the median relative error of the polygon integral; "
                         "ties by the mean 95th percentile"}


def fit_table(form: str, k: int = K_FULL, g_max: float = G_MAX, tail_scale: str = "fitted", *,
              progress: bool = True):
    """(g (k,), rows (k, 2, 3), paper rows or None, info). Fits g >= 0 upward, mirrors g < 0."""
    g = M.symmetric_grid(g_max, k)
    rows = np.zeros((k, 2, 3))
    paper = np.zeros((k, 2, 3)) if form == "paper" else None
    pos = np.flatnonzero(g >= 0.0)  # ascending, starts at g = 0 (k odd)
    warm, restarts = None, 0
    for i in tqdm(pos, desc=f"fit-ltsd {form}", disable=not progress, unit="g"):
        r, p, info = M.fit_g(float(g[i]), form, warm=warm, tail_scale=tail_scale)
        restarts += info["restarts"]
        if k - 1 - i != i:  # g = 0 keeps the g >= 0 rows (Algorithm 1's "g >= 0" branch)
            rows[k - 1 - i] = M.mirror_rows(r)
            if paper is not None:
                paper[k - 1 - i] = M.mirror_rows(p)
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
        e = M.row_errors(float(gi), r)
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
    for name in M.TAIL_SCALES:
        meds, p95s, per_g = [], [], []
        for j, gj in enumerate(TAIL_DECISION["g"]):
            rows, paper, _ = M.fit_g(gj, "paper", tail_scale=name)
            s = V.summarize(V.quad_errors(prep, ref[:, j], rows))
            tail_err = M.row_errors(gj, rows)["upper"]["rel_rms"]
            meds.append(s["median"])
            p95s.append(s["p95"])
            per_g.append({"g": gj, "quad_median": round(s["median"], 5), "quad_p95": round(s["p95"], 5),
                          "tail_rel_rms": round(tail_err, 5), "c": round(float(paper[0, 2]), 5)})
        measured[name] = {"mean_median": round(float(np.mean(meds)), 5), "mean_p95": round(float(np.mean(p95s)), 5),
                          "per_g": per_g}
    choice = min(measured, key=lambda n: (measured[n]["mean_median"], measured[n]["mean_p95"]))
    return choice, measured
