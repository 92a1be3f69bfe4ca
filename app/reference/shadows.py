"""Volumetric shadows by ratio estimators (issue 9), after Heitz, Hill & McGuire 2018
("Combining Analytic Direct Illumination and Stochastic Shadows"), applied to the VRE:

    shadowed ≈ LTSD_air × (MC_air,shadowed / MC_air,unshadowed)
             + LTSD_surf × (MC_surf,shadowed / MC_surf,unshadowed)

per pixel and channel. The analytic (unshadowed) LTSD terms come from the LTSD pass in mode
"airlight" / "surface"; the four MC estimates from glsl/mc_main.frag in the same modes, with and
without shadow rays (u_shadows). Shadow rays consume no random numbers, so two MC renders with
the same seeds take exactly the same samples: the numerator is the denominator with the occluded
samples zeroed. Where nothing is occluded the ratio is exactly 1 and the result is the unshadowed
LTSD image (tests/test_shadows.py); noise appears only where there are shadows. Where the
unshadowed MC is 0 the ratio is taken as 1 (the numerator is then 0 as well).

    est = RatioEstimator(renderer, scene)      # LTSD terms rendered once
    est.add(spp=8)                             # progressive: more samples, independent seeds
    img = est.image(denoise=True)              # joint-bilateral filter of numerator/denominator

The denoiser filters numerator and denominator sums with the same joint-bilateral weights (a
spatial Gaussian times a range Gaussian on the log of the guide: the LTSD term's luminance, noise-
free; optionally also the camera-ray depth from the numpy ray caster, depth=True, slow and on the
shaft scene measured worse: 36% vs 29% rel. RMSE at 16 spp, 96x54), then divides: edges of the
unshadowed image are kept, and the ratio (smooth within a shaft) is averaged over neighbours.
"""

from __future__ import annotations

import time

import numpy as np

from ltsd.reference.mc import MCSettings, render_mc_timed

TERMS = ("airlight", "surface")
LUMA = np.array([0.2126, 0.7152, 0.0722], np.float32)


def safe_ratio(num: np.ndarray, den: np.ndarray) -> np.ndarray:
    """num / den, 1 where den == 0 (the numerator is a sample subset, so it is 0 there too)."""
    num = np.asarray(num, np.float64)
    den = np.asarray(den, np.float64)
    out = np.ones_like(den)
    np.divide(num, den, out=out, where=den > 0)
    return out


def depth_guide(scene) -> np.ndarray:
    """(H, W) camera-ray hit distance (max_distance where the ray escapes), via the numpy ray
    caster; a cheap G-buffer for the denoiser."""
    from ltsd.maths import raycast as rc
    from ltsd.scene.pack import camera_ray

    W, H = scene.width, scene.height
    t = np.empty((H, W))
    for py in range(H):
        for px in range(W):
            o, d = camera_ray(scene, W, H, px, py)
            h = rc.ray_cast(scene, o, d)
            t[py, px] = scene.medium.max_distance if h.kind == 0 else h.t
    return t


def joint_bilateral(images, guides, radius: int = 4, sigma_s: float = 2.5, sigma_r: float = 0.25):
    """Filter every (H, W, C) image in `images` with the same weights: spatial Gaussian
    (sigma_s pixels, window 2 radius + 1) times exp(-sum_g (g(p) - g(q))^2 / (2 sigma_r^2))
    over the (H, W) guides (already scaled, e.g. log luminance)."""
    H, W = guides[0].shape
    pad = radius
    gp = [np.pad(g, pad, mode="edge") for g in guides]
    ip = [np.pad(np.asarray(im, np.float64), ((pad, pad), (pad, pad), (0, 0)), mode="edge") for im in images]
    acc = [np.zeros((H, W, im.shape[2])) for im in images]
    wsum = np.zeros((H, W))
    for dy in range(-radius, radius + 1):
        for dx in range(-radius, radius + 1):
            ws = np.exp(-(dx * dx + dy * dy) / (2 * sigma_s ** 2))
            if ws < 1e-4:
                continue
            r2 = np.zeros((H, W))
            for g, gpad in zip(guides, gp):
                r2 += (gpad[pad + dy:pad + dy + H, pad + dx:pad + dx + W] - g) ** 2
            w = ws * np.exp(-r2 / (2 * sigma_r ** 2))
            wsum += w
            for a, im in zip(acc, ip):
                a += w[..., None] * im[pad + dy:pad + dy + H, pad + dx:pad + dx + W]
    return [a / wsum[..., None] for a in acc]


