"""Issue 10 study: accuracy beyond the paper at (nearly) equal cost, measured as `ltsd compare`
measures it, on every shipped scene (the showcase scenes and the stress_* scenes).

    python -m ltsd.studies.switch_study [SCENES...] [--width 96 --height 54 --spp 1024 --frames 5]
                                  [--json docs/accuracy_study.json] [--markdown docs/accuracy_tables.md]
    python -m ltsd.studies.switch_study --bench "paper,T fan-rule,all switches" --frames 9   # frame times only

Per scene: the two unshadowed Monte Carlo references of `ltsd compare`'s decomposition
(ltsd.reference.converged.converged_reference, same cache, same seeds): "T(A) MC" (Algorithm 1's
centroid transmittance; LTSD's error against it is phase fit + quadrature) and "exact-T MC"
(exact per-direction transmittance; the main figure). For each LTSD variant (the accuracy
switches render.nodes / render.light_T / render.peak and N):
- rel. RMSE (raw and debiased: the reference's own noise removed) and the 99th-percentile
  per-pixel relative error against both references (ltsd.studies.metrics.error_metrics);
- the T(A)-attributable error as `ltsd compare` decomposes it: rel. RMSE against exact-T MC minus
  rel. RMSE against T(A) MC. For a rule other than the paper's this difference mixes signs (the
  rule moves LTSD away from the centroid-T(A) MC on purpose), so the study also reports the
  T(A) residual: rel. RMS of (this variant - the same variant with centroid T(A)) - (exact-T MC
  - T(A) MC), i.e. how far the rule's correction is from the true transmittance correction,
  independent of the phase fit and quadrature errors (for the paper's rule it is the whole
  true correction);
- frame time: median over interleaved frames of the LTSD pass at --time-size, wall clock
  and process CPU time (llvmpipe's threads included; on a shared machine the CPU time is the
  steadier measure of cost), and the ratio to the paper variant's CPU time.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from ltsd.gpu.context import describe
from ltsd.gpu.renderer import default_renderer
from ltsd.reference.converged import converged_reference
from ltsd.reference.mc import MCSettings
from ltsd.scene import load_scene, shipped_scenes
from ltsd.scene.limits import PAPER
from ltsd.studies.mc_comparison import DECOMPOSITION
from ltsd.studies.metrics import error_metrics

BASELINE = {"N": 32, **PAPER}  # Algorithm 1 as published, at N = 32
SWITCHES = dict(nodes="equiangular", light_T="fan-rule", peak="two")  # every improvement on
VARIANTS = {
    # name: (LTSD overrides, item)
    "paper": (BASELINE, "baseline"),
    "T mean-direction": ({**BASELINE, "light_T": "mean-direction"}, "T"),
    "T fan-rule": ({**BASELINE, "light_T": "fan-rule"}, "T"),
    "uniform N=8": ({**BASELINE, "N": 8}, "nodes"),
    "equiangular N=8": ({**BASELINE, "N": 8, "nodes": "equiangular"}, "nodes"),
    "equiangular N=32": ({**BASELINE, "nodes": "equiangular"}, "nodes"),
    "mis N=8": ({**BASELINE, "N": 8, "nodes": "mis"}, "nodes"),
    "mis N=32": ({**BASELINE, "nodes": "mis"}, "nodes"),
    "peak two-lobe": ({**BASELINE, "peak": "two"}, "peak"),
    "all switches": ({**BASELINE, **SWITCHES}, "defaults"),
    "all switches N=8": ({**BASELINE, **SWITCHES, "N": 8}, "defaults"),
}
REFS = ("phase_fit_and_quadrature", "plus_centroid_transmittance")


def _frame_times(r, scenes: dict, frames: int) -> dict:
    """{name: (wall median, cpu median)} of the LTSD pass, variants interleaved frame by frame."""
    progs = {k: r.ltsd_program(s) for k, s in scenes.items()}

    def once(s, pu):
        c, t = time.process_time(), time.perf_counter()
        r.draw(*pu[:1], s, s.width, s.height, pu[1])
        r.ctx.finish()
        return time.perf_counter() - t, time.process_time() - c

    for k, s in scenes.items():
        once(s, progs[k])  # warm-up
    acc = {k: [] for k in scenes}
    for _ in range(frames):
        for k, s in scenes.items():
            acc[k].append(once(s, progs[k]))
    return {k: tuple(float(x) for x in np.median(np.array(v), axis=0)) for k, v in acc.items()}


def study_scene(r, name: str, width: int, height: int, spp: int, batches: int, frames: int,
                variants=VARIANTS, progress=False, time_size=None) -> dict:
    base = load_scene(name).with_overrides(width=width, height=height)
    refs = {}
    for key, label, kw in DECOMPOSITION:
        if key in REFS:
            ref, se, info = converged_reference(r, base, MCSettings(**kw), spp, batches, progress=progress)
            refs[key] = (ref, se, label, info)
    scenes = {v: base.with_overrides(**over) for v, (over, _) in variants.items()}
    out = {"scene": name, "g": base.g, "width": width, "height": height, "spp": spp, "batches": batches,
           "references": {k: {"against": v[2], "cached": v[3]["cached"], "seconds": v[3]["seconds"]} for k, v in refs.items()},
           "variants": {}}
    images = {v: r.render(s) for v, s in scenes.items()}
    (ref_T, se_T, _, _), (ref_x, se_x, _, _) = refs["phase_fit_and_quadrature"], refs["plus_centroid_transmittance"]
    for v, s in scenes.items():
        img = images[v]
        e = {k: error_metrics(img, ref, se) for k, (ref, se, _, _) in refs.items()}
        t_attr = {m: e["plus_centroid_transmittance"][m] - e["phase_fit_and_quadrature"][m]
                  for m in ("rel_rmse", "rel_rmse_debiased")}
        # T(A) residual: how far the rule's own correction (this variant minus the same variant with
        # the paper's centroid T(A)) is from the true one (exact-T MC minus centroid-T MC, same seeds)
        base = images.get(next((k for k, o in scenes.items() if o.light_T == "centroid" and o.nodes == s.nodes
                                and o.peak == s.peak and o.N == s.N), None))
        if base is None:
            base = r.render(s.with_overrides(light_T="centroid"))
        t_res = error_metrics(img - base + ref_T, ref_x, np.sqrt(se_T ** 2 + se_x ** 2))
        out["variants"][v] = {"options": variants[v][0], "item": variants[v][1], "errors": e, "T_attributable": t_attr,
                              "T_residual": t_res}
    tw, th = time_size or (width, height)
    times = _frame_times(r, {v: s.with_overrides(width=tw, height=th) for v, s in scenes.items()}, frames)
    out["time_size"] = [tw, th]
    base_cpu = times["paper"][1] if "paper" in times else None
    for v, (wall, cpu) in times.items():
        out["variants"][v]["frame"] = {"wall_s": wall, "cpu_s": cpu, "cpu_ratio": cpu / base_cpu if base_cpu else None}
    return out


def _pct(x, d=1):
    return "—" if x is None else f"{100 * x:.{d}f}%"


def markdown(doc: dict) -> str:
    """The tables of docs/accuracy.md: per item, per scene, before (paper) / after."""
    scenes = doc["scenes"]
    L = []

    def row_metrics(v, ref="plus_centroid_transmittance"):
        e = v["errors"][ref]
        return f"{_pct(e['rel_rmse'])} ({_pct(e['rel_rmse_debiased'])}) | {_pct(e['p99_rel_error'])}"

    def ft(v):
        f = v["frame"]
        return f"{1000 * f['wall_s']:.0f} / {1000 * f['cpu_s']:.0f} ms ({f['cpu_ratio']:.2f}x)"

    L.append("### Item 1 — light transmittance T(A)\n")
    L.append("LTSD N = 32 uniform, one-lobe table; errors against the exact-transmittance MC. "
             "T(A)-attributable (as `ltsd compare` decomposes it) = rel. RMSE vs exact-T MC minus rel. RMSE vs "
             "T(A) MC. T(A) residual = rel. RMS of the rule's correction (variant minus the same options with "
             "centroid T(A)) minus the true correction (exact-T MC minus T(A) MC); reduction = the paper's residual "
             "over the rule's.\n")
    L.append("| scene | T(A) rule | rel. RMSE (debiased) | p99 rel. err. | T(A)-attributable | T(A) residual | reduction | frame wall / CPU (CPU vs paper) |")
    L.append("|---|---|---|---|---|---|---|---|")
    for name, sc in scenes.items():
        V = sc["variants"]
        base = V["paper"]["T_residual"]["rel_rmse"]
        for v, label in (("paper", "centroid (paper)"), ("T mean-direction", "mean direction"), ("T fan-rule", "fan rule")):
            ta, tr = V[v]["T_attributable"], V[v]["T_residual"]["rel_rmse"]
            red = "—" if v == "paper" else f"{base / max(tr, 1e-6):.1f}x"
            L.append(f"| {name} | {label} | {row_metrics(V[v])} | {_pct(ta['rel_rmse'], 2)} | {_pct(tr, 2)} | {red} | {ft(V[v])} |")
    def variant_table(title, intro, header, variants, lead=lambda sc: ""):
        """One row per scene and variant: both errors (the phase fit and quadrature alone, then
        against the exact-T MC) and the frame time."""
        L.append(f"\n### {title}\n")
        L.append(intro + "\n")
        L.append(f"| scene | {header} | vs T(A) MC: rel. RMSE (debiased) | p99 | vs exact-T MC: rel. RMSE (debiased) | p99 "
                 "| frame wall / CPU (CPU vs paper) |")
        L.append("|---|" + "---|" * (header.count("|") + 6))
        for name, sc in scenes.items():
            V = sc["variants"]
            for v, label in variants:
                L.append(f"| {name} | {lead(sc)}{label} | {row_metrics(V[v], 'phase_fit_and_quadrature')} | "
                         f"{row_metrics(V[v])} | {ft(V[v])} |")

    variant_table("Item 2 — quadrature nodes along the ray",
                  "Centroid T(A), one-lobe table. Errors against the T(A) MC (phase fit + quadrature only) and "
                  "against the exact-T MC.", "nodes",
                  (("paper", "uniform N=32 (paper)"), ("uniform N=8", "uniform N=8"), ("equiangular N=8", "equiangular N=8"),
                   ("equiangular N=32", "equiangular N=32"), ("mis N=8", "mis N=8"), ("mis N=32", "mis N=32")))
    variant_table("Item 3 — the forward peak (render level)",
                  "LTSD N = 32 uniform, centroid T(A); one-lobe (shipped) vs two-lobe peak table.", "g | peak lobes",
                  (("paper", "one (shipped)"), ("peak two-lobe", "two")), lead=lambda sc: f"{sc['g']:g} | ")
    L.append("\n### All together — the new defaults\n")
    L.append("| scene | variant | vs exact-T MC: rel. RMSE (debiased) | p99 rel. err. | frame wall / CPU (CPU vs paper) |")
    L.append("|---|---|---|---|---|")
    for name, sc in scenes.items():
        V = sc["variants"]
        for v, label in (("paper", "paper: uniform N=32, centroid T(A), one lobe"),
                         ("all switches", "equiangular N=32, fan rule, two lobes"),
                         ("all switches N=8", "equiangular N=8, fan rule, two lobes")):
            L.append(f"| {name} | {label} | {row_metrics(V[v])} | {ft(V[v])} |")
    return "\n".join(L)


def bench(args) -> int:
    """Frame CPU time ratios to the first listed variant, interleaved frame by frame."""
    r = default_renderer()
    names = args.scenes or shipped_scenes()
    wanted = [v.strip() for v in args.bench.split(",")]
    tw, th = (int(v) for v in args.time_size.lower().split("x"))
    path = Path(args.json)
    doc = json.loads(path.read_text()) if path.is_file() else {}
    out = {"variants": wanted, "time_size": [tw, th], "frames": args.frames, "scenes": {}}
    for name in names:
        base = load_scene(name).with_overrides(width=tw, height=th)
        times = _frame_times(r, {v: base.with_overrides(**VARIANTS[v][0]) for v in wanted}, args.frames)
        ref = times[wanted[0]][1]
        out["scenes"][name] = {v: {"wall_s": w, "cpu_s": c, "cpu_ratio": c / ref} for v, (w, c) in times.items()}
        print(f"{name:18s} " + "  ".join(f"{v}: {1000 * c:.0f} ms CPU ({c / ref:.2f}x)" for v, (_, c) in times.items()),
              flush=True)
    ratios = {v: float(np.median([sc[v]["cpu_ratio"] for sc in out["scenes"].values()])) for v in wanted}
    out["median_cpu_ratio"] = ratios
    print("median CPU ratio over the scenes: " + ", ".join(f"{v} {x:.2f}x" for v, x in ratios.items()))
    doc["bench"] = out
    path.write_text(json.dumps(doc, indent=1) + "\n")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenes", nargs="*")
    ap.add_argument("--width", type=int, default=96)
    ap.add_argument("--height", type=int, default=54)
    ap.add_argument("--spp", type=int, default=1024)
    ap.add_argument("--batches", type=int, default=8)
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--time-size", default="192x108", help="WxH at which frame times are measured")
    ap.add_argument("--json", default="docs/accuracy_study.json")
    ap.add_argument("--markdown", default=None, help="also write the tables here")
    ap.add_argument("--tables-only", action="store_true", help="print (and --markdown write) the tables of --json")
    ap.add_argument("--bench", default=None, metavar="V1,V2,...",
                    help="only time these variants (interleaved, --frames each, at --time-size) on the scenes; "
                         "figures go to the JSON's \"bench\" entry")
    args = ap.parse_args(argv)
    if args.bench:
        return bench(args)
    if args.tables_only:
        md = markdown(json.loads(Path(args.json).read_text()))
        print(md)
        if args.markdown:
            Path(args.markdown).write_text(md + "\n")
        return 0
    r = default_renderer()
    names = args.scenes or shipped_scenes()
    path = Path(args.json)
    doc = json.loads(path.read_text()) if path.is_file() else {}
    doc.update({"generated_by": "python -m ltsd.studies.switch_study", "renderer": describe(r.ctx)["renderer"],
                "size": [args.width, args.height], "spp": args.spp, "batches": args.batches, "frames": args.frames,
                "time_size": args.time_size})
    doc.setdefault("scenes", {})
    for name in names:
        t = time.perf_counter()
        ts = tuple(int(v) for v in args.time_size.lower().split("x"))
        doc["scenes"][name] = study_scene(r, name, args.width, args.height, args.spp, args.batches, args.frames,
                                          progress=True, time_size=ts)
        V = doc["scenes"][name]["variants"]
        print(f"{name:18s} ({time.perf_counter() - t:.0f} s) " + "  ".join(
            f"{k}: {V[k]['errors']['plus_centroid_transmittance']['rel_rmse']:.2%}" for k in V), flush=True)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(doc, indent=1) + "\n")
    md = markdown(doc)
    print(md)
    if args.markdown:
        Path(args.markdown).write_text(md + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
