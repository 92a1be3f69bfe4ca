"""LTSD against the converged Monte Carlo reference: `ltsd compare`'s decomposition and the
accuracy table of every shipped scene (`ltsd accuracy`), with the pinned figures
tests/test_mc_accuracy.py checks (docs/accuracy.json, docs/accuracy_refs/)."""

from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path

import numpy as np

from ltsd.errors import UserError
from ltsd.reference.converged import converged_reference, mc_raw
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
    from ltsd.reference.mc import MCSettings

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


def _table_meta() -> dict:
    from ltsd.maths.tables import PEAK_FILE, load_ltsd
    from ltsd.scene import ACCURACY_DEFAULTS

    t = load_ltsd("affine")
    raw = t.path.read_bytes() if t.path else b""
    import subprocess

    from ltsd.gpu.shaders import read_glsl

    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=10,
                              cwd=Path(__file__).resolve().parent).stdout.strip() or None
    except OSError:
        head = None
    return {"ltsd_table": str(t.path.name if t.path else None), "ltsd_table_sha256": hashlib.sha256(raw).hexdigest()[:16],
            "ltsd_table_placeholder": bool(t.meta.get("placeholder", False)),
            "surface_ltc": '#include "ltc.glsl"' in read_glsl("surface.glsl"), "git_head": head,
            "accuracy_defaults": dict(ACCURACY_DEFAULTS), "peak_table": PEAK_FILE}


PIN = dict(width=96, height=54, spp=256, batches=8)     # the committed references tests/test_mc_accuracy.py uses


TABLE = dict(width=128, height=72, spp=512, batches=8)   # the README table


def shipped_scenes() -> list[str]:
    from ltsd.scene import scenes_dir

    return sorted(p.stem for p in scenes_dir().glob("*.toml"))


def measure_accuracy(renderer, name: str, width: int, height: int, spp: int, batches: int,
                     decomposition: bool, use_cache=True, keep_reference=False) -> dict:
    from ltsd.reference.mc import MCSettings
    from ltsd.scene import load_scene

    scene = load_scene(name).with_overrides(width=width, height=height, N=32)
    res = compare_scene(renderer, scene, spp=spp, batches=batches, use_cache=use_cache, decomposition=decomposition)
    f = res["figures"]
    out = {k: f[k] for k in ("width", "height", "N", "g", "spp", "batches")} | {"errors": f["errors"]}
    if keep_reference:  # the reference image itself (mean, luminance s.e.) for the pinned test
        ref, se_y, _ = converged_reference(renderer, scene, MCSettings(), spp, batches, use_cache=use_cache)
        out["_reference"] = (ref, se_y, scene_hash(scene))
    return out


def scene_hash(scene) -> str:
    """Hash of what a reference image depends on in the scene: its TOML content and size."""
    doc = {"scene": mc_raw(scene), "width": scene.width, "height": scene.height, "mode": scene.mode}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()[:24]


def pinned_reference_path(json_path, name) -> Path:
    return Path(json_path).with_name(Path(json_path).stem + "_refs") / f"{name}.npz"


def pinned_figures(renderer, name: str, doc: dict, json_path, **options) -> dict:
    """LTSD (N = 32) at the pin size against the committed MC reference of `name`; options:
    scene overrides that the reference does not depend on (the accuracy switches render.nodes,
    .light_T, .peak)."""
    from ltsd.scene import load_scene

    pin = doc["pin"]
    scene = load_scene(name).with_overrides(width=pin["width"], height=pin["height"], N=32, **options)
    with np.load(pinned_reference_path(json_path, name)) as z:
        ref, se_y, h = z["mean"], z["se_y"], str(z["scene_hash"])
    if h != scene_hash(scene):
        raise UserError(f"{name}: the committed reference was rendered for another version of the scene; "
                        "regenerate with `ltsd accuracy --write docs/accuracy.json`")
    return error_metrics(renderer.render(scene), ref, se_y)


def accuracy_markdown(doc) -> str:
    lines = ["| scene | g | rel. RMSE | (debiased) | mean rel. err. | 99th pct. rel. err. | vs T(A) MC: rel. RMSE | vs shadowed MC: rel. RMSE |",
             "|---|---|---|---|---|---|---|---|"]
    for name, entry in doc["scenes"].items():
        t = entry.get("table", entry["pin"])
        e = t["errors"]
        m = e["plus_centroid_transmittance"]
        a = e.get("phase_fit_and_quadrature", {}).get("rel_rmse")
        s = e.get("plus_missing_shadows", {}).get("rel_rmse")
        fmt = lambda v: "—" if v is None else f"{v:.1%}"  # noqa: E731
        lines.append(f"| {name} | {t['g']:g} | {m['rel_rmse']:.1%} | {m['rel_rmse_debiased']:.1%} | {m['mean_rel_error']:.1%} | "
                     f"{m['p99_rel_error']:.1%} | {fmt(a)} | {fmt(s)} |")
    return "\n".join(lines)
