"""Fit report for the GGX LTC tables: `python -m ltsd.fit_tables.ltc_report [TABLE] [--stride K]`.

Writes fit_tables/reports/ltc_ggx.md, PNG maps beside it and the raw numbers
(ltc_ggx_validation.npz). Every reference is an independent brute-force integral:
- directional albedo A (and B): ggx_polygon_reference over the five faces of the upper half of
  a cube (a tiling of the hemisphere), at EVERY grid node, against the table entries (which the
  fit computes by a different quadrature, in VNDF space);
- polygon integrals: ggx_polygon_reference per quad vs ggx_polygon_integral (the table lookup,
  exactly what the shader computes) for the two quad families of ltc_validate, on every
  `stride`-th node of each axis (the ends always included).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
from tqdm import tqdm


from ltsd.reference import ggx_cubature as C
from ltsd.maths import tables as T
from . import ltc_validate as V
from ltsd.maths.tables import read_table

REPORT_DIR = Path(__file__).parent / "reports"

CUBE = [np.array([[-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1.0]]),
        np.array([[1, -1, 0], [1, 1, 0], [1, 1, 1], [1, -1, 1.0]]),
        np.array([[-1, 1, 0], [-1, -1, 0], [-1, -1, 1], [-1, 1, 1.0]]),
        np.array([[-1, -1, 0], [1, -1, 0], [1, -1, 1], [-1, -1, 1.0]]),
        np.array([[1, 1, 0], [-1, 1, 0], [-1, 1, 1], [1, 1, 1.0]])]


def brute_force_albedo(cos_theta_v, roughness, f0=None, rtol=1e-7):
    """integral_H f_r cos (F = 1, or Schlick f0) for arrays of nodes: the cube-face tiling of H."""
    c = np.atleast_1d(np.asarray(cos_theta_v, dtype=np.float64))
    r = np.atleast_1d(np.asarray(roughness, dtype=np.float64))
    polys = [P for _ in range(len(c)) for P in CUBE]
    vals = C.ggx_polygon_reference(polys, np.repeat(c, 5), np.repeat(r, 5), f0=f0, rtol=rtol,
                                   groups=np.repeat(np.arange(len(c)), 5))
    return vals.reshape(-1, 5).sum(1)


def node_cos(table):
    s = table.s
    return 1.0 - s * s


def _map(path, data, table, rows, cols, title, label, vmax=None, log=True, mark=None):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.2, 5.6))
    d = np.asarray(data, dtype=np.float64)
    show = np.log10(np.maximum(d, 1e-7)) if log else d
    im = ax.imshow(show, origin="lower", aspect="auto", cmap="viridis",
                   vmax=None if vmax is None else (np.log10(vmax) if log else vmax))
    cos = node_cos(table)[cols]
    rough = table.roughness[rows]
    xt = np.linspace(0, len(cols) - 1, min(8, len(cols))).round().astype(int)
    yt = np.linspace(0, len(rows) - 1, min(8, len(rows))).round().astype(int)
    ax.set_xticks(xt, [f"{cos[k]:.3g}" for k in xt])
    ax.set_yticks(yt, [f"{rough[k]:.2f}" for k in yt])
    ax.set_xlabel("cos theta_v (axis uniform in sqrt(1 - cos theta_v))")
    ax.set_ylabel("roughness")
    ax.set_title(title, fontsize=10)
    cb = fig.colorbar(im, ax=ax)
    cb.set_label(("log10 " if log else "") + label)
    if mark is not None:  # outline of the acceptance region
        ri = np.nonzero(rough >= mark[0])[0]
        ci = np.nonzero(cos >= mark[1])[0]
        if len(ri) and len(ci):
            ax.add_patch(matplotlib.patches.Rectangle((ci[0] - 0.5, ri[0] - 0.5), ci[-1] - ci[0] + 1,
                                                      ri[-1] - ri[0] + 1, fill=False, ec="w", lw=1.5, ls="--"))
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _stats(e):
    return (float(np.median(e)), float(np.percentile(e, 95))) if len(e) else (np.nan, np.nan)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("table", nargs="?", default=None)
    ap.add_argument("--stride", type=int, default=7, help="polygon errors on every k-th node per axis")
    ap.add_argument("--lobe-count", type=int, default=128)
    ap.add_argument("--uniform-count", type=int, default=96)
    ap.add_argument("--out", default=str(REPORT_DIR))
    args = ap.parse_args(argv)
    table = T.load_ltc(args.table)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cos = node_cos(table)
    t0 = time.time()
    alb = albedo_study(table, cos)
    poly = polygon_study(table, cos, args.stride, args.lobe_count, args.uniform_count)
    np.savez_compressed(out / "ltc_ggx_validation.npz", A_ref=alb.A_ref, B_ref=alb.B_ref, A_err=alb.A_err,
                        B_err=alb.B_err, rows=np.array(poly.rows), cols=np.array(poly.cols), **poly.res)
    write_maps(out, table, alb, poly)
    md = "".join((_md_fit(table, time.time() - t0, alb, poly), _md_albedo(table, cos, alb),
                  _md_polygons(table, cos, alb, poly, args), ERROR_SOURCES))
    (out / "ltc_ggx.md").write_text(md, encoding="utf-8")
    print(md)
    return 0


def albedo_study(table, cos) -> SimpleNamespace:
    """Directional albedo A (and the Schlick term B) at every node against brute force."""
    t = time.time()
    nr, ns = len(table.roughness), len(table.s)
    A_ref = np.zeros((nr, ns))
    B_ref = np.zeros((nr, ns))
    for i in tqdm(range(nr), desc="albedo rows"):
        A_ref[i] = brute_force_albedo(cos, np.full(ns, table.roughness[i]), rtol=1e-6)
        B_ref[i] = brute_force_albedo(cos, np.full(ns, table.roughness[i]), f0=0.0, rtol=1e-6)
    A_err = np.abs(table.amp[..., 0] - A_ref) / A_ref
    B_err = np.abs(table.amp[..., 1] - B_ref) / A_ref  # relative to A: B -> 0 at normal incidence
    return SimpleNamespace(A_ref=A_ref, B_ref=B_ref, A_err=A_err, B_err=B_err, seconds=time.time() - t)


def polygon_study(table, cos, stride, lobe_count, uniform_count) -> SimpleNamespace:
    """Polygon integrals of the lobe and uniform quad families against brute force, on every
    stride-th node per axis (and the last): per-node statistics, the pooled errors, the leaks."""
    t = time.time()
    nr, ns = len(table.roughness), len(table.s)
    rows = sorted(set(range(0, nr, stride)) | {nr - 1})
    cols = sorted(set(range(0, ns, stride)) | {ns - 1})
    uni = V.uniform_family(count=uniform_count)
    shape = (len(rows), len(cols))
    res = {k: np.full(shape, np.nan) for k in ("lobe_med", "lobe_p95", "lobe_ns_med", "lobe_ns_p95",
                                                 "uni_med", "uni_p95", "lobe_max", "uni_max")}
    pooled = {"lobe": [], "uni": []}
    leak = 0
    for a, i in enumerate(tqdm(rows, desc="polygon rows")):
        for b, j in enumerate(cols):
            r, c = table.roughness[i], cos[j]
            lobe = V.lobe_family(c, r, count=lobe_count)
            for name, fam in (("lobe", lobe), ("uni", uni)):
                ref = C.ggx_polygon_reference(fam, c, r)
                appr = V.closed_form(fam, c, r, table=table)
                leak += int(np.sum((ref == 0) & (appr != 0)))
                e = V.relative_errors(appr, ref)
                res[f"{name}_med"][a, b], res[f"{name}_p95"][a, b] = _stats(e)
                res[f"{name}_max"][a, b] = e.max() if len(e) else np.nan
                acc = (r >= 0.2 - 1e-12) and (c >= 0.1)
                pooled[name].append((acc, i, j, e))
                if name == "lobe":
                    ns_mask = (np.arange(len(fam)) % 4 != 3)[ref > 0]
                    res["lobe_ns_med"][a, b], res["lobe_ns_p95"][a, b] = _stats(e[ns_mask])
    acc_r = np.array([table.roughness[i] >= 0.2 - 1e-12 for i in rows])
    acc_c = np.array([cos[j] >= 0.1 for j in cols])
    return SimpleNamespace(rows=rows, cols=cols, res=res, pooled=pooled, leak=leak, region=np.ix_(acc_r, acc_c),
                           seconds=time.time() - t)


def write_maps(out, table, alb, poly) -> None:
    """The PNG maps over the (roughness, cos) grid."""
    nr, ns = len(table.roughness), len(table.s)
    allr, allc = np.arange(nr), np.arange(ns)
    _map(out / "ltc_ggx_albedo_error.png", alb.A_err * 100, table, allr, allc,
         f"|A table - A brute force| / A, all {nr}x{ns} nodes (max {alb.A_err.max() * 100:.3f}%)", "% error")
    _map(out / "ltc_ggx_albedo.png", table.amp[..., 0], table, allr, allc, "directional albedo A (F = 1)", "A", log=False)
    _map(out / "ltc_ggx_fit_metric.png", _fit_error(table), table, allr, allc,
         "fit metric (squared Hellinger distance) per node", "metric")
    for key, title in (("lobe_med", "lobe family: median relative error"),
                       ("lobe_p95", "lobe family: 95th percentile relative error"),
                       ("uni_med", "uniform family: median relative error"),
                       ("uni_p95", "uniform family: 95th percentile relative error")):
        _map(out / f"ltc_ggx_poly_{key}.png", poly.res[key] * 100, table, np.array(poly.rows), np.array(poly.cols),
             title + " (%); dashed: roughness >= 0.2, cos >= 0.1", "% error", mark=(0.2, 0.1))


def _md_fit(table, seconds, alb, poly) -> str:
    fit = table.meta.get("fit", {})
    return f"""# GGX LTC tables: fit report

