"""`ltsd fit-ltsd`: fit the LTSD tables of the Henyey-Greenstein phase function (SPEC §4).

    ltsd fit-ltsd [--form affine|paper] [--samples-g K] [--quick] [-o FILE]
    ltsd fit-ltsd --report            # fit report of the shipped tables, both forms

What is fitted. For each g of a uniform grid over [-g_max, g_max] (g_max = 0.99, K = 257
samples, so g = 0 is a grid point), per hemisphere h of the local frame z = wo (upper z > 0;
lower mirrored), HG restricted to h is approximated by q_h = a_h + b_h D_{M_h},
M_h = diag(alpha_h, alpha_h, 1), which integrates over a polygon to a_h S(A_h) + b_h E(M_h^-1 A_h):
- affine form: alpha, b free; a from the energy share 2 pi a + b = W_h (exact HG energy of h);
- paper form (Algorithm 1, Eq. 21), g >= 0: tail (upper) amp (S - c E(M_s^-1 A)) with
  amp (2 pi - c) = W_u, and peak (lower) amp E(M_l^-1 A) with amp = W_l; g < 0 mirrored. The
  tail scale c (1, pi, or fitted per g) is decided by measurement on real polygons
  (`--tail-scale auto`, the default) and recorded in the metadata. Stored as affine rows
  (tail a = amp, b = -c amp; peak a = 0, b = amp); `paper_params` keeps (alpha, amp, c) with
  c = -1 marking the peak lobe.
Norm, quadrature, optimizer: see ltsd.fit_tables.ltsd_model (relative pointwise L2 over the
hemisphere; Gauss-Legendre in theta = w sinh(u); closed-form b per alpha, Brent in log alpha,
warm-started from the neighbouring g, with a global scan as a guard). g in [0, g_max] is fitted
walking up from 0; g < 0 is its mirror image (HG(g) mirrored in z is HG(-g)).
Deterministic: no random state in the fit; the tail-scale measurement uses a fixed quad family.
"""

from __future__ import annotations

import platform
import sys
import time
from pathlib import Path

import numpy as np

from ltsd import __version__
from ltsd.maths.tables import LTSD_KIND, ltsd_table_path, save_table
from ..errors import UserError
from . import ltsd_model as M
from .ltsd_model import G_MAX, K_FULL, K_QUICK, TAIL_DECISION, decide_tail_scale, fit_table, per_g_errors  # noqa: F401  (the fitter)
from . import ltsd_report

GENERATOR = "ltsd.fit_tables.fit_ltsd"
GENERATOR_VERSION = 1


# --------------------------------------------------------------------------- the fit


def build_meta(form, g, rows, g_max, tail_scale, tail_measured, info, quick, argv) -> dict:
    model = {
        "affine": "per hemisphere h: integral_{A_h} p ~ a S(A_h) + b E(M^-1 A_h), M = diag(alpha, alpha, 1); "
                  "alpha and b fitted, a = (W_h - b) / (2 pi)",
        "paper": "Algorithm 1 / Eq. 21: g >= 0: tail (upper) amp [S(A_1) - c E(M_s^-1 A_1)], amp = W_u / (2 pi - c); "
                 "peak (lower) amp E(M_l^-1 A_2), amp = W_l; g < 0 mirrored. Stored as affine rows "
                 "(tail a = amp, b = -c amp; peak a = 0, b = amp); paper_params holds (alpha, amp, c), c = -1 "
                 "marking the peak lobe",
    }[form]
    meta = {
        "kind": LTSD_KIND,
        "form": form,
        "g_max": g_max,
        "grid": {"n": len(g), "lo": float(g[0]), "hi": float(g[-1]), "spacing": float(g[1] - g[0]),
                 "uniform": True, "contains_zero": bool(np.any(g == 0.0)),
                 "lookup": "texel-centre linear interpolation in g, clamped to [-g_max, g_max] (ltsd.maths.tables.LTSDTable.params, glsl ltsd_fetch)"},
        "model": model,
        "rows": "params[i, 0]: upper hemisphere z > 0 (z = wo); params[i, 1]: lower hemisphere mirrored into z > 0; "
                "each (alpha, a, b)",
        "convention": "mu = dot(-wi, wo) = -wi.z: for g > 0 the HG peak is in the lower hemisphere",
        "energy": "each hemisphere conserves its exact HG energy share: 2 pi a + b = W_h (closed-form HG CDF)",
        "norm": "relative pointwise L2 over each hemisphere, uniform in solid angle: "
                "sqrt((1/2pi) integral_H ((q - p) / p)^2 dw) (not energy-weighted; see the fit report's norm study)",
        "integration": f"1-D in theta (rotational symmetry about z): Gauss-Legendre, {M.N_THETA} nodes in u, "
                       "theta = w sinh(u), w = max(1 - |g|, 1e-3), u in [0, asinh((pi/2) / w)]",
        "symmetry": "g in [0, g_max] fitted; the row of -g is the row of g with hemispheres swapped (exact)",
        "fit_settings": {
            "optimizer": "per alpha the least-squares b in closed form; Brent (scipy) in log alpha, "
                         f"tol {M.BRENT_TOL:g}, bracket walked downhill from the neighbouring g's alpha (warm start), "
                         f"guard: scan of {M.GLOBAL_SCAN} log-spaced alpha in {list(M.ALPHA_RANGE)}",
            "sweep": "g = 0 upward; g = 0 affine is exact (b = 0, alpha = 1, the g -> 0 limit)",
            "deterministic": True,
            "global_restarts": info["global_restarts"],
        },
        "fit_errors": per_g_errors(g, rows),
        "fit_errors_note": "per grid g; rel_rms = the fitted norm, l2_rel = ||q - p||_2 / ||p||_2, max_rel = max |q - p| / p; "
                           "sphere combines both hemispheres",
        "generator": {"module": GENERATOR, "version": GENERATOR_VERSION, "package_version": __version__,
                      "command": "ltsd fit-ltsd " + " ".join(argv), "python": platform.python_version(),
                      "numpy": np.__version__},
        "quick": quick,
    }
    if form == "paper":
        meta["tail_scale"] = {"choice": tail_scale,
                              "options": {"1": "amp (S - E), E normalized (E(hemisphere) = 1)",
                                          "pi": "amp (S - pi E): the inverse-cosine base at alpha = 1",
                                          "fitted": "amp (S - c E) with c >= 0 fitted per g"},
                              "decision": TAIL_DECISION if tail_measured is not None else "given on the command line",
                              "measured": tail_measured}
    return meta


