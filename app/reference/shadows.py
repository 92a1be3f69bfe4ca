"""Volumetric shadows by ratio estimators (issue 9), after Heitz, Hill & McGuire 2018
("Combining Analytic Direct Illumination and Stochastic Shadows"), applied to the VRE:

    shadowed ≈ LTSD_air × (MC_air,shadowed / MC_air,unshadowed)
             + LTSD_surf × (MC_surf,shadowed / MC_surf,unshadowed)

per pixel and channel. The analytic (unshadowed) LTSD terms come from the LTSD pass in mode
"airlight" / "surface"; the four MC estimates from glsl/mc_main.frag in the same modes, with and
without shadow rays (u_shadows). Shadow rays consume no random numbers, so two MC renders with
the same seeds take exactly the same samples: the numerator is the denominator with the occluded
samples zeroed. Where nothing is occluded the ratio is exactly 1 and the result is the unshadowed
LTSD image (tests/reference/test_ratio_shadows.py); noise appears only where there are shadows. Where the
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

from ltsd.image import LUMA
from ltsd.reference.mc import MCSettings, render_mc_timed
from ltsd.maths.camera import camera_ray
from ltsd.maths import raycast as rc

TERMS = ("airlight", "surface")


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
    y = np.asarray(img, np.float64) @ LUMA.astype(np.float32).astype(np.float64)  # (float32 weights, as always)
    return np.log(np.maximum(y, 0.0) + 1e-3 * max(float(y.mean()), 1e-12))


class RatioEstimator:
    """Progressive ratio estimator of the shadowed image (see the module docstring)."""

    def __init__(self, renderer, scene, *, seed: int = 0, settings: MCSettings | None = None, depth: bool = False):
        self.r, self.scene, self.seed = renderer, scene, int(seed)
        base = settings or MCSettings()
        from dataclasses import replace

        self.settings = {s: replace(base, shadows=s) for s in (False, True)}
        # the terms render.mode draws (issue 22: --mode airlight returned the full image)
        self.terms = tuple(m for m in TERMS if scene.mode in ("full", m))
        t0 = time.perf_counter()
        self.ltsd = {m: renderer.render(scene.with_overrides(mode=m)) for m in self.terms}
        self.time_ltsd = time.perf_counter() - t0
        self.time_mc = 0.0
        self.num = {m: np.zeros((scene.height, scene.width, 3)) for m in self.terms}
        self.den = {m: np.zeros((scene.height, scene.width, 3)) for m in self.terms}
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
        for m in self.terms:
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
        for m in self.terms:
            num, den = self.num[m], self.den[m]
            if denoise:
                num, den = joint_bilateral([num, den], self.guides(m), **filter_kw)
            out[m] = safe_ratio(num, den)
        return out

    def image(self, denoise: bool = False, **filter_kw) -> np.ndarray:
        """(H, W, 3) float32: LTSD_air × ratio_air + LTSD_surface × ratio_surface (the terms
        render.mode draws)."""
        if self.spp == 0:
            raise ValueError("no samples accumulated: call add(spp) first")
        q = self.ratios(denoise, **filter_kw)
        return sum(self.ltsd[m] * q[m] for m in self.terms).astype(np.float32)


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