def _log_luma(img: np.ndarray) -> np.ndarray:
    y = np.asarray(img, np.float64) @ LUMA.astype(np.float64)
    return np.log(np.maximum(y, 0.0) + 1e-3 * max(float(y.mean()), 1e-12))


class RatioEstimator:
    """Progressive ratio estimator of the shadowed image (see the module docstring)."""

    def __init__(self, renderer, scene, *, seed: int = 0, settings: MCSettings | None = None, depth: bool = False):
        self.r, self.scene, self.seed = renderer, scene, int(seed)
        base = settings or MCSettings()
        from dataclasses import replace

        self.settings = {s: replace(base, shadows=s) for s in (False, True)}
        t0 = time.perf_counter()
        self.ltsd = {m: renderer.render(scene.with_overrides(mode=m)) for m in TERMS}
        self.time_ltsd = time.perf_counter() - t0
        self.time_mc = 0.0
        self.num = {m: np.zeros((scene.height, scene.width, 3)) for m in TERMS}
        self.den = {m: np.zeros((scene.height, scene.width, 3)) for m in TERMS}
        self.spp = 0
        self.batch = 0
        self._depth = depth
        self._guides = None

    @property
    def elapsed(self) -> float:
        return self.time_ltsd + self.time_mc

    def add(self, spp: int) -> None:
        """spp more samples per pixel in numerator and denominator (the same samples in both;
        a fresh batch of seeds each call)."""
        t0 = time.perf_counter()
        self.batch += 1
        for m in TERMS:
            s = self.scene.with_overrides(mode=m)
            for shadows, store in ((True, self.num), (False, self.den)):
                img, n = render_mc_timed(self.r, s, spp, seed=self.seed, settings=self.settings[shadows], batch=self.batch)
                store[m] += np.asarray(img, np.float64) * n
        self.r.ctx.finish()
        self.spp += spp
        self.time_mc += time.perf_counter() - t0

    def guides(self, m: str):
        if self._guides is None:
            self._guides = {}
            dg = None
            if self._depth:
                try:
                    dg = np.log(np.maximum(depth_guide(self.scene), 1e-3))
                except Exception:  # no numpy ray caster for this scene: luminance guide only
                    dg = None
            self._dg = dg
        if m not in self._guides:
            gs = [_log_luma(self.ltsd[m])]
            if self._dg is not None:
                gs.append(self._dg)
            self._guides[m] = gs
        return self._guides[m]

    def ratios(self, denoise: bool = False, **filter_kw) -> dict:
        out = {}
        for m in TERMS:
            num, den = self.num[m], self.den[m]
            if denoise:
                num, den = joint_bilateral([num, den], self.guides(m), **filter_kw)
            out[m] = safe_ratio(num, den)
        return out

    def image(self, denoise: bool = False, **filter_kw) -> np.ndarray:
        """(H, W, 3) float32: LTSD_air × ratio_air + LTSD_surface × ratio_surface."""
        if self.spp == 0:
            raise ValueError("no samples accumulated: call add(spp) first")
        q = self.ratios(denoise, **filter_kw)
        out = self.ltsd["airlight"] * q["airlight"] + self.ltsd["surface"] * q["surface"]
        return out.astype(np.float32)


def render_shadowed(renderer, scene, spp: int = 16, *, denoise: bool = False, seed: int = 0, step: int = 8) -> np.ndarray:
    """The ratio-estimated shadowed image with `spp` MC samples per pixel (accumulated `step` at a time)."""
    if spp < 1:
        raise ValueError(f"spp must be >= 1, got {spp}")
    est = RatioEstimator(renderer, scene, seed=seed)
    left = int(spp)
    while left > 0:
        n = min(step, left)
        est.add(n)
        left -= n
    return est.image(denoise=denoise)


# --------------------------------------------------------------------------- equal-time study

def _mc_timed(r, scene, spp, seed, shadows):
    t0 = time.perf_counter()
    img, _ = render_mc_timed(r, scene, spp, seed=seed, settings=MCSettings(shadows=shadows))
    r.ctx.finish()
    return img, time.perf_counter() - t0


