"""Equal-time study (`ltsd bench --equal-time`): the LTSD frame at N = 4 ... 64 against the
Monte Carlo estimator given the same wall time, both measured against a converged reference."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ltsd.image import atomic_write
from ltsd.reference.converged import converged_reference
from ltsd.reference.mc import MCSettings, render_mc_timed
from ltsd.studies.metrics import error_metrics


def _time_ltsd(r, scene, frames: int) -> float:
    prog, uni = r.ltsd_program(scene)
    r.draw(prog, scene, scene.width, scene.height, uni)
    r.ctx.finish()
    times = []
    for _ in range(frames):
        t = time.perf_counter()
        r.draw(prog, scene, scene.width, scene.height, uni)
        r.ctx.finish()
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def equal_time_study(r, scene, *, Ns=(4, 8, 16, 32, 64), ref_spp=2048, batches=8, frames=5, mc_spp_max=256,
                     use_cache=True, progress=False) -> dict:
    s = MCSettings()
    ref, se_y, info = converged_reference(r, scene, s, ref_spp, batches, use_cache=use_cache, progress=progress)
    r.program("mc_main.frag")
    render_mc_timed(r, scene, 1, seed=7, settings=s)  # warm-up
    r.ctx.finish()
    curve = []
    spp = 1
    while spp <= mc_spp_max:
        t = time.perf_counter()
        img, n = render_mc_timed(r, scene, spp, seed=11 + spp, settings=s)
        dt = time.perf_counter() - t
        curve.append({"spp": n, "seconds": dt, **error_metrics(img, ref, se_y)})
        spp *= 2
    # fit rel. RMSE^2 = c / time (the MC variance law) on the debiased figures
    tt = np.array([c["seconds"] for c in curve])
    ee = np.array([c["rel_rmse_debiased"] for c in curve])
    ok = ee > 0
    c_fit = float(np.exp(np.mean(np.log(ee[ok] ** 2 * tt[ok])))) if ok.any() else float("nan")
    rows = []
    for N in Ns:
        sN = scene.with_overrides(N=N)
        t_ltsd = _time_ltsd(r, sN, frames)
        e_ltsd = error_metrics(r.render(sN), ref, se_y)
        t = time.perf_counter()
        img, n = render_mc_timed(r, scene, 100000, seed=101 + N, settings=s, time_budget=t_ltsd)
        t_mc = time.perf_counter() - t
        e_mc = error_metrics(img, ref, se_y)
        target = e_ltsd["rel_rmse_debiased"]
        rows.append({"N": N, "ltsd_seconds": t_ltsd, "ltsd": e_ltsd, "mc_spp": n, "mc_seconds": t_mc, "mc": e_mc,
                     "error_ratio_mc_over_ltsd": e_mc["rel_rmse_debiased"] / max(target, 1e-12),
                     "mc_seconds_to_ltsd_error": c_fit / target ** 2 if target > 0 else float("inf")})
    return {"scene": scene.source, "width": scene.width, "height": scene.height, "g": scene.g,
            "reference": {"spp": ref_spp, "batches": batches, **info,
                          "noise_rel_rmse": error_metrics(ref, ref, se_y)["reference_noise_rel_rmse"]},
            "mc_settings": s.key(), "mc_curve": curve, "mc_fit_c": c_fit, "equal_time": rows}


def plot_equal_time(res, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 4), dpi=140)
    c = res["mc_curve"]
    ax.loglog([p["seconds"] for p in c], [p["rel_rmse_debiased"] for p in c], "o-", color="tab:blue",
              label="Monte Carlo (1, 2, 4, ... spp)")
    tt = np.geomspace(min(p["seconds"] for p in c) / 3, max(p["seconds"] for p in c) * 3, 50)
    ax.loglog(tt, np.sqrt(res["mc_fit_c"] / tt), ":", color="tab:blue", alpha=0.6, label="MC fit  err ∝ t^-1/2")
    rows = res["equal_time"]
    ax.loglog([r["ltsd_seconds"] for r in rows], [r["ltsd"]["rel_rmse_debiased"] for r in rows], "s", color="tab:red",
              label="LTSD N = 4 ... 64")
    for r in rows:
        ax.annotate(f"N={r['N']}", (r["ltsd_seconds"], r["ltsd"]["rel_rmse_debiased"]), fontsize=7,
                    textcoords="offset points", xytext=(4, 4))
    ax.loglog([r["mc_seconds"] for r in rows], [r["mc"]["rel_rmse_debiased"] for r in rows], "^", color="tab:green",
              label="MC given the LTSD frame time")
    ax.axhline(res["reference"]["noise_rel_rmse"], color="grey", lw=0.8, ls="--", label="reference noise")
    ax.set_xlabel("frame time [s] (this machine)")
    ax.set_ylabel("relative RMSE vs converged MC (debiased)")
    ax.set_title(f"{Path(res['scene']).stem}, {res['width']}x{res['height']}", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    atomic_write(path, lambda p: fig.savefig(p, format="png"))
    plt.close(fig)