def run_fit(args) -> int:
    form = args.form
    k = args.samples_g if args.samples_g is not None else (K_QUICK if args.quick else K_FULL)
    if k < 3 or k % 2 == 0:
        raise UserError(f"--samples-g must be odd and >= 3 (g = 0 is a grid point), got {k}")
    if not (0.0 < args.g_max < 1.0):
        raise UserError(f"--g-max must lie in (0, 1), got {args.g_max}")
    out = Path(args.output) if args.output else (Path(f"ltsd_hg_{form}.quick.npz") if args.quick else ltsd_table_path(form))
    if not out.parent.is_dir():
        raise UserError(f"output folder {out.parent} does not exist")
    progress = not args.no_progress
    t0 = time.perf_counter()
    tail_scale, measured = "fitted", None
    if form == "paper":
        tail_scale = args.tail_scale
        if tail_scale == "auto":
            tail_scale, measured = decide_tail_scale(progress)
            print(f"paper tail scale: {tail_scale} (measured: " + ", ".join(
                f"{n}: median {m['mean_median']:.4f} p95 {m['mean_p95']:.4f}" for n, m in measured.items()) + ")")
    g, rows, paper, info = fit_table(form, k, args.g_max, tail_scale, progress=progress)
    argv = [f"--form {form}", f"--samples-g {k}", f"--g-max {args.g_max:g}"] + (["--quick"] if args.quick else []) \
        + ([f"--tail-scale {args.tail_scale}"] if form == "paper" else [])
    meta = build_meta(form, g, rows, args.g_max, tail_scale, measured, info, bool(args.quick), argv)
    arrays = {"g": g, "params": rows}
    if paper is not None:
        arrays["paper_params"] = paper
    save_table(out, arrays, meta)
    dt = time.perf_counter() - t0
    e = meta["fit_errors"]
    gi = np.array(e["g"])
    print(f"wrote {out}: form {form}, {k} g samples over [-{args.g_max}, {args.g_max}], {dt:.1f} s")
    for i in sorted({int(np.argmin(np.abs(gi - gv))) for gv in (0.0, 0.5, 0.9, 0.95, args.g_max)}):
        print(f"  g = {gi[i]:+.4f}: rel_rms upper {e['upper']['rel_rms'][i]:.4f} lower {e['lower']['rel_rms'][i]:.4f}"
              f" | l2_rel upper {e['upper']['l2_rel'][i]:.4f} lower {e['lower']['l2_rel'][i]:.4f}")
    return 0


def run_report(args) -> int:
    return ltsd_report.write_report(tables_dir=args.tables, out_dir=args.report_dir, count=args.report_quads,
                                    progress=not args.no_progress)


def _main(args) -> int:
    if args.report:
        return run_report(args)
    return run_fit(args)


def register(subparsers) -> None:
    p = subparsers.add_parser("fit-ltsd", help="fit the LTSD tables of the HG phase function (or write their report)",
                              description=__doc__.split("\n\n")[0])
    p.add_argument("--form", choices=("affine", "paper"), default="affine", help="model form (default affine)")
    p.add_argument("--samples-g", type=int, default=None, metavar="K",
                   help=f"g grid size over [-g_max, g_max], odd (default {K_FULL}; --quick: {K_QUICK})")
    p.add_argument("--g-max", type=float, default=G_MAX, help=f"largest |g| of the grid (default {G_MAX})")
    p.add_argument("--quick", action="store_true",
                   help=f"a few g values ({K_QUICK}, a subset of the full grid) for tests; writes ./ltsd_hg_FORM.quick.npz unless -o")
    p.add_argument("--tail-scale", choices=("auto", "1", "pi", "fitted"), default="auto",
                   help="paper form: scale c of the tail's S - c E (auto: decided by measurement, default)")
    p.add_argument("-o", "--output", default=None, metavar="FILE", help="table file to write (default: the shipped one)")
    p.add_argument("--report", action="store_true", help="write the fit report (fit_tables/reports/ltsd_hg.md + PNGs) of both forms")
    p.add_argument("--tables", default=None, metavar="DIR", help="--report: table folder (default: the shipped tables)")
    p.add_argument("--report-dir", default=None, metavar="DIR", help="--report: output folder (default fit_tables/reports)")
    p.add_argument("--report-quads", type=int, default=1200, metavar="N", help="--report: size of the quad family (default 1200)")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.set_defaults(func=_main)


def main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(prog="fit_ltsd")
    sub = ap.add_subparsers(dest="command", required=True)
    register(sub)
    argv = list(sys.argv[1:] if argv is None else argv)
    args = ap.parse_args(["fit-ltsd", *argv])
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