def shadow_study(r, scene, *, ref_spp=1024, ref_batches=8, limit_spp=512, mc_spps=(1, 2, 4, 8, 16, 32, 64, 128),
                 ratio_spps=(1, 2, 4, 8, 16, 32, 64), seed=0, progress=print) -> dict:
    """Errors (luminance rel. RMSE, ltsd.studies.reference_runs.error_metrics) against the converged shadowed
    MC reference of: plain shadowed MC at several spp, and the ratio estimator (raw and denoised)
    accumulated progressively; each with its wall time. Also the ratio estimator's limit
    LTSD_air x q_air + LTSD_surf x q_surf with q from converged independent MC of each term."""
    from ltsd.reference.mc import render_mc_batches
    from ltsd.studies.reference_runs import LUMA as _L, REF_SEED, error_metrics

    ref, se, _ = render_mc_batches(r, scene, ref_spp, ref_batches, seed=REF_SEED, shadows=True)
    se_y = np.sqrt(np.tensordot(se.astype(np.float64) ** 2, _L ** 2, axes=([2], [0])))
    progress(f"reference {ref_spp} spp done")
    out = {"scene": scene.source, "width": scene.width, "height": scene.height, "ref_spp": ref_spp,
           "mc": [], "ratio": [], "ratio_denoised": []}
    ltsd_full = r.render(scene)
    out["ltsd_unshadowed"] = error_metrics(ltsd_full, ref, se_y)
    for n in mc_spps:
        img, dt = _mc_timed(r, scene, n, seed + 11, True)
        out["mc"].append({"spp": n, "time_s": dt, **error_metrics(img, ref, se_y)})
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
        out["ratio"].append({"spp": n, "time_s": est.elapsed, **error_metrics(raw, ref, se_y)})
        out["ratio_denoised"].append({"spp": n, "time_s": est.elapsed + t_dn, **error_metrics(dn, ref, se_y)})
        imgs[n] = (raw, dn)
    progress("ratio curve done")
    q = {}
    for m in TERMS:
        s = scene.with_overrides(mode=m)
        num, _ = _mc_timed(r, s, limit_spp, REF_SEED + 1, True)
        den, _ = _mc_timed(r, s, limit_spp, REF_SEED + 1, False)
        q[m] = safe_ratio(num, den)
    limit = (est.ltsd["airlight"] * q["airlight"] + est.ltsd["surface"] * q["surface"]).astype(np.float32)
    out["limit_vs_reference"] = error_metrics(limit, ref, se_y)
    out["ratio_vs_limit"] = [{"spp": n, **error_metrics(imgs[n][0], limit)} for n in ratio_spps]
    out["ratio_denoised_vs_limit"] = [{"spp": n, **error_metrics(imgs[n][1], limit)} for n in ratio_spps]
    progress("limit done")
    return out, {"reference": ref, "ltsd": ltsd_full, "limit": limit, "ratio": imgs}


def _interp_mc_at(rows, t):
    ts = np.array([r["time_s"] for r in rows]); es = np.array([r["rel_rmse"] for r in rows])
    return float(np.exp(np.interp(np.log(t), np.log(ts), np.log(es)))) if ts[0] <= t <= ts[-1] else None


