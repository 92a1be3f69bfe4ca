"""Fit report of the LTSD (HG) tables, both forms side by side: `ltsd fit-ltsd --report`.

Writes fit_tables/reports/ltsd_hg.md and PNG plots. Every number in it is measured here, on
the tables as shipped (through LTSDTable.params, i.e. as the shader interpolates them):
- pointwise errors per g at the grid points and between them (grid midpoints);
- the relative error of integral_A p over a fixed random family of quads against the brute-force
  reference (ltsd.reference.polar_rule.hg_integral_reference), at g values between grid points;
- curves of HG and both fits along a great circle through wo;
- the norm study and the paper tail-scale study behind the fit's decisions;
- the accuracy of the reference and of the fit's quadrature.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from ltsd.maths.ltsd_table import analytic_in_scatter
from ltsd.maths.phase import hg, ltc_eval
from ltsd.maths.polygon import solid_angle
from ltsd.maths.tables import load_ltsd, load_peak
from ltsd.reference.polar_rule import hg_integral_reference
from ltsd.scene.limits import FORMS
from . import ltsd_model as M
from . import ltsd_validate as V
from .ltsd_validate import default_report_dir

from .ltsd_peak import markdown as peak_markdown

REPORT_G = [-0.95, -0.9, -0.7, -0.5, -0.3, 0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.85, 0.9, 0.95, 0.99]
CURVE_G = [-0.9, -0.5, 0.0, 0.3, 0.7, 0.9, 0.95]
NORM_STUDY_G = [0.7, 0.9, 0.95]
TAIL_STUDY_G = [0.3, 0.6, 0.9]
REPORT_SEED = 2025


def _tables(tables_dir):
    out = {}
    for form in FORMS:
        path = Path(tables_dir) / f"ltsd_hg_{form}.npz" if tables_dir else None
        out[form] = load_ltsd(form, path)
    return out


def peak_tail(g: float, e: dict) -> tuple[dict, dict]:
    """(peak hemisphere, tail hemisphere) errors: for g >= 0 the peak is the lower hemisphere."""
    return (e["lower"], e["upper"]) if g >= 0 else (e["upper"], e["lower"])


def pointwise_sweep(table) -> dict:
    """Pointwise errors at all grid points and all grid midpoints, through table.params."""
    g = table.g
    mids = 0.5 * (g[1:] + g[:-1])
    out = {}
    for name, gs in (("grid", g), ("mid", mids)):
        rows = []
        for x in gs:
            e = M.row_errors(float(x), table.params(float(x)))
            pk, tl = peak_tail(float(x), e)
            rows.append([x, pk["rel_rms"], tl["rel_rms"], e["sphere"]["rel_rms"], pk["l2_rel"], tl["l2_rel"],
                         e["sphere"]["l2_rel"], pk["max_rel"], tl["max_rel"]])
        out[name] = np.array(rows)
    return out


COLS = {"g": 0, "peak_rel_rms": 1, "tail_rel_rms": 2, "sphere_rel_rms": 3, "peak_l2": 4, "tail_l2": 5,
        "sphere_l2": 6, "peak_max": 7, "tail_max": 8}


def _fmt(x, pct=True):
    return f"{100 * x:.2f}%" if pct else f"{x:.4g}"


def write_report(tables_dir=None, out_dir=None, count: int = 1200, progress: bool = True) -> int:
    import matplotlib  # the `report` extra: only the report plots

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t_start, cpu_start = time.perf_counter(), time.process_time()
    out_dir = Path(out_dir) if out_dir else default_report_dir()
    out_dir.mkdir(parents=True, exist_ok=True)
    tabs = _tables(tables_dir)
    R = SimpleNamespace(count=count, timings={})
    for study in (_pointwise_study, _quad_study, _norm_study, _tail_study, _reference_accuracy,
                  _quadrature_accuracy, _refit):
        study(R, tabs, progress)
    _plot_pointwise(plt, R, out_dir)
    _plot_quads(plt, R, out_dir)
    _plot_curves(plt, tabs, out_dir)
    _acceptance_figures(R, tabs)
    R.t_total, R.cpu_total = time.perf_counter() - t_start, time.process_time() - cpu_start
    lines = []
    for section in (_md_decisions, _md_errors_per_g, _md_acceptance):
        section(lines.append, R, tabs)
    add_peak_section(lines.append, out_dir)
    for section in (_md_studies, _md_references, _md_timings):
        section(lines.append, R, tabs)
    (out_dir / "ltsd_hg.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"wrote {out_dir / 'ltsd_hg.md'} and 3 PNGs in {R.t_total:.0f} s")
    return 0


# ------------------------------------------------------------------------ the measurements


def _pointwise_study(R, tabs, progress):
    """Pointwise errors of both forms at every grid point and grid midpoint."""
    t0 = time.perf_counter()
    R.sweeps = {f: pointwise_sweep(t) for f, t in tabs.items()}
    R.timings["pointwise sweep (both forms, 513 g each)"] = time.perf_counter() - t0


def _quad_study(R, tabs, progress):
    """The polygon integrals of a fixed quad family against the brute-force reference, and the
    batched closed form used here against the shipped analytic_in_scatter."""
    t0 = time.perf_counter()
    R.quads, R.kinds = V.quad_family(REPORT_SEED, R.count)
    R.S = np.array([solid_angle(P) for P in R.quads])
    R.prep = V.Prepared(R.quads)
    R.timings[f"quad family ({R.count} quads)"] = time.perf_counter() - t0
    extra_g = sorted(set(NORM_STUDY_G + TAIL_STUDY_G) - set(REPORT_G))
    all_g = REPORT_G + extra_g
    t0 = time.perf_counter()
    R.ref = V.references(R.quads, all_g, progress=progress, desc="HG reference (report)")
    R.timings[f"brute-force reference ({R.count} quads x {len(all_g)} g)"] = time.perf_counter() - t0
    R.col = {g: j for j, g in enumerate(all_g)}
    R.quad_stats = {f: {} for f in FORMS}
    for f, t in tabs.items():
        for g in REPORT_G:
            R.quad_stats[f][g] = V.summarize(V.quad_errors(R.prep, R.ref[:, R.col[g]], t.params(g)), R.kinds)
    R.cons = 0.0  # first 100 quads
    for f, t in tabs.items():
        for g in (0.3, 0.9, -0.7):
            batch = V.ltsd_batch(R.prep, t.params(g))[:100]
            direct = np.array([analytic_in_scatter(P, V.Z, g, form=f, peak="one") for P in R.quads[:100]])
            R.cons = max(R.cons, float(np.max(np.abs(batch - direct) / np.abs(direct))))


def _norm_study(R, tabs, progress):
    """The affine form fitted under three norms, on the report's quads."""
    R.norm_rows = []
    for beta, name in ((0.0, "relative, uniform in solid angle (shipped)"), (1.0, "relative, energy-weighted (p dw)"),
                       (2.0, "absolute L2 (p^2-weighted relative)")):
        for g in NORM_STUDY_G:
            rows, _, _ = M.fit_g(g, "affine", beta=beta)
            s = V.summarize(V.quad_errors(R.prep, R.ref[:, R.col[g]], rows))
            e = M.row_errors(g, rows)
            R.norm_rows.append((name, g, s["median"], s["p95"], e["lower"]["rel_rms"], e["lower"]["l2_rel"]))


