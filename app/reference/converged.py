"""Converged Monte Carlo references, cached on disk (LTSD_CACHE or ~/.cache/ltsd/references),
keyed by a hash of the scene's content, the size, the estimator settings, spp, seed and the MC
shader source; independent batches give each pixel's standard error."""

from __future__ import annotations

import hashlib
import json
import os
import time
from pathlib import Path

import numpy as np

from ltsd.image import LUMA  # noqa: F401  (re-exported: the studies read it from here)
from ltsd.gpu.shaders import compose, read_glsl
from ltsd.image import atomic_write
from ltsd.reference.mc import render_mc_batches

REF_SEED = 1_000  # references use seeds far from the ones the baselines use


def cache_dir() -> Path:
    return Path(os.environ.get("LTSD_CACHE") or Path.home() / ".cache" / "ltsd" / "references")


def shader_digest() -> str:
    return hashlib.sha256(compose(read_glsl("mc_main.frag"), main_name="mc_main.frag").text.encode()).hexdigest()[:16]


LTSD_ONLY_KEYS = ("nodes", "light_T", "peak")  # render.* accuracy switches of the LTSD pass (issue 10)


def mc_raw(scene) -> dict:
    """The scene's TOML data without the LTSD-only accuracy switches, which the Monte Carlo
    reference ignores: `ltsd compare --light-T ...` reuses the cached reference (and the keys
    of scenes without those switches are unchanged)."""
    r = scene.raw.get("render")
    if not isinstance(r, dict) or not any(k in r for k in LTSD_ONLY_KEYS):
        return scene.raw
    return {**scene.raw, "render": {k: v for k, v in r.items() if k not in LTSD_ONLY_KEYS}}


def reference_key(scene, settings, spp: int, batches: int, seed: int) -> str:
    doc = {"scene": mc_raw(scene), "width": scene.width, "height": scene.height, "mode": scene.mode,
           "settings": settings.key(), "spp": spp, "batches": batches, "seed": seed, "shader": shader_digest()}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()[:24]


def converged_reference(renderer, scene, settings, spp: int = 1024, batches: int = 8, seed: int = REF_SEED,
                        use_cache: bool = True, progress: bool = False):
    """(mean image, per-pixel luminance standard error, info) of the MC estimate, from the cache
    when an identical one was rendered before."""
    key = reference_key(scene, settings, spp, batches, seed)
    path = cache_dir() / f"{key}.npz"
    if use_cache and path.is_file():
        with np.load(path) as z:
            return z["mean"], z["se_y"], {"cached": True, "path": str(path), "seconds": float(z["seconds"])}
    t = time.perf_counter()
    mean, _, B = render_mc_batches(renderer, scene, spp, batches=batches, seed=seed, settings=settings, progress=progress)
    secs = time.perf_counter() - t
    Y = B @ LUMA
    se_y = (Y.std(axis=0, ddof=1) / np.sqrt(batches)).astype(np.float32)
    if use_cache:
        atomic_write(path, lambda p: np.savez_compressed(open(p, "wb"), mean=mean, se_y=se_y, seconds=secs))
    return mean, se_y, {"cached": False, "path": str(path) if use_cache else None, "seconds": secs}