def write_figures(res, imgs, scene, outdir, pic_spp=8):
    """docs/shadows_error.png (error against time), docs/shadows.png (side by side),
    docs/shadows.json, and the markdown table (returned)."""
    import json
    from pathlib import Path

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ltsd.image import srgb_encode, tone_map

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(5.5, 3.8), dpi=130)
    for key, label, st in (("mc", "plain MC (shadow rays)", "o-"), ("ratio", "ratio estimator", "s-"),
                           ("ratio_denoised", "ratio estimator + denoiser", "^-")):
        rows = res[key]
        ax.loglog([r["time_s"] for r in rows], [r["rel_rmse"] for r in rows], st, label=label)
    ax.axhline(res["limit_vs_reference"]["rel_rmse"], color="grey", ls="--", lw=1, label="ratio limit (LTSD x true ratio)")
    ax.axhline(res["ltsd_unshadowed"]["rel_rmse"], color="k", ls=":", lw=1, label="unshadowed LTSD")
    ax.set_xlabel("wall time (s, llvmpipe)"); ax.set_ylabel("rel. RMSE vs shadowed MC reference")
    ax.set_title(f"{Path(res['scene']).stem} {res['width']}x{res['height']}", fontsize=9)
    ax.legend(fontsize=7); ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout(); fig.savefig(outdir / "shadows_error.png"); plt.close(fig)

    raw, dn = imgs["ratio"][pic_spp]
    t_ratio = next(r["time_s"] for r in res["ratio"] if r["spp"] == pic_spp)
    mc_row = min(res["mc"], key=lambda r: abs(np.log(r["time_s"] / t_ratio)))
    mc_img, _ = _mc_timed(__import__("ltsd.gpu.renderer", fromlist=["x"]).default_renderer(), scene, mc_row["spp"], 11, True)
    panels = [("LTSD, no shadows", imgs["ltsd"]), (f"ratio, {pic_spp} spp", raw), (f"ratio + denoiser, {pic_spp} spp", dn),
              (f"plain MC, {mc_row['spp']} spp (~equal time)", mc_img), (f"MC reference, {res['ref_spp']} spp", imgs["reference"])]
    fig, axes = plt.subplots(1, len(panels), figsize=(2.6 * len(panels), 2.6 * scene.height / scene.width + 0.5), dpi=150)
    for a, (label, im) in zip(axes, panels):
        a.imshow(srgb_encode(tone_map(im, scene.exposure, scene.tone)), interpolation="nearest")
        a.set_title(label, fontsize=7); a.axis("off")
    fig.tight_layout(); fig.savefig(outdir / "shadows.png"); plt.close(fig)

    lines = ["| spp (ratio) | time (s) | ratio rel. RMSE | + denoiser | plain MC at equal time (interp.) | ratio vs its limit |",
             "|---|---|---|---|---|---|"]
    for r0, r1, rl in zip(res["ratio"], res["ratio_denoised"], res["ratio_vs_limit"]):
        mc = _interp_mc_at(res["mc"], r0["time_s"])
        lines.append(f"| {r0['spp']} | {r0['time_s']:.1f} | {r0['rel_rmse']:.1%} | {r1['rel_rmse']:.1%} | "
                     f"{'—' if mc is None else f'{mc:.1%}'} | {rl['rel_rmse']:.1%} |")
    res["table_markdown"] = "\n".join(lines)
    (outdir / "shadows.json").write_text(json.dumps(res, indent=1) + "\n")
    return res["table_markdown"]


def main(argv=None):
    """python -m ltsd.reference.shadows [--width W --height H --out docs]: the issue-9 figures."""
    import argparse

    from ltsd.gpu.renderer import default_renderer
    from ltsd.scene.model import load_scene

    p = argparse.ArgumentParser(prog="python -m ltsd.reference.shadows")
    p.add_argument("scene", nargs="?", default="shafts")
    p.add_argument("--width", type=int, default=96)
    p.add_argument("--height", type=int, default=54)
    p.add_argument("--ref-spp", type=int, default=1024)
    p.add_argument("--out", default="docs")
    a = p.parse_args(argv)
    s = load_scene(a.scene).with_overrides(width=a.width, height=a.height)
    r = default_renderer()
    res, imgs = shadow_study(r, s, ref_spp=a.ref_spp, progress=lambda m: print(m, flush=True))
    print(write_figures(res, imgs, s, a.out))
    print(f"limit vs reference: {res['limit_vs_reference']['rel_rmse']:.2%}; unshadowed LTSD vs reference: "
          f"{res['ltsd_unshadowed']['rel_rmse']:.2%}; reference noise {res['ltsd_unshadowed']['reference_noise_rel_rmse']:.2%}")


if __name__ == "__main__":
    main()