Table: `{table.path}` ({len(table.roughness)} x {len(table.s)}; generator {table.meta.get('generator')} v{table.meta.get('generator_version')},
created {table.meta.get('created_utc')}). Generated by `python -m ltsd.fit_tables.ltc_report` in
{seconds:.0f} s (albedo {alb.seconds:.0f} s, polygons {poly.seconds:.0f} s).

## Fit

- Model: `integral_P f_r cos F ~ (F0 A + (1 - F0) B) E(M^-1 clip_H(P)) / h`, M^-1 = [[a,0,b],[0,1,0],[c,0,d]],
  h = E(M^-1 H) (the LTC restricted to the upper hemisphere and renormalised there).
- Metric: {fit.get('metric')}; estimator: {fit.get('estimator')}.
- Optimizer: {fit.get('optimizer')}; walk: {fit.get('walk')}; normal incidence: {fit.get('normal_incidence')}.
- Full fit: {fit.get('seconds')} s wall, {fit.get('evaluations')} metric evaluations (`ltsd fit-ltc`). The shipped
  table's run took 21 min 26 s wall and 9 min 7 s CPU (user + sys, /usr/bin/time): the 2-core machine
  was shared, load average 6-9.
- Fit metric per node: ![fit metric](ltc_ggx_fit_metric.png)

