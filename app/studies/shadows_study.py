"""The shadows study: error against time of analytic shadows (one LTSD frame), plain shadowed
MC, the ratio estimator raw and denoised, and its limit, against the deterministic shadowed
reference (noise-free; `--reference mc`: a converged shadowed MC); writes docs/shadows*.png/json.

    python -m ltsd.studies.shadows_study shafts --out docs
"""

from __future__ import annotations

import time

import numpy as np

from ltsd.gpu.renderer import default_renderer
from ltsd.image import srgb_encode, tone_map
from ltsd.reference.mc import MCSettings, render_mc_batches, render_mc_timed
from ltsd.reference.shadows import TERMS, RatioEstimator, safe_ratio
from ltsd.scene import load_scene
from ltsd.reference.deterministic import load_reference
from ltsd.studies.metrics import error_metrics
from ltsd.studies.reference_accuracy import DEFAULT_SHADOWED_REF_DIR, reference_path, reference_scene, rel_rmse
from ltsd.reference.converged import LUMA as _L, REF_SEED


# what the plot, the table and the printout show: RMSE / RMS of the reference over pixels x
# channels of linear radiance, as docs/accuracy.md and the 2 % bounds (luminance
# RMSE / mean, error_metrics' rel_rmse, is kept in the JSON: a few pixels of the light seen
# through the window decide it)
METRIC = "rel_rmse_rgb"


def _errors(img, ref, se_y=None) -> dict:
    return {**error_metrics(img, ref, se_y), METRIC: rel_rmse(img, ref)}


def _mc_timed(r, scene, spp, seed, shadows):
    t0 = time.perf_counter()
    img, _ = render_mc_timed(r, scene, spp, seed=seed, settings=MCSettings(shadows=shadows))
    r.ctx.finish()
    return img, time.perf_counter() - t0


def shadow_study(r, scene, *, reference=None, ref_spp=1024, ref_batches=8, limit_spp=512,
                 mc_spps=(1, 2, 4, 8, 16, 32, 64, 128), ratio_spps=(1, 2, 4, 8, 16, 32, 64), seed=0, progress=print) -> dict:
    """Errors (METRIC, and ltsd.studies.metrics.error_metrics' luminance ones) against `reference` (a
    noise-free image: the deterministic shadowed reference) or, if None, a converged shadowed MC
    of ref_spp, of: one LTSD frame with analytic shadows, plain shadowed MC at several spp, and the
    ratio estimator (raw and denoised) accumulated progressively; each with its wall time. Also
    the ratio estimator's limit LTSD_air x q_air + LTSD_surf x q_surf with q from converged
    independent MC of each term."""
    if reference is None:
        ref, se, _ = render_mc_batches(r, scene, ref_spp, ref_batches, seed=REF_SEED, shadows=True)
        se_y = np.sqrt(np.tensordot(se.astype(np.float64) ** 2, _L ** 2, axes=([2], [0])))
        label = f"MC reference, {ref_spp} spp"
        progress(f"reference {ref_spp} spp done")
    else:
        ref, se_y, label = np.asarray(reference, np.float64), None, "deterministic reference"
    out = {"scene": scene.source, "width": scene.width, "height": scene.height, "reference": label,
           "mc": [], "ratio": [], "ratio_denoised": []}
    ltsd_full = r.render(scene.with_overrides(shadows="none"))
    out["ltsd_unshadowed"] = _errors(ltsd_full, ref, se_y)
    analytic = scene.with_overrides(shadows="analytic")
    r.render(analytic)  # compiled once, not timed (as the other methods' programs)
    t0 = time.perf_counter()
    ltsd_analytic = r.render(analytic)
    out["ltsd_analytic"] = {"time_s": time.perf_counter() - t0, **_errors(ltsd_analytic, ref, se_y)}
    _mc_timed(r, scene, 1, seed + 11, True)  # compiled once, not timed
    for n in mc_spps:
        img, dt = _mc_timed(r, scene, n, seed + 11, True)
        out["mc"].append({"spp": n, "time_s": dt, **_errors(img, ref, se_y)})
    progress("plain MC curve done")
    est = RatioEstimator(r, scene, seed=seed, depth=False)
    est.guides("airlight"); est.guides("surface")  # compiled / computed once (counted below)
    done = 0
    imgs = {}
    for n in ratio_spps:
        est.add(n - done)
        done = n
        raw = est.image()
        t0 = time.perf_counter()
        dn = est.image(denoise=True)
        t_dn = time.perf_counter() - t0
        out["ratio"].append({"spp": n, "time_s": est.elapsed, **_errors(raw, ref, se_y)})
        out["ratio_denoised"].append({"spp": n, "time_s": est.elapsed + t_dn, **_errors(dn, ref, se_y)})
        imgs[n] = (raw, dn)
    progress("ratio curve done")
    q = {}
    for m in TERMS:
        s = scene.with_overrides(mode=m)
        num, _ = _mc_timed(r, s, limit_spp, REF_SEED + 1, True)
        den, _ = _mc_timed(r, s, limit_spp, REF_SEED + 1, False)
        q[m] = safe_ratio(num, den)
    limit = (est.ltsd["airlight"] * q["airlight"] + est.ltsd["surface"] * q["surface"]).astype(np.float32)
    out["limit_vs_reference"] = _errors(limit, ref, se_y)
    out["ratio_vs_limit"] = [{"spp": n, **_errors(imgs[n][0], limit)} for n in ratio_spps]
    out["ratio_denoised_vs_limit"] = [{"spp": n, **_errors(imgs[n][1], limit)} for n in ratio_spps]
    progress("limit done")
    return out, {"reference": ref, "ltsd": ltsd_full, "ltsd_analytic": ltsd_analytic, "limit": limit, "ratio": imgs}