def cmd_compare_shadows(args) -> int:
    """`ltsd compare SCENE --shadows ratio`: the ratio estimator (raw and denoised, --ratio-spp) and
    the unshadowed LTSD against the converged shadowed MC reference (cached like `ltsd compare`)."""
    import json
    from pathlib import Path

    from ltsd.image import atomic_write, save_image
    from ltsd.studies.reference_runs import _sized_scene, converged_reference, error_metrics, relative_error_map, save_comparison_png
    from ltsd.gpu.renderer import default_renderer

    scene = _sized_scene(args)
    r = default_renderer()
    ref, se_y, info = converged_reference(r, scene, MCSettings(shadows=True), args.spp, args.batches,
                                          use_cache=not args.no_cache, progress=True)
    spp = int(getattr(args, "ratio_spp", None) or 16)
    est = RatioEstimator(r, scene, depth=False)
    est.add(spp)
    imgs = {"ltsd_unshadowed": est.ltsd["airlight"] + est.ltsd["surface"], "ratio": est.image(),
            "ratio_denoised": est.image(denoise=True), "mc_shadowed_reference": ref}
    fig = {"scene": scene.source, "width": scene.width, "height": scene.height, "N": scene.N, "ref_spp": args.spp,
           "batches": args.batches, "ratio_spp": spp, "ratio_seconds": est.elapsed, "reference": info, "errors": {}}
    print(f"{Path(scene.source).name}: {scene.width}x{scene.height}, against shadowed MC ({args.spp} spp, {args.batches} batches)")
    print(f"{'':32s} {'rel.RMSE':>9s} {'debiased':>9s} {'mean rel':>9s} {'p99 rel':>9s} {'ref noise':>9s}")
    for k in ("ltsd_unshadowed", "ratio", "ratio_denoised"):
        e = fig["errors"][k] = error_metrics(imgs[k], ref, se_y)
        label = k if k == "ltsd_unshadowed" else f"{k} ({spp} spp)"
        print(f"{label:32s} {e['rel_rmse']:9.2%} {e['rel_rmse_debiased']:9.2%} {e['mean_rel_error']:9.2%} "
              f"{e['p99_rel_error']:9.2%} {e['reference_noise_rel_rmse']:9.2%}")
    out = Path(args.out or f"compare_{Path(scene.source).stem}_shadows")
    out.mkdir(parents=True, exist_ok=True)
    e = fig["errors"]["ratio_denoised"]
    save_comparison_png(out / "compare.png", [("LTSD, no shadows", imgs["ltsd_unshadowed"]), (f"ratio, {spp} spp", imgs["ratio"]),
                                              ("ratio + denoiser", imgs["ratio_denoised"]), ("MC shadowed", ref)],
                        relative_error_map(imgs["ratio_denoised"], ref), exposure=scene.exposure, tone=scene.tone,
                        title=f"{Path(scene.source).stem}: ratio + denoiser rel. RMSE {e['rel_rmse']:.2%} (vs shadowed MC)")
    for k, img in imgs.items():
        save_image(img, out / f"{k}.npy")
    atomic_write(out / "compare.json", lambda p: Path(p).write_text(json.dumps(fig, indent=1, default=str)))
    print(f"wrote {out}/compare.png, compare.json and the linear images (.npy)")
    return 0


class ShadowProgress:
    """The viewer's progressive channel with shadows (`ltsd view --shadows ratio`): the same
    interface as viewer_display.MCProgress (reset, step, mean, spp, batch, steps, last_ms), but each
    step adds `batch` spp to a RatioEstimator (numerator and denominator accumulate; the LTSD
    terms are rendered once per scene state) and returns the ratio-estimated shadowed image."""

    def __init__(self, target_ms: float = 120.0, max_batch: int = 64, denoise: bool = True):
        self.target_ms, self.max_batch, self.denoise = target_ms, max_batch, denoise
        self.reset()

    def reset(self):
        self.est = None
        self.spp = 0
        self.batch = 1
        self.steps = 0
        self.last_ms = 0.0
        self._img = None

    def step(self, renderer, scene) -> np.ndarray:
        t = time.perf_counter()
        self.steps += 1
        if self.est is None:
            self.est = RatioEstimator(renderer, scene, seed=1_000, depth=False)
        self.est.add(self.batch)
        self.spp = self.est.spp
        self._img = self.est.image(denoise=self.denoise)
        self.last_ms = 1000 * (time.perf_counter() - t)
        if self.last_ms < 0.5 * self.target_ms:
            self.batch = min(self.max_batch, self.batch * 2)
        elif self.last_ms > 2.0 * self.target_ms and self.batch > 1:
            self.batch //= 2
        return self._img

    def mean(self) -> np.ndarray | None:
        return self._img
