"""The Monte Carlo reference (SPEC §6): ground truth for the error measurements and the
equal-time baseline. One fullscreen pass (glsl/mc_main.frag) in the same shader infrastructure
as the LTSD pass, accumulated progressively into an RGBA32F target by additive blending, each
pass with its own seed.

    img = render_mc(renderer, scene, spp=1024)                    # unshadowed, exact T
    img = render_mc(renderer, scene, spp=1024, shadows=True)      # + shadow rays
    img = render_mc(renderer, scene, spp=1024, centroid_transmittance=True)  # Algorithm 1's T(A)
    mean, stderr, batches = render_mc_batches(renderer, scene, spp=4096, batches=16)

Estimator details (techniques, measures, MIS) are documented at the top of mc_main.frag and in
docs/mc.md. Images are (H, W, 3) float32 linear radiance, rows top to bottom (SPEC §2).
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import numpy as np

from ltsd.gpu.renderer import RenderError
from ltsd.scene import MODES, Scene

TECHNIQUES = {"equiangular": 1, "transmittance": 2, "direction": 4}
DIR_SAMPLERS = {"none": 0, "hg": 1, "ltsd": 2}
LIGHT_STRATEGIES = {"area": 0, "solid_angle": 1}
SURFACE_TECHNIQUES = {"light": 1, "brdf": 2}
DEFAULT_SPP = 256
PASS_SAMPLES = 8 * 640 * 360  # pixel-samples per draw call (keeps each draw short)
# Samples per pixel in one draw, at most. Measured on Mesa llvmpipe: a single draw whose shader
# loops over more than ~512 samples silently delivers only ~512 of them (the sample-count
# channel shows it), so passes stay far below that; Accumulator.mean checks the count.
MAX_PASS_SPP = 32


@dataclass(frozen=True)
class MCSettings:
    shadows: bool = False
    centroid_transmittance: bool = False
    light_sampling: str = "area"                 # "area" | "solid_angle"
    techniques: tuple = ("equiangular", "transmittance", "direction")
    dir_sampler: str = "hg"                      # "hg" | "ltsd" (technique "direction")
    surface_techniques: tuple = ("light", "brdf")
    pixel_filter: str = "center"                 # "center" (as LTSD) | "box" (pixel-area average)
    diffuse_only: bool = False                   # surfaces albedo/pi only (cross-checks with Mitsuba)

    def __post_init__(self):
        if self.light_sampling not in LIGHT_STRATEGIES:
            raise ValueError(f"light_sampling must be one of {tuple(LIGHT_STRATEGIES)}, got {self.light_sampling!r}")
        if self.dir_sampler not in DIR_SAMPLERS:
            raise ValueError(f"dir_sampler must be one of {tuple(DIR_SAMPLERS)}, got {self.dir_sampler!r}")
        bad = [t for t in self.techniques if t not in TECHNIQUES] + [t for t in self.surface_techniques if t not in SURFACE_TECHNIQUES]
        if bad or not self.techniques or not self.surface_techniques:
            raise ValueError(f"unknown or empty techniques: {bad or 'empty'}; air-light {tuple(TECHNIQUES)}, surface {tuple(SURFACE_TECHNIQUES)}")
        if self.pixel_filter not in ("center", "box"):
            raise ValueError(f"pixel_filter must be 'center' or 'box', got {self.pixel_filter!r}")

    def uniforms(self, scene: Scene) -> dict:
        return {
            "u_mode": MODES.index(scene.mode),
            "u_g": float(scene.g),
            "u_shadows": int(self.shadows),
            "u_centroid_T": int(self.centroid_transmittance),
            "u_light_strategy": LIGHT_STRATEGIES[self.light_sampling],
            "u_techniques": sum(TECHNIQUES[t] for t in set(self.techniques)),
            "u_dir_sampler": DIR_SAMPLERS[self.dir_sampler],
            "u_surf_techniques": sum(SURFACE_TECHNIQUES[t] for t in set(self.surface_techniques)),
            "u_jitter": int(self.pixel_filter == "box"),
            "u_diffuse_only": int(self.diffuse_only),
        }

    def key(self) -> dict:
        d = asdict(self)
        d["techniques"] = sorted(self.techniques)
        d["surface_techniques"] = sorted(self.surface_techniques)
        return d


def _settings(settings=None, **kw) -> MCSettings:
    if settings is not None and kw:
        raise TypeError("give either settings=MCSettings(...) or keyword options, not both")
    if settings is not None:
        return settings
    kw = {k: (tuple(v) if k in ("techniques", "surface_techniques") else v) for k, v in kw.items()}
    return MCSettings(**kw)


class Accumulator:
    """A float accumulation target for one image size: passes add (radiance sum, count)."""

    def __init__(self, renderer, width: int, height: int):
        self.r, self.w, self.h = renderer, width, height
        self.tex = renderer.ctx.texture((width, height), 4, dtype="f4")
        self.fbo = renderer.ctx.framebuffer(color_attachments=[self.tex])
        self.spp = 0
        self.clear()

    def clear(self):
        self.r.ctx.scissor = None
        self.fbo.clear(0.0, 0.0, 0.0, 0.0)
        self.spp = 0

    def add(self, prog, scene: Scene, uniforms: dict, spp: int, seed: int):
        import moderngl

        ctx = self.r.ctx
        ctx.enable(moderngl.BLEND)
        ctx.blend_equation = moderngl.FUNC_ADD
        ctx.blend_func = moderngl.ONE, moderngl.ONE
        try:
            self.r.draw(prog, scene, self.w, self.h, {**uniforms, "u_spp": int(spp), "u_seed": int(seed)}, fbo=self.fbo)
        finally:
            ctx.disable(moderngl.BLEND)
        self.spp += spp

    def mean(self) -> np.ndarray:
        if self.spp == 0:
            raise ValueError("no samples accumulated")
        count = np.frombuffer(self.fbo.read(components=4, dtype="f4"), np.float32)[3::4]
        if not np.all(count == self.spp):
            raise RenderError(f"Monte Carlo accumulation lost samples: counts {count.min():g}..{count.max():g}, "
                              f"expected {self.spp} per pixel")
        return self.r.read(self.fbo, self.w, self.h) / np.float32(self.spp)

    def release(self):
        self.fbo.release()
        self.tex.release()


def pass_seed(seed: int, batch: int, index: int) -> int:
    """A distinct 31-bit seed per (image seed, batch, pass); the shader hashes it."""
    return (int(seed) * 1_000_003 + int(batch) * 65_537 + int(index) * 7 + 1) % (2 ** 31 - 1)


def _passes(spp: int, width: int, height: int) -> list[int]:
    per = max(1, min(spp, MAX_PASS_SPP, PASS_SAMPLES // max(1, width * height)))
    out = [per] * (spp // per)
    if spp % per:
        out.append(spp % per)
    return out


def render_mc(renderer, scene: Scene, spp: int | None = None, shadows: bool = False,
              centroid_transmittance: bool = False, seed: int = 0, *, settings: MCSettings | None = None,
              progress: bool = False, time_budget: float | None = None, **options) -> np.ndarray:
    """(H, W, 3) float32: the Monte Carlo estimate of `scene` with `spp` samples per pixel.

    shadows: trace shadow rays (False = the unshadowed quantity LTSD approximates);
    centroid_transmittance: use T(A) = T(x, light centroid) as Algorithm 1 does, instead of the
    exact per-sample T(x, y); seed: independent images for distinct seeds. Other options are
    MCSettings fields (light_sampling, techniques, dir_sampler, surface_techniques, pixel_filter).
    time_budget (seconds): stop after the pass that exceeds it (spp then counts what was done;
    see render_mc_timed)."""
    img, _ = render_mc_timed(renderer, scene, spp, seed=seed, progress=progress, time_budget=time_budget,
                             settings=settings or _settings(shadows=shadows, centroid_transmittance=centroid_transmittance, **options))
    return img


def render_mc_timed(renderer, scene: Scene, spp: int | None = None, *, seed: int = 0, settings: MCSettings | None = None,
                    progress: bool = False, time_budget: float | None = None, batch: int = 0):
    """(image, spp actually taken). With time_budget (seconds), as many samples as fit (at most spp)."""
    s = settings or MCSettings()
    spp = DEFAULT_SPP if spp is None else int(spp)
    if spp < 1:
        raise ValueError(f"spp must be >= 1, got {spp}")
    w, h = scene.width, scene.height
    prog = renderer.program("mc_main.frag")
    uni = s.uniforms(scene)
    acc = _accumulator(renderer, w, h)
    if time_budget is not None:
        return _render_for(renderer, acc, prog, scene, uni, spp, seed, batch, time_budget)
    passes = _passes(spp, w, h)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=spp, unit="spp", desc="Monte Carlo", leave=False)
    for i, n in enumerate(passes):
        acc.add(prog, scene, uni, n, pass_seed(seed, batch, i))
        if bar is not None:
            renderer.ctx.finish()
            bar.update(n)
    if bar is not None:
        bar.close()
    return acc.mean(), acc.spp


def _render_for(renderer, acc, prog, scene, uni, spp_max, seed, batch, budget):
    """As many samples as fit in `budget` seconds (equal-time comparisons): a 1-spp pass measures
    the cost of a sample, then passes sized to fill the remaining time (at most MAX_PASS_SPP
    each); stops when the next sample would end more than half a sample's time late."""
    ctx = renderer.ctx
    t0 = time.perf_counter()
    n, i = 1, 0
    while acc.spp < spp_max:
        acc.add(prog, scene, uni, n, pass_seed(seed, batch, i))
        ctx.finish()
        i += 1
        elapsed = time.perf_counter() - t0
        per = elapsed / acc.spp
        left = budget - elapsed
        if left < 0.5 * per:
            break
        n = int(max(1, min(MAX_PASS_SPP, spp_max - acc.spp, round(left / per))))
    return acc.mean(), acc.spp