def _interp_mc_at(rows, t):
    ts = np.array([r["time_s"] for r in rows]); es = np.array([r[METRIC] for r in rows])
    return float(np.exp(np.interp(np.log(t), np.log(ts), np.log(es)))) if ts[0] <= t <= ts[-1] else None


def write_figures(res, imgs, scene, outdir, pic_spp=8):
    """docs/shadows_error.png (error against time), docs/shadows.png (side by side),
    docs/shadows.json, and the markdown table (returned)."""
    import json
    from pathlib import Path

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(5.5, 3.8), dpi=130)
    for key, label, st in (("mc", "plain MC (shadow rays)", "o-"), ("ratio", "ratio estimator", "s-"),
                           ("ratio_denoised", "ratio estimator + denoiser", "^-")):
        rows = res[key]
        ax.loglog([r["time_s"] for r in rows], [r[METRIC] for r in rows], st, label=label)
    if "ltsd_analytic" in res:
        a = res["ltsd_analytic"]
        ax.loglog([a["time_s"]], [a[METRIC]], "*", ms=11, color="C3", label="analytic shadows (one LTSD frame)")
    ax.axhline(res["limit_vs_reference"][METRIC], color="grey", ls="--", lw=1, label="ratio limit (LTSD x true ratio)")
    ax.axhline(res["ltsd_unshadowed"][METRIC], color="k", ls=":", lw=1, label="unshadowed LTSD")
    ax.set_xlabel("wall time (s, llvmpipe)"); ax.set_ylabel(f"rel. RMSE (RGB) vs {res['reference'].split(',')[0]}")
    ax.set_title(f"{Path(res['scene']).stem} {res['width']}x{res['height']}", fontsize=9)
    ax.legend(fontsize=7); ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout(); fig.savefig(outdir / "shadows_error.png"); plt.close(fig)

    raw, dn = imgs["ratio"][pic_spp]
    t_ratio = next(r["time_s"] for r in res["ratio"] if r["spp"] == pic_spp)
    mc_row = min(res["mc"], key=lambda r: abs(np.log(r["time_s"] / t_ratio)))
    mc_img, _ = _mc_timed(default_renderer(), scene, mc_row["spp"], 11, True)
    panels = [("LTSD, no shadows", imgs["ltsd"]), ("LTSD, analytic shadows", imgs["ltsd_analytic"]),
              (f"ratio, {pic_spp} spp", raw), (f"ratio + denoiser, {pic_spp} spp", dn),
              (f"plain MC, {mc_row['spp']} spp (~equal time)", mc_img), (res["reference"], imgs["reference"])]
    fig, axes = plt.subplots(1, len(panels), figsize=(2.6 * len(panels), 2.6 * scene.height / scene.width + 0.5), dpi=150)
    for a, (label, im) in zip(axes, panels):
        a.imshow(srgb_encode(tone_map(im, scene.exposure, scene.tone)), interpolation="nearest")
        a.set_title(label, fontsize=7); a.axis("off")
    fig.tight_layout(); fig.savefig(outdir / "shadows.png"); plt.close(fig)

    lines = ["| spp (ratio) | time (s) | ratio rel. RMSE | + denoiser | plain MC at equal time (interp.) | ratio vs its limit |",
             "|---|---|---|---|---|---|"]
    for r0, r1, rl in zip(res["ratio"], res["ratio_denoised"], res["ratio_vs_limit"]):
        mc = _interp_mc_at(res["mc"], r0["time_s"])
        lines.append(f"| {r0['spp']} | {r0['time_s']:.1f} | {r0[METRIC]:.1%} | {r1[METRIC]:.1%} | "
                     f"{'—' if mc is None else f'{mc:.1%}'} | {rl[METRIC]:.1%} |")
    res["table_markdown"] = "\n".join(lines)
    (outdir / "shadows.json").write_text(json.dumps(res, indent=1) + "\n")
    return res["table_markdown"]


def main(argv=None):
    """python -m ltsd.studies.shadows_study [--width W --height H --out docs]: the issue-9 figures."""
    import argparse

    p = argparse.ArgumentParser(prog="python -m ltsd.studies.shadows_study")
    p.add_argument("scene", nargs="?", default="shafts")
    p.add_argument("--reference", choices=("deterministic", "mc"), default="deterministic",
                   help="the committed deterministic shadowed reference (96 x 54), or a converged shadowed MC")
    p.add_argument("--width", type=int, default=96, help="--reference mc only")
    p.add_argument("--height", type=int, default=54, help="--reference mc only")
    p.add_argument("--ref-spp", type=int, default=1024, help="--reference mc only")
    p.add_argument("--out", default="docs")
    a = p.parse_args(argv)
    r = default_renderer()
    if a.reference == "deterministic":
        s = reference_scene(a.scene)
        ref = load_reference(reference_path(DEFAULT_SHADOWED_REF_DIR, a.scene), s, shadows=True)
        s = s.with_overrides(N=16)  # the LTSD frames at the N of the accuracy bounds
        res, imgs = shadow_study(r, s, reference=ref["air"] + ref["surface"], progress=lambda m: print(m, flush=True))
    else:
        s = load_scene(a.scene).with_overrides(width=a.width, height=a.height)
        res, imgs = shadow_study(r, s, ref_spp=a.ref_spp, progress=lambda m: print(m, flush=True))
    print(write_figures(res, imgs, s, a.out))
    print(f"limit vs reference: {res['limit_vs_reference'][METRIC]:.2%}; unshadowed LTSD vs reference: "
          f"{res['ltsd_unshadowed'][METRIC]:.2%}; analytic shadows: {res['ltsd_analytic'][METRIC]:.2%} "
          f"in {res['ltsd_analytic']['time_s']:.2f} s")


if __name__ == "__main__":
    main()
