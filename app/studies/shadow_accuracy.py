"""Analytic shadows against the shadowed deterministic ground truth (issue 23, SPEC §10).

Per scene, at the references' size (96 x 54) and each N: LTSD with render.shadows = "analytic"
against docs/accuracy_refs/deterministic_shadowed/<scene>.npz: the air-light's and the whole
image's rel. RMSE, and the shadow error fraction ||LTSD - ref|| / ||ref_unshadowed - ref||
(pixels x channels; the unshadowed reference from docs/accuracy_refs/deterministic/), which is
1.0 for an unshadowed image and 0 for an exact one. The unshadowed LTSD's figures beside them,
and the error of the shadows alone: ||(LTSD - LTSD_unshadowed) - (ref - ref_unshadowed)|| /
||ref_unshadowed - ref|| (whole image), which leaves out LTSD's unshadowed error; and the floor,
the fraction that exact shadows on this unshadowed LTSD would score: LTSD_unshadowed + (ref -
ref_unshadowed) against ref, that is ||LTSD_unshadowed - ref_unshadowed|| / ||ref_unshadowed - ref||
(air-light / whole image). No visibility method reaches a fraction below it except by errors that
cancel the unshadowed method's own.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from ltsd.gpu.renderer import LoopBudgetError, default_renderer
from ltsd.reference.deterministic import load_reference
from ltsd.scene import N_MAX
from ltsd.studies.reference_accuracy import (
    DEFAULT_REF_DIR, DEFAULT_SHADOWED_REF_DIR, SHADOWED_SCENES, air_and_full, reference_path,
    reference_scene, rel_rmse
)


def shadow_accuracy(renderer, name: str, Ns=(8, 16, 32), ref_dir=DEFAULT_SHADOWED_REF_DIR,
                    bare_dir=DEFAULT_REF_DIR) -> dict:
    scene = reference_scene(name)
    ref = load_reference(reference_path(ref_dir, name), scene, shadows=True)
    bare = load_reference(reference_path(bare_dir, name), scene)
    ref_air, ref_total = ref["air"], ref["air"] + ref["surface"]
    bare_air, bare_total = bare["air"], bare["air"] + bare["surface"]

    def fraction(img, r, b):
        d = np.linalg.norm(b - r)
        return float(np.linalg.norm(img - r) / d) if d > 0 else float("nan")

    out = {"scene": name, "shadow_share_air": float(np.linalg.norm(bare_air - ref_air) / np.linalg.norm(ref_air)),
           "shadow_share_total": float(np.linalg.norm(bare_total - ref_total) / np.linalg.norm(ref_total)), "N": {}}
    for N in Ns:
        row, airs, fulls = {}, {}, {}
        try:
            for sh in ("analytic", "none"):
                airs[sh], fulls[sh] = air_and_full(renderer, scene, N, shadows=sh)
        except LoopBudgetError:  # llvmpipe: the image would be wrong (docs/accuracy.md)
            out["N"][str(N)] = {"lost_loop_trips": True}
            continue
        for sh in ("analytic", "none"):
            air, full = airs[sh], fulls[sh]
            row[sh] = {"air": rel_rmse(air, ref_air), "total": rel_rmse(full, ref_total),
                       "fraction_air": fraction(air, ref_air, bare_air), "fraction_total": fraction(full, ref_total, bare_total)}
        row["shadows_alone"] = fraction(fulls["analytic"] - fulls["none"], ref_total - bare_total, 0.0 * bare_total)
        row["floor_air"] = fraction(airs["none"] - bare_air + ref_air, ref_air, bare_air)
        row["floor_total"] = fraction(fulls["none"] - bare_total + ref_total, ref_total, bare_total)
        out["N"][str(N)] = row
    return out


def shadow_accuracy_markdown(rows) -> str:
    lines = ["| scene | N | air-light rel. RMSE | whole image rel. RMSE | shadow error fraction (air / whole) | shadows alone | floor: exact shadows on the unshadowed LTSD (air / whole) | unshadowed LTSD: rel. RMSE (whole), fraction |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        for N, v in r["N"].items():
            if v.get("lost_loop_trips"):
                lines.append(f"| {r['scene']} | {N} | the driver's loop budget ran out (LoopBudgetError): lower N |"
                             + " |" * 5)
                continue
            a, u = v["analytic"], v["none"]
            lines.append(f"| {r['scene']} | {N} | {a['air']:.2%} | {a['total']:.2%} | {a['fraction_air']:.3f} / "
                         f"{a['fraction_total']:.3f} | {v['shadows_alone']:.3f} | {v['floor_air']:.3f} / {v['floor_total']:.3f} | {u['total']:.1%}, {u['fraction_total']:.2f} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    """python -m ltsd.studies.shadow_accuracy [SCENE ...] [--N N ...]: the table for the scenes
    (default: every scene with a shadowed reference) whose shadowed references have been written."""
    ap = argparse.ArgumentParser(prog="python -m ltsd.studies.shadow_accuracy", description=main.__doc__.split(": ", 1)[1])
    ap.add_argument("scenes", nargs="*", metavar="SCENE", help=f"of {', '.join(SHADOWED_SCENES)} (default: all)")
    ap.add_argument("--N", nargs="+", type=int, default=[8, 16, 32], metavar="N",
                    help=f"sample counts, 1 to {N_MAX} (default: 8 16 32; llvmpipe's loop budget refuses coloured_lights from 128, docs/accuracy.md)")
    args = ap.parse_args(argv)
    names = args.scenes or list(SHADOWED_SCENES)
    bad = [N for N in args.N if not 1 <= N <= N_MAX]
    if bad:
        ap.error(f"--N {' '.join(map(str, bad))}: N is from 1 to {N_MAX}")
    unknown = [n for n in names if n not in SHADOWED_SCENES]
    if unknown:
        ap.error(f"{', '.join(unknown)}: no shadowed reference is made for it; the scenes are {', '.join(SHADOWED_SCENES)}")
    missing = [n for n in names if not reference_path(DEFAULT_SHADOWED_REF_DIR, n).is_file()]
    if missing:
        print(f"not written yet (ltsd ground-truth --shadows), left out: {', '.join(missing)}", file=sys.stderr)
    rows = [shadow_accuracy(default_renderer(), n, Ns=args.N) for n in names if n not in missing]
    print(shadow_accuracy_markdown(rows) if rows else "no shadowed reference written yet (ltsd ground-truth --shadows)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
