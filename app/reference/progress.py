"""Progressive Monte Carlo for the viewer's second display: each `step` adds one batch of
samples per pixel, with the batch size adapted so that a step takes about `target_ms` (doubled
while a step takes under half of it, halved over twice). Two channels share that logic:

- MCProgress: the running mean of `render_mc(renderer, scene, spp=b, seed=k)` over batches with
  independent seeds (what `ltsd render --method mc --spp S` renders, S the accumulated spp);
- ShadowProgress (`ltsd view --shadows ratio`): a RatioEstimator (ltsd.reference.shadows) whose
  numerator and denominator accumulate, shown as the ratio-estimated shadowed image.
"""

from __future__ import annotations

import time

import numpy as np

from ltsd.reference.shadows import RatioEstimator


class Progressive:
    """reset / step / mean, spp, batch, steps, last_ms; subclasses add `_add(renderer, scene, b)`."""

    def __init__(self, target_ms: float, max_batch: int):
        self.target_ms, self.max_batch = target_ms, max_batch
        self.reset()

    def reset(self):
        self.spp = 0
        self.batch = 1
        self.steps = 0
        self.last_ms = 0.0

    def step(self, renderer, scene) -> np.ndarray:
        t = time.perf_counter()
        self.steps += 1
        self._add(renderer, scene, self.batch)
        self.spp += self.batch
        self.last_ms = 1000 * (time.perf_counter() - t)
        if self.last_ms < 0.5 * self.target_ms:
            self.batch = min(self.max_batch, self.batch * 2)
        elif self.last_ms > 2.0 * self.target_ms and self.batch > 1:
            self.batch //= 2
        return self.mean()


class MCProgress(Progressive):
    """The spp-weighted running mean of independent MC batches."""

    def __init__(self, render_mc, target_ms: float = 120.0, max_batch: int = 256):
        self.render_mc = render_mc
        super().__init__(target_ms, max_batch)

    def reset(self):
        super().reset()
        self.sum = None

    def _add(self, renderer, scene, b):
        s = self.render_mc(renderer, scene, spp=b, seed=1_000 + self.steps).astype(np.float64) * b
        self.sum = s if self.sum is None else self.sum + s

    def mean(self) -> np.ndarray | None:
        return None if self.sum is None else (self.sum / self.spp).astype(np.float32)


class ShadowProgress(Progressive):
    """The ratio estimator's shadowed image; its LTSD terms are rendered once per scene state."""

    def __init__(self, target_ms: float = 120.0, max_batch: int = 64, denoise: bool = True):
        self.denoise = denoise
        super().__init__(target_ms, max_batch)

    def reset(self):
        super().reset()
        self.est, self._img = None, None

    def _add(self, renderer, scene, b):
        if self.est is None:
            self.est = RatioEstimator(renderer, scene, seed=1_000, depth=False)
        self.est.add(b)
        self._img = self.est.image(denoise=self.denoise)

    def mean(self) -> np.ndarray | None:
        return self._img
