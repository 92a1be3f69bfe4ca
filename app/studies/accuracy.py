"""LTSD against the converged Monte Carlo reference: `ltsd compare`'s decomposition (unshadowed
with centroid T(A), unshadowed exact, shadowed). The accuracy table itself is measured against the
deterministic references (ltsd.studies.ground_truth)."""

from __future__ import annotations

import hashlib
import time
from pathlib import Path

from ltsd.maths.tables import PEAK_FILE, load_ltsd
from ltsd.reference.converged import converged_reference
from ltsd.reference.mc import MCSettings
from ltsd.scene import ACCURACY_DEFAULTS
from ltsd.studies.metrics import error_metrics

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