def _accumulator(renderer, width: int, height: int) -> Accumulator:
    """The renderer's accumulation target for this size, cleared (one kept per renderer: the
    previous one is released only after the new one is bound — releasing a bound framebuffer
    is a GL error)."""
    cache = renderer.__dict__.setdefault("_mc_accumulators", {})
    if (width, height) not in cache:
        acc = Accumulator(renderer, width, height)
        acc.fbo.use()
        for old in cache.values():
            old.release()
        cache.clear()
        cache[(width, height)] = acc
    acc = cache[(width, height)]
    acc.clear()
    return acc


def render_mc_batches(renderer, scene: Scene, spp: int, batches: int = 16, seed: int = 0, *,
                      settings: MCSettings | None = None, progress: bool = False, **options):
    """(mean, standard error, batch images): `batches` independent estimates of spp/batches each.

    The standard error of the mean is std(batch means, ddof=1) / sqrt(batches), per pixel and
    channel."""
    s = settings or _settings(**options)
    if batches < 2 or spp % batches:
        raise ValueError(f"need batches >= 2 dividing spp (got spp={spp}, batches={batches})")
    per = spp // batches
    imgs = []
    it = range(batches)
    if progress:
        from tqdm import tqdm

        it = tqdm(it, desc="MC batches", leave=False)
    for b in it:
        img, _ = render_mc_timed(renderer, scene, per, seed=seed, settings=s, batch=b + 1)
        imgs.append(img)
    B = np.stack(imgs).astype(np.float64)
    mean = B.mean(axis=0)
    se = B.std(axis=0, ddof=1) / np.sqrt(batches)
    return mean.astype(np.float32), se.astype(np.float32), B