def _tail_study(R, tabs, progress):
    """The paper form with each tail scale, on the report's quads."""
    R.tail_rows = []
    for name in M.TAIL_SCALES:
        for g in TAIL_STUDY_G:
            rows, paper, _ = M.fit_g(g, "paper", tail_scale=name)
            s = V.summarize(V.quad_errors(R.prep, R.ref[:, R.col[g]], rows), R.kinds)
            e = M.row_errors(g, rows)
            R.tail_rows.append((name, g, float(paper[0, 2]), s["median"], s["p95"], s["upper"]["median"],
                                e["upper"]["rel_rms"]))


def _reference_accuracy(R, tabs, progress):
    """hg_integral_reference at its defaults against a finer rule; at g = 0 against S / 4 pi."""
    t0 = time.perf_counter()
    R.sub = list(range(0, len(R.quads), max(1, len(R.quads) // 60)))[:60]
    R.acc_g = [0.0, 0.9, 0.99, -0.99]
    ref_fine = np.array([hg_integral_reference(R.quads[i], V.Z, R.acc_g, n_phi=32, n_theta=160) for i in R.sub])
    ref_std = np.array([hg_integral_reference(R.quads[i], V.Z, R.acc_g) for i in R.sub])
    R.ref_acc = np.max(np.abs(ref_std - ref_fine) / ref_fine, axis=0)
    R.g0_acc = float(np.max(np.abs(R.ref[:, R.col[0.0]] * 4 * np.pi - R.S) / R.S))
    R.timings["reference accuracy check"] = time.perf_counter() - t0


def _quadrature_accuracy(R, tabs, progress):
    """The fitted norm with the fit's quadrature against 4x its nodes."""
    R.quad_acc = []
    for g in (0.5, 0.9, 0.99):
        r = tabs["affine"].params(g)
        e1 = M.row_errors(g, r)
        e4 = M.row_errors(g, r, M.quadrature(g, 4 * M.N_THETA))
        R.quad_acc.append((g, abs(e1["lower"]["rel_rms"] - e4["lower"]["rel_rms"]) / e4["lower"]["rel_rms"],
                           abs(e1["upper"]["rel_rms"] - e4["upper"]["rel_rms"]) / e4["upper"]["rel_rms"]))


def _refit(R, tabs, progress):
    """The full fit re-run: its time and its largest difference from the shipped parameters."""
    R.refit = {}
    for f, t in tabs.items():
        t0 = time.perf_counter()
        choice = "fitted"
        if f == "paper":
            choice, _ = M.decide_tail_scale(progress)
        g, rows, _, _ = M.fit_table(f, len(t.g), t.g_max, choice, progress=progress)
        R.refit[f] = (time.perf_counter() - t0, float(np.max(np.abs(rows - t.rows))), choice)


def _acceptance_figures(R, tabs):
    """Maxima over the grid midpoints with |g| <= 0.95, and the g = 0 check."""
    R.acc = {}
    for f in FORMS:
        m = R.sweeps[f]["mid"]
        sel = np.abs(m[:, 0]) <= 0.95
        R.acc[f] = {k: float(np.max(m[sel, COLS[k]])) for k in ("peak_rel_rms", "tail_rel_rms", "peak_l2", "tail_l2")}
        mm = m[sel]
        for k in ("peak_rel_rms", "peak_l2"):
            over = mm[mm[:, COLS[k]] > 0.07]
            R.acc[f][k + "_exceeds_7pct_from"] = float(np.min(np.abs(over[:, 0]))) if len(over) else None
        R.acc[f]["g0_max_rel"] = float(np.max(np.abs(V.ltsd_batch(R.prep, tabs[f].params(0.0)) * 4 * np.pi / R.S - 1)))


# ------------------------------------------------------------------------ the plots

COLORS = {"affine": "C0", "paper": "C3"}


def _plot_pointwise(plt, R, out_dir):
    fig, axs = plt.subplots(1, 2, figsize=(13, 4.6))
    for f in FORMS:
        m = R.sweeps[f]["mid"]
        for ax, keys, title in ((axs[0], ("peak_rel_rms", "tail_rel_rms", "sphere_rel_rms"), "relative pointwise RMS (the fitted norm)"),
                                (axs[1], ("peak_l2", "tail_l2", "sphere_l2"), "||q - p||_2 / ||p||_2")):
            for key, ls in zip(keys, ("-", "--", ":")):
                ax.plot(m[:, 0], 100 * m[:, COLS[key]], ls, color=COLORS[f], label=f"{f}: {key.split('_')[0]}")
            ax.set_title(title + " — at grid midpoints")
    for ax in axs:
        ax.set_xlabel("g")
        ax.set_ylabel("error [%]")
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
        ax.axhline(2, color="k", lw=0.6)
        ax.axhline(7, color="k", lw=0.6)
        ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(out_dir / "ltsd_hg_pointwise.png", dpi=110)
    plt.close(fig)


def _plot_quads(plt, R, out_dir):
    fig, ax = plt.subplots(figsize=(8, 4.6))
    for f in FORMS:
        gs = np.array(REPORT_G)
        ax.plot(gs, [100 * R.quad_stats[f][g]["median"] for g in REPORT_G], "o-", color=COLORS[f], label=f"{f}: median")
        ax.plot(gs, [100 * R.quad_stats[f][g]["p95"] for g in REPORT_G], "s--", color=COLORS[f], label=f"{f}: 95th pct")
    ax.set_yscale("log")
    ax.set_xlabel("g")
    ax.set_ylabel("relative error of the polygon integral [%]")
    ax.set_title(f"{R.count} random quads (0.01-6 sr), brute-force reference")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out_dir / "ltsd_hg_quads.png", dpi=110)
    plt.close(fig)


def _plot_curves(plt, tabs, out_dir):
    fig, axs = plt.subplots(2, 4, figsize=(16, 7.5))
    psi = np.linspace(-np.pi, np.pi, 2001)  # signed angle from wo along the great circle y = 0
    w = np.stack([np.sin(psi), np.zeros_like(psi), np.cos(psi)], -1)
    for ax, g in zip(axs.ravel(), CURVE_G):
        ax.semilogy(np.degrees(psi), hg(-w[:, 2], g), "k", lw=2, label="HG")
        for f in FORMS:
            r = tabs[f].params(g)
            up = w[:, 2] >= 0
            wl = w * np.array([1, 1, -1])
            q = np.where(up, r[0, 1] + r[0, 2] * _lobe(w, r[0, 0]), r[1, 1] + r[1, 2] * _lobe(wl, r[1, 0]))
            ax.semilogy(np.degrees(psi), np.maximum(q, 1e-8), color=COLORS[f], lw=1, label=f)
        ax.set_ylim(hg(-1.0, abs(g)) / 30, None)
        ax.set_title(f"g = {g:+.2f}")
        ax.set_xlabel("angle from wo [deg] (|angle| > 90: lower hemisphere)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    ax = axs.ravel()[-1]
    for f in FORMS:
        t = tabs[f]
        ax.plot(t.g, t.rows[:, 1, 0], color=COLORS[f], label=f"{f}: alpha lower")
        ax.plot(t.g, t.rows[:, 0, 0], "--", color=COLORS[f], label=f"{f}: alpha upper")
    ax.set_yscale("log")
    ax.set_xlabel("g")
    ax.set_title("table alpha per hemisphere")
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out_dir / "ltsd_hg_curves.png", dpi=100)
    plt.close(fig)


# ------------------------------------------------------------------------ the markdown


def _md_decisions(add, R, tabs):
    """Title, and the fit's decisions with the figures behind them."""
    A, P = tabs["affine"], tabs["paper"]
    add("# LTSD tables for the Henyey–Greenstein phase function: fit report")
    add("")
    add("Generated by `ltsd fit-ltsd --report` (ltsd.fit_tables.ltsd_report) from the tables as shipped "
        f"(`{os.path.basename(str(A.path))}`, `{os.path.basename(str(P.path))}`); every figure below is measured "
        "through `LTSDTable.params`, i.e. interpolated exactly as the shader does. "
        f"Report run time {R.t_total:.0f} s on this machine.")
    add("")
    add("## Decisions")
    add("")
    add(f"- **Grid**: {len(A.g)} samples, uniform over [-g_max, g_max], **g_max = {A.g_max}** (|g| beyond is "
        f"clamped by the lookup); spacing {A.g[1] - A.g[0]:.5f}; g = 0 is a grid point.")
    add(f"- **Model**: affine `a S + b E(M^-1 A)` per hemisphere; paper: {P.meta['model']}.")
    add("- **Energy**: each hemisphere carries exactly its HG energy share, `2 pi a + b = W_h` (closed-form HG CDF).")
    add(f"- **Norm**: {A.meta['norm']}. Chosen by the norm study below: it gives the lowest polygon-integral errors at "
        "high g; energy weighting (and the absolute L2 that SPEC's quick experiment used) lowers the peak's "
        "`||q-p||/||p||` but multiplies the polygon errors.")
    add(f"- **Integration scheme**: {A.meta['integration']}. Changing to 4x the nodes moves the fitted norm by "
        + ", ".join(f"{r[1]:.1e} (peak) / {r[2]:.1e} (tail) at g = {r[0]}" for r in R.quad_acc) + " (relative).")
    add(f"- **Optimizer**: {A.meta['fit_settings']['optimizer']}; global restarts needed: "
        f"{A.meta['fit_settings']['global_restarts']} (affine), {P.meta['fit_settings']['global_restarts']} (paper).")
    ts = P.meta.get("tail_scale", {})
    add(f"- **Paper tail scale**: **{ts.get('choice')}** — decided by measurement "
        f"({ts.get('decision', {}).get('rule') if isinstance(ts.get('decision'), dict) else ts.get('decision')}); "
        "the fit's measurement (its own quad family, seed "
        f"{ts.get('decision', {}).get('seed') if isinstance(ts.get('decision'), dict) else '-'}):")
    add("")
    if ts.get("measured"):
        add("  | tail scale | mean median | mean 95th pct |")
        add("  |---|---|---|")
        for n, m in ts["measured"].items():
            add(f"  | {n} | {_fmt(m['mean_median'])} | {_fmt(m['mean_p95'])} |")
    add("")
    add("  A fitted `c` makes the paper tail the same function as the affine tail (the affine fit has b < 0 there), "
        "so the two forms differ only on the peak side, where the paper form is a pure LTC (a = 0).")
    add("")


def _md_errors_per_g(add, R, tabs):
    """Quad and pointwise errors per g, both forms; the plots."""
    A, P = tabs["affine"], tabs["paper"]
    add("## Errors per g (between grid points), both forms")
    add("")
    add(f"Quad family: {R.count} rectangles (seed {REPORT_SEED}), solid angle log-uniform in 0.01–6 sr (planar "
        "polygons subtend < 2 pi sr, so 10 sr is unreachable), distance 0.1–10, tilt 0–75°, a third each entirely "
        "above the horizon, entirely below it, straddling it. Reference: `hg_integral_reference` (accuracy below). "
        "Pointwise: `rel` = relative pointwise RMS over the hemisphere (the fitted norm), "
        "`L2` = `||q - p||_2 / ||p||_2`; peak = the hemisphere holding the HG peak (lower for g > 0).")
    add("")
    add("| g | affine quad median | affine quad 95th | paper quad median | paper quad 95th | affine peak rel / L2 | affine tail rel / L2 | paper peak rel / L2 | paper tail rel / L2 |")
    add("|---|---|---|---|---|---|---|---|---|")
    for g in REPORT_G:
        ea, ep = M.row_errors(g, A.params(g)), M.row_errors(g, P.params(g))
        pa, ta = peak_tail(g, ea)
        pp, tp = peak_tail(g, ep)
        qa, qp = R.quad_stats["affine"][g], R.quad_stats["paper"][g]
        add(f"| {g:+.2f} | {_fmt(qa['median'])} | {_fmt(qa['p95'])} | {_fmt(qp['median'])} | {_fmt(qp['p95'])} | "
            f"{_fmt(pa['rel_rms'])} / {_fmt(pa['l2_rel'])} | {_fmt(ta['rel_rms'])} / {_fmt(ta['l2_rel'])} | "
            f"{_fmt(pp['rel_rms'])} / {_fmt(pp['l2_rel'])} | {_fmt(tp['rel_rms'])} / {_fmt(tp['l2_rel'])} |")
    add("")
    add("Quad errors by position (affine median / 95th pct): ")
    add("")
    add("| g | above horizon | below horizon | straddling |")
    add("|---|---|---|---|")
    for g in REPORT_G:
        q = R.quad_stats["affine"][g]
        add(f"| {g:+.2f} | " + " | ".join(f"{_fmt(q[k]['median'])} / {_fmt(q[k]['p95'])}" for k in V.KIND_NAMES) + " |")
    add("")
    add("![pointwise errors](ltsd_hg_pointwise.png)")
    add("")
    add("![quad errors](ltsd_hg_quads.png)")
    add("")
    add("HG against both fits along the great circle through wo (y = 0 plane of the local frame), and the "
        "tables' alpha:")
    add("")
    add("![curves](ltsd_hg_curves.png)")
    add("")


def _md_acceptance(add, R, tabs):
    """The acceptance figures, and what they mean."""
    add("## Acceptance figures (affine form; paper beside it)")
    add("")
    add("Maxima over all grid midpoints with |g| <= 0.95 (256 midpoints in all):")
    add("")
    add("| | affine | paper | target (affine) |")
    add("|---|---|---|---|")
    for k, lab, tgt in (("tail_rel_rms", "tail, relative pointwise RMS", "<= 2%"), ("tail_l2", "tail, ||q-p||/||p||", "<= 2%"),
                        ("peak_rel_rms", "peak, relative pointwise RMS", "<= 7%"), ("peak_l2", "peak, ||q-p||/||p||", "<= 7%")):
        add(f"| {lab} | {_fmt(R.acc['affine'][k])} | {_fmt(R.acc['paper'][k])} | {tgt} |")
    for k, lab in (("peak_rel_rms_exceeds_7pct_from", "peak relative RMS above 7% from |g| ="),
                   ("peak_l2_exceeds_7pct_from", "peak ||q-p||/||p|| above 7% from |g| =")):
        add(f"| {lab} | " + " | ".join("never" if R.acc[f][k] is None else f"{R.acc[f][k]:.4f}" for f in FORMS) + " | — |")
    add(f"| g = 0: max over quads of abs(integral / (S/4pi) - 1) | {R.acc['affine']['g0_max_rel']:.1e} | "
        f"{R.acc['paper']['g0_max_rel']:.1e} | <= 1e-3 |")
    add("")
    add("The paper form's g = 0 row follows Algorithm 1's `g >= 0` branch (tail lobe above, pure-LTC peak lobe "
        "below), which cannot represent the isotropic HG; between g = -dg and g = 0 the interpolated rows mix the two "
        "branches (the spike at g = 0 in the pointwise plot).")
    add("")
    add("With one lobe the peak-side pointwise target is **not met** for the larger |g| (first |g| above 7% in the "
        "table above); the two-lobe peak table (next section, the renderer's default) meets it. "
        "Within this table format (one LTC lobe plus a constant per hemisphere) the norm study shows the trade: "
        "a fit that brings `||q-p||/||p||` on the peak to about 7% (the absolute-L2 fit) multiplies the "
        "polygon-integral errors; the shipped relative norm keeps the polygon integrals, which the renderer uses, "
        "accurate. The remaining error sits at the peak, where the LTC falls off as theta^-4 and HG as theta^-3.")
    add("")


def _md_studies(add, R, tabs):
    """The norm study and the paper tail-scale study."""
    add("## Norm study (affine form, on the report's quad family)")
    add("")
    add("| norm | g | quad median | quad 95th | peak rel RMS | peak L2 |")
    add("|---|---|---|---|---|---|")
    for name, g, med, p95, rr, l2 in R.norm_rows:
        add(f"| {name} | {g} | {_fmt(med)} | {_fmt(p95)} | {_fmt(rr)} | {_fmt(l2)} |")
    add("")
    add("## Paper tail-scale study (on the report's quad family)")
    add("")
    add("| tail scale | g | fitted c | quad median (all) | quad 95th (all) | median, quads above horizon | tail rel RMS |")
    add("|---|---|---|---|---|---|---|")
    for name, g, c, med, p95, med_up, rr in R.tail_rows:
        add(f"| {name} | {g} | {c:.4f} | {_fmt(med)} | {_fmt(p95)} | {_fmt(med_up)} | {_fmt(rr)} |")
    add("")


def _md_references(add, R, tabs):
    """The accuracy of the references used here."""
    add("## Accuracy of the references")
    add("")
    add(f"- `hg_integral_reference` (defaults n_phi = 16 per panel, n_theta = 64) against n_phi = 32, n_theta = 160 on "
        f"{len(R.sub)} quads of the family: max relative difference "
        + ", ".join(f"{v:.1e} at g = {g}" for g, v in zip(R.acc_g, R.ref_acc)) + ".")
    add(f"- At g = 0 it equals S/4pi (exact solid angle, ltsd.maths.polygon) to {R.g0_acc:.1e} (max relative, all {R.count} quads).")
    add(f"- Batched closed form used here vs the shipped `ltsd.maths.ltsd_table.analytic_in_scatter`: max relative difference {R.cons:.1e}.")
    add("")


def _md_timings(add, R, tabs):
    """Time of the re-run fit and of each measurement."""
    add("## Timings")
    add("")
    for f, (dt, d, choice) in R.refit.items():
        add(f"- full fit re-run here, `ltsd fit-ltsd --form {f}` ({len(tabs[f].g)} g"
            + (f", tail-scale measurement included, choice {choice}" if f == "paper" else "")
            + f"): {dt:.1f} s; max |difference| from the shipped parameters {d:.1e}")
    for k, v in R.timings.items():
        add(f"- {k}: {v:.1f} s")
    add(f"- whole report: {R.t_total:.1f} s wall, {R.cpu_total:.1f} s CPU (this 2-core machine is shared; wall times "
        "vary with its load)")
    add("")


def add_peak_section(add, out_dir) -> None:
    """The two-lobe peak table (fit_tables/ltsd_peak.py, issue 10): its pointwise errors between
    grid points, measured here, and the polygon-integral table of its own report (ltsd_peak.json,
    written by `python -m ltsd.fit_tables.ltsd_peak --report`)."""
    import json

    pk = load_peak()
    add("## Two-lobe peak table (`ltsd_hg_peak2.npz`, the default)")
    add("")
    add(f"A second LTC lobe on the peak hemisphere for |g| >= g_on = {pk.meta['g_on']:.4f} "
        "(`a S + b E(M^-1 A) + c E(N^-1 A)`), the tail hemisphere and |g| < g_on as the one-lobe table; "
        "fit, norm and decision: [ltsd_peak.md](ltsd_peak.md). Peak-hemisphere pointwise errors at g between "
        "grid points (same integration as above):")
    add("")
    add("| g | one lobe: rel. RMS / ‖q−p‖/‖p‖ | two lobes: rel. RMS / ‖q−p‖/‖p‖ |")
    add("|---|---|---|")
    base = load_ltsd("affine")
    for g in (0.7, 0.8, 0.9, 0.95):
        i = int(np.searchsorted(base.g, g))
        gm = float(0.5 * (base.g[i - 1] + base.g[i]))  # the grid midpoint next to g
        quad = M.quadrature(gm)
        f = M.target(gm, "lower", quad.c)
        r1 = base.params(gm)[1]
        rows, lobe2 = pk.params(gm)
        q1 = r1[1] + r1[2] * quad.lobe(r1[0])
        q2 = rows[1, 1] + rows[1, 2] * quad.lobe(rows[1, 0]) + lobe2[1, 1] * quad.lobe(lobe2[1, 0])
        e1, e2 = M.pointwise_errors(f, q1, quad), M.pointwise_errors(f, q2, quad)
        add(f"| {gm:.4f} | {_fmt(e1['rel_rms'])} / {_fmt(e1['l2_rel'])} | {_fmt(e2['rel_rms'])} / {_fmt(e2['l2_rel'])} |")
    add("")
    pj = Path(out_dir) / "ltsd_peak.json"
    if pj.is_file():
        add("Polygon-integral error before (shipped one lobe) and after (two lobes, pointwise fit), with the other "
            "variants studied, from ltsd_peak.md:")
        add("")
        for line in peak_markdown(json.loads(pj.read_text())).splitlines():
            add(line)
        add("")


def _lobe(w, alpha):
    return ltc_eval(w, alpha)
