"""LTSD against the converged Monte Carlo reference: `ltsd compare`'s decomposition (unshadowed
with centroid T(A), unshadowed exact, shadowed). The accuracy table itself is measured against the
deterministic references (ltsd.studies.reference_accuracy)."""

from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path

from ltsd.image import atomic_write, save_image
from ltsd.maths.tables import PEAK_FILE, load_ltsd
from ltsd.reference.converged import converged_reference
from ltsd.reference.mc import MCSettings
from ltsd.scene import ACCURACY_DEFAULTS
from ltsd.reference.shadows import RatioEstimator
from ltsd.studies.metrics import error_metrics, relative_error_map, save_comparison_png

COMPARE_SIZE = (160, 90)


DECOMPOSITION = [
    ("phase_fit_and_quadrature", "unshadowed MC with centroid T(A)", dict(shadows=False, centroid_transmittance=True)),
    ("plus_centroid_transmittance", "unshadowed MC, exact transmittance", dict(shadows=False, centroid_transmittance=False)),
    ("plus_missing_shadows", "shadowed MC, exact transmittance", dict(shadows=True, centroid_transmittance=False)),
]


def compare_scene(renderer, scene, *, spp: int = 1024, batches: int = 8, use_cache: bool = True,
                  decomposition: bool = True, progress: bool = False) -> dict:
    """LTSD (scene.N) against the MC references; returns figures and images."""
    t = time.perf_counter()
    ltsd_img = renderer.render(scene)
    t_ltsd = time.perf_counter() - t
    rows = DECOMPOSITION if decomposition else DECOMPOSITION[1:2]
    out = {"scene": scene.source, "width": scene.width, "height": scene.height, "N": scene.N, "g": scene.g,
           "nodes": scene.nodes, "light_T": scene.light_T, "peak": scene.peak, "spp": spp, "batches": batches, "ltsd_seconds": t_ltsd, "errors": {}, "references": {}}
    images = {"ltsd": ltsd_img}
    for key, label, kw in rows:
        ref, se_y, info = converged_reference(renderer, scene, MCSettings(**kw), spp, batches, use_cache=use_cache,
                                              progress=progress)
        out["errors"][key] = {"against": label, **error_metrics(ltsd_img, ref, se_y)}
        out["references"][key] = info
        images[key] = ref
    return {"figures": out, "images": images}


def table_meta() -> dict:
    """What the figures were measured with: the LTSD table file and its hash, the commit, the
    accuracy defaults and the peak table."""
    t = load_ltsd("affine")
    raw = t.path.read_bytes() if t.path else b""
    import subprocess

    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=10,
                              cwd=Path(__file__).resolve().parent).stdout.strip() or None
    except OSError:
        head = None
    return {"ltsd_table": str(t.path.name if t.path else None), "ltsd_table_sha256": hashlib.sha256(raw).hexdigest()[:16],
            "git_head": head,
            "accuracy_defaults": dict(ACCURACY_DEFAULTS), "peak_table": PEAK_FILE}


def compare_shadows(renderer, scene, *, spp: int, batches: int, ratio_spp: int = 16, use_cache: bool = True):
    """(figures, images): the ratio estimator with `ratio_spp` (raw and denoised) and the unshadowed
    LTSD against the converged shadowed MC reference (`ltsd compare --shadows ratio`)."""
    ref, se_y, info = converged_reference(renderer, scene, MCSettings(shadows=True), spp, batches,
                                          use_cache=use_cache, progress=True)
    est = RatioEstimator(renderer, scene, depth=False)
    est.add(ratio_spp)
    imgs = {"ltsd_unshadowed": est.ltsd["airlight"] + est.ltsd["surface"], "ratio": est.image(),
            "ratio_denoised": est.image(denoise=True), "mc_shadowed_reference": ref}
    fig = {"scene": scene.source, "width": scene.width, "height": scene.height, "N": scene.N, "ref_spp": spp,
           "batches": batches, "ratio_spp": ratio_spp, "ratio_seconds": est.elapsed, "reference": info,
           "errors": {k: error_metrics(imgs[k], ref, se_y) for k in ("ltsd_unshadowed", "ratio", "ratio_denoised")}}
    return fig, imgs


def write_shadow_comparison(out: Path, scene, fig: dict, imgs: dict) -> None:
    """compare.png (the three images and the MC reference, with the denoised ratio's error map),
    compare.json and the linear images (.npy) in `out`."""
    out.mkdir(parents=True, exist_ok=True)
    ref, e, spp = imgs["mc_shadowed_reference"], fig["errors"]["ratio_denoised"], fig["ratio_spp"]
    save_comparison_png(out / "compare.png", [("LTSD, no shadows", imgs["ltsd_unshadowed"]), (f"ratio, {spp} spp", imgs["ratio"]),
                                              ("ratio + denoiser", imgs["ratio_denoised"]), ("MC shadowed", ref)],
                        relative_error_map(imgs["ratio_denoised"], ref), exposure=scene.exposure, tone=scene.tone,
                        title=f"{Path(scene.source).stem}: ratio + denoiser rel. RMSE {e['rel_rmse']:.2%} (vs shadowed MC)")
    for k, img in imgs.items():
        save_image(img, out / f"{k}.npy")
    atomic_write(out / "compare.json", lambda p: Path(p).write_text(json.dumps(fig, indent=1, default=str)))
