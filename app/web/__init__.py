"""`ltsd web`: the LTSD pass as a self-contained static WebGL2 page.

The page (page/index.html, page/ltsd.js: a plain ES module, nothing fetched from outside) runs
the same GLSL files as the Python renderer, composed for GLSL ES 3.00 by the same include
preprocessor (only the prelude differs); the tables travel as float32 .bin files and the scene
as JSON, holding the std140 SceneBlock packed by ltsd.scene.pack and the compile-time constants of
Renderer.ltsd_defines that the page does not change itself.
"""

from __future__ import annotations

import json
import shutil
from importlib import resources
from pathlib import Path

import numpy as np

from ltsd.gpu.defines import pass_defines
from ltsd.gpu.shaders import compose, read_glsl
from ltsd.maths.tables import load_ltc, load_ltsd, load_peak
from ltsd.scene import (
    LIGHT_TRANSMITTANCE, MAX_LIGHT_VERTS, MAX_LIGHTS, MAX_OBJECTS, NODES, PEAK_LOBES, TONE_CURVES, Scene,
    SceneError
)
from ltsd.scene.checks import check_analytic_shadows
from ltsd.scene.pack import LAYOUT, pack_scene_block

SHADERS = ("ltsd_main.frag", "fullscreen.vert", "viewer_blit.frag")
# defines the page computes itself from its state (ltsd.js: defines)
PAGE_DEFINES = ("LTSD_NODES", "LTSD_LIGHT_T", "LTSD_PEAK", "LTSD_LOBE2", "MEDIUM_GREY", "SHADOWS")


def es_shader(name: str, defines: dict | None = None) -> str:
    """`name` composed for GLSL ES 3.00 (WebGL2)."""
    return compose(read_glsl(name), defines=defines, prelude="es300", main_name=name).text


def table_arrays(form: str) -> dict:
    """{sampler name: (float32 array (height, width, channels), uniforms)} of every table the
    LTSD pass samples, exactly as the renderer uploads them."""
    t, pk, ltc = load_ltsd(form), load_peak(), load_ltc()
    out = {"u_ltsd_table": t.texture_data(), "u_ltsd_peak": pk.texture_data()}
    out.update(ltc.texture_arrays())
    return out


def table_uniforms(form: str) -> dict:
    pk = load_peak()
    return {**load_ltsd(form).uniforms(), **load_ltc().uniforms(), "u_ltsd_peak_grid": (float(pk.g[0]), float(pk.g[-1]))}


def scene_json(scene: Scene) -> dict:
    pk = load_peak()
    offsets, at = {}, 0
    for name, count in LAYOUT:
        offsets[name] = [at, count]
        at += count
    fixed = {"MAX_LIGHTS": MAX_LIGHTS, "MAX_OBJECTS": MAX_OBJECTS,
             **{k: v for k, v in pass_defines(scene, pk).items() if k not in PAGE_DEFINES}}
    try:  # the page's shadows toggle: the most occluders a light has, if analytic shadows can run here
        fixed["SHADOW_CANDIDATES"] = check_analytic_shadows(scene)
        shadows_ok = True
    except SceneError:
        shadows_ok = False
    cam = scene.camera
    return {
        "title": scene.raw.get("title", ""), "source": scene.source,
        "width": scene.width, "height": scene.height, "N": scene.N, "g": scene.g, "form": scene.form,
        "nodes": scene.nodes, "light_T": scene.light_T, "peak": scene.peak,
        "shadows": shadows_ok and scene.shadows == "analytic", "shadows_available": shadows_ok,
        "exposure": scene.exposure, "tone": TONE_CURVES.index(scene.tone),
        "choices": {"nodes": list(NODES), "light_T": list(LIGHT_TRANSMITTANCE), "peak": list(PEAK_LOBES),
                    "tone": list(TONE_CURVES)},
        "camera": {"position": cam.position.tolist(), "look_at": cam.look_at.tolist(), "up": cam.up.tolist(), "fov": cam.fov},
        "medium": {"sigma_s": scene.medium.sigma_s.tolist(), "sigma_a": scene.medium.sigma_a.tolist(),
                   "bounded": scene.medium.bounded},
        "lights": [{"vertices": L.vertices.tolist(), "radiance": L.radiance.tolist(), "two_sided": L.two_sided}
                   for L in scene.lights],
        "max_light_verts": MAX_LIGHT_VERTS,
        "block": np.frombuffer(pack_scene_block(scene), np.float32).tolist(),
        "layout": offsets,
        "defines_fixed": fixed,
        "peak_table": {"g": pk.g.tolist(), "c": pk.lobe2[:, :, 1].tolist()},
        "uniforms": {k: list(v) for k, v in table_uniforms(scene.form).items()},
    }


def write_site(scene: Scene, out: Path) -> Path:
    """Write the page for `scene` into the folder `out` (created; files in it are replaced)."""
    out = Path(out)
    (out / "shaders").mkdir(parents=True, exist_ok=True)
    (out / "tables").mkdir(exist_ok=True)
    page = resources.files("ltsd.web") / "page"
    for name in ("index.html", "ltsd.js"):
        with resources.as_file(page / name) as src:
            shutil.copyfile(src, out / name)
    for name in SHADERS:
        (out / "shaders" / name).write_text(es_shader(name), encoding="utf-8")
    data = scene_json(scene)
    data["tables"] = {}
    for name, arr in table_arrays(scene.form).items():
        file = f"{name.removeprefix('u_')}.bin"
        (out / "tables" / file).write_bytes(np.ascontiguousarray(arr, np.float32).tobytes())
        data["tables"][name] = {"file": file, "width": arr.shape[1], "height": arr.shape[0], "channels": arr.shape[2]}
    (out / "scene.json").write_text(json.dumps(data), encoding="utf-8")
    return out


def serve(folder: Path, port: int = 8000) -> None:
    """Serve `folder` on 127.0.0.1 (the standard library's http.server) until interrupted."""
    import functools
    import http.server

    handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=str(folder))
    with http.server.ThreadingHTTPServer(("127.0.0.1", port), handler) as httpd:
        print(f"serving {folder} at http://127.0.0.1:{httpd.server_address[1]}/ (Ctrl+C stops)", flush=True)
        try:
            httpd.serve_forever()
        except KeyboardInterrupt:
            pass