"""


def _md_albedo(table, cos, alb) -> str:
    A_err, B_err = alb.A_err, alb.B_err
    return f"""## Directional albedo (magnitude) vs brute force

Brute force: adaptive cubature of f_r cos over the five faces of a half cube (an exact tiling of the
hemisphere; tolerance 1e-6 of the node's total), independent of the fit's VNDF-space quadrature.
All {A_err.size} nodes.

- max |A - A_ref| / A_ref = **{A_err.max() * 100:.4f}%** (median {np.median(A_err) * 100:.5f}%), at
  roughness {table.roughness[np.unravel_index(A_err.argmax(), A_err.shape)[0]]:.3f},
  cos theta_v {cos[np.unravel_index(A_err.argmax(), A_err.shape)[1]]:.4g}. Acceptance (0.5%): **{'met' if A_err.max() <= 0.005 else 'NOT met'}**.
- Schlick term B: max |B - B_ref| / A_ref = {B_err.max() * 100:.4f}%.

![albedo error](ltc_ggx_albedo_error.png) ![albedo](ltc_ggx_albedo.png)

"""


def _md_polygons(table, cos, alb, poly, args) -> str:
    rows, cols, res, pooled, leak, region = poly.rows, poly.cols, poly.res, poly.pooled, poly.leak, poly.region
    A_err = alb.A_err
    nr, ns = len(table.roughness), len(table.s)

    def region_line(key):
        m, q = res[key + "_med"], res[key + "_p95"]
        return (f"median over nodes of the per-node median {np.nanmedian(m[region]) * 100:.1f}%, worst node median "
                f"{np.nanmax(m[region]) * 100:.1f}%; median over nodes of the per-node 95th percentile "
                f"{np.nanmedian(q[region]) * 100:.1f}%, worst node 95th percentile {np.nanmax(q[region]) * 100:.1f}%")

    def pooled_line(name, acc_only):
        e = np.concatenate([x[3] for x in pooled[name] if (x[0] or not acc_only)])
        return f"median {np.median(e) * 100:.1f}%, 95th percentile {np.percentile(e, 95) * 100:.1f}% over {len(e)} quads"
    nodes_ok = int(np.sum((res["lobe_med"][region] <= 0.05) & (res["lobe_p95"][region] <= 0.20)))
    n_region = int(res["lobe_med"][region].size)

    corners = []
    for i, j, nm in ((0, 0, "smooth, normal"), (0, ns - 1, "smooth, grazing"), (nr - 1, 0, "rough, normal"),
                     (nr - 1, ns - 1, "rough, grazing")):
        a, b = rows.index(i), cols.index(j)
        corners.append(f"| {nm} (r={table.roughness[i]:.2f}, cos={cos[j]:.3g}) | {res['lobe_med'][a, b] * 100:.1f} / "
                       f"{res['lobe_p95'][a, b] * 100:.1f} | {res['uni_med'][a, b] * 100:.1f} / {res['uni_p95'][a, b] * 100:.1f} | "
                       f"{A_err[i, j] * 100:.4f} |")

    return f"""## Polygon integrals vs brute force

`ggx_polygon_integral` (the table lookup, the shader's arithmetic in float64) against
`ggx_polygon_reference` per quad, relative error |closed form - brute force| / brute force, on
{len(rows)} x {len(cols)} nodes (every {args.stride}th node per axis and the last). Families
(`fit_tables/ltc_validate.py`, fixed seeds): **lobe** ({args.lobe_count} quads per node, centres drawn
from the node's own f_r cos lobe, 1 in 4 moved to within 10 degrees of the horizon) and **uniform**
({args.uniform_count} quads, the same at every node, centres uniform over the hemisphere, 1 in 4 near
the horizon). Quads wholly below the horizon (brute force 0) are excluded from the statistics;
the closed form returned non-zero for {leak} of them (must be 0: no light leaks from below the
horizon).

Acceptance region (roughness >= 0.2, cos theta_v >= 0.1; {n_region} nodes):

- lobe family: {region_line('lobe')}; pooled over the region's quads: {pooled_line('lobe', True)}.
- lobe family, the straddling quads left out: median over nodes {np.nanmedian(res['lobe_ns_med'][region]) * 100:.1f}%,
  worst node 95th percentile {np.nanmax(res['lobe_ns_p95'][region]) * 100:.1f}% (median over nodes
  {np.nanmedian(res['lobe_ns_p95'][region]) * 100:.1f}%).
- uniform family: {region_line('uni')}; pooled: {pooled_line('uni', True)}.
- nodes meeting both bounds (median <= 5% and 95th <= 20%, lobe family): {nodes_ok} of {n_region};
  median bound alone: {int(np.sum(res['lobe_med'][region] <= 0.05))} of {n_region}; 95th bound alone:
  {int(np.sum(res['lobe_p95'][region] <= 0.20))} of {n_region}.
- Acceptance (median <= 5%, 95th percentile <= 20% at every node of the region):
  **{'met' if nodes_ok == n_region else 'NOT met'}**.

Whole grid (including the hard corners): lobe family pooled {pooled_line('lobe', False)};
uniform family pooled {pooled_line('uni', False)}.

| corner | lobe median / 95th (%) | uniform median / 95th (%) | albedo error (%) |
|---|---|---|---|
""" + "\n".join(corners) + """

![lobe median](ltc_ggx_poly_lobe_med.png) ![lobe p95](ltc_ggx_poly_lobe_p95.png)
![uniform median](ltc_ggx_poly_uni_med.png) ![uniform p95](ltc_ggx_poly_uni_p95.png)

"""


ERROR_SOURCES = """## Where the error comes from

A single LTC has 4 degrees of freedom; GGX's lobe does not have its shape away from the peak.
Three effects dominate the large relative errors, all of them in dim parts of the lobe:
1. the clamped cosine vanishes on a half-space; once M^-1 has c != 0 (the lobe leans toward the
   mirror direction) that half-space's boundary is tilted against the surface's horizon, so a
   wedge of directions on the viewer's side near the horizon gets exactly 0 (100% error for a small
   light there);
2. on the mirror side the LTC is non-zero right down to the horizon while GGX's f_r cos goes to 0
   there (G2 -> 0): thin slivers of straddling lights are overestimated many times;
3. the LTC's tails differ from GGX's in the off-specular directions at oblique incidence.
Fitting choices measured during development (20 nodes of the acceptance region, 128 lobe quads of
another seed, each node fitted from a neutral start): the LTC paper's L3 metric gave a median over
nodes of the per-node median of 4.9% and of the per-node 95th percentile of 97%; the Hellinger
distance 5.3% / 52% (used); a symmetric chi-square distance 5.8% / 56%. With chi-square fits, a
shear-only matrix (c = 0: no tilted wedge, the lobe vanishes at the horizon like GGX) cut the
straddling quads' 95th percentile (518% -> 80% at roughness 0.5, cos 0.5) but doubled the other
quads' median there (5.6% -> 10.1%); fitting the polygon errors directly traded median for tail
(6.4% / 106% -> 18.4% / 64% at roughness 0.5, cos 0.5). The relative-error bounds of the issue
need more than one lobe, or another base distribution near the horizon.
"""


def _fit_error(table):
    arrays, _ = read_table(table.path, T.LTC_KIND, ("fit_error",), T.HINT)
    return arrays["fit_error"]


if __name__ == "__main__":
    raise SystemExit(main())
