"""`ltsd export-tables`: every lookup table for an engine, and the in-scatter as one GLSL file.

Writes into DIR:
  <table>.bin        float32, row-major (height, width, channels): exactly the texel data the
                     renderer uploads (LTSDTable / PeakTable .texture_data, LTCTable.texture_arrays)
  <table>.exr        the same as an RGBA32F image (with the exr extra; unused channels 0)
  manifest.json      per table: file, shape, sampler name, grid, parameterisation, channel meaning,
                     interpolation rule
  ltsd_tables.glsl   the grids and sizes as GLSL constants
  ltsd_inscatter.glsl  ltsd_table.glsl + ltsd_peak.glsl with every include resolved (the same
                     preprocessor as the renderer), no #version and no #line: paste it into a shader
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ltsd.gpu.shaders import compose
from ltsd.image import _write_exr
from ltsd.maths.tables import load_ltc, load_ltsd, load_peak

LTSD_INTERP = ("texel-centre linear in g along the width, from two texelFetch reads: u = clamp((g - g0) / (g1 - g0), 0, 1) "
               "* (width - 1), i0 = min(floor(u), width - 2), value = mix(texel[i0], texel[i0 + 1], u - i0) "
               "(ltsd_table.glsl: table_row)")
LTC_INTERP = ("bilinear at texel centres from four texelFetch reads: u = clamp((roughness - r0) / (r1 - r0), 0, 1) * (width - 1), "
              "w = clamp((sqrt(1 - cos_theta_v) - s0) / (s1 - s0), 0, 1) * (height - 1) (ltc.glsl: ltc_fetch)")

INSCATTER_MAIN = """// ltsd_inscatter.glsl — the LTSD in-scatter integral of a polygonal light, standalone: written by
// `ltsd export-tables` from the project's GLSL files (every include resolved). Paste after your
// #version line (GLSL 4.30 or ES 3.00 with highp float).
//
// Inputs (SPEC §2): P_world[POLY_MAX] = the light's vertices relative to the medium point, world
// orientation, counter-clockwise seen from the emitting side, n = their count (POLY_MAX - 1 at most;
// define POLY_MAX before this file for other sizes); wo = unit direction from the point toward the
// camera; g = Henyey-Greenstein anisotropy (clamped to the table's grid).
// Tables (manifest.json beside this file): sampler2D u_ltsd_table (ltsd_hg_affine.bin, width n_g,
// height 2) with vec2 u_ltsd_grid = (g at texel 0, at texel n_g - 1); for the two-lobe peak form
// sampler2D u_ltsd_peak (ltsd_hg_peak2.bin, height 4) with vec2 u_ltsd_peak_grid.
// Output: integral over the light of p(wo, wi) dwi (multiply by Le, T(A) and sigma_s yourself):
//   float analytic_in_scatter(vec3 P_world[POLY_MAX], int n, vec3 wo, float g)       one lobe
//   float analytic_in_scatter_peak(vec3 P_world[POLY_MAX], int n, vec3 wo, float g)  two lobes
#include "ltsd_table.glsl"
#include "ltsd_peak.glsl"
"""


def inscatter_glsl() -> str:
    return compose(INSCATTER_MAIN, prelude="none", main_name="ltsd_inscatter.glsl", line_directives=False).text


def table_manifest() -> dict:
    """{name: (array (height, width, channels) float32, manifest entry)} of every shipped table."""
    out = {}
    for form in ("affine", "paper"):
        t = load_ltsd(form)
        out[f"ltsd_hg_{form}"] = (t.texture_data(), {
            "sampler": "u_ltsd_table", "grid": {"g": [float(t.g[0]), float(t.g[-1])], "uniform": "u_ltsd_grid"},
            "rows": ["upper hemisphere (z > 0, z = wo)", "lower hemisphere, mirrored"],
            "channels": ["alpha", "a", "b"], "model": "integral_{A_h} p ~ a S(A_h) + b E(M^-1 A_h), M = diag(alpha, alpha, 1)"
                                                 + (" (paper form, stored as its affine equivalent)" if form == "paper" else ""),
            "interpolation": LTSD_INTERP})
    pk = load_peak()
    out["ltsd_hg_peak2"] = (pk.texture_data(), {
        "sampler": "u_ltsd_peak", "grid": {"g": [float(pk.g[0]), float(pk.g[-1])], "uniform": "u_ltsd_peak_grid"},
        "rows": ["upper (alpha, a, b)", "lower (alpha, a, b)", "upper second lobe (beta, c, 0)", "lower second lobe (beta, c, 0)"],
        "channels": ["alpha or beta", "a or c", "b or 0"],
        "model": "integral_{A_h} p ~ a S + b E(M^-1 A_h) + c E(N^-1 A_h), N = diag(beta, beta, 1); c = 0 below |g| = g_on",
        "g_on": pk.meta.get("g_on"), "interpolation": LTSD_INTERP})
    ltc = load_ltc()
    grid = ltc.grid
    for name, arr in ltc.texture_arrays().items():
        out[name.removeprefix("u_")] = (arr, {
            "sampler": name, "grid": {"roughness": [grid[0], grid[1]], "s = sqrt(1 - cos_theta_v)": [grid[2], grid[3]],
                                      "uniform": "u_ltc_grid"},
            "channels": (["a", "b", "c", "d"] if name == "u_ltc_minv" else ["A (albedo, F = 1)", "B (Schlick (1 - v.h)^5 part)"]),
            "model": ("M^-1 = [[a, 0, b], [0, 1, 0], [c, 0, d]]" if name == "u_ltc_minv"
                      else "specular magnitude F0 A + (1 - F0) B"),
            "interpolation": LTC_INTERP})
    return out


def tables_glsl(manifest: dict) -> str:
    lines = ["// ltsd_tables.glsl — sizes and grids of the tables in this folder (written by ltsd export-tables)."]
    for name, (arr, m) in manifest.items():
        c = name.upper()
        lines.append(f"const ivec2 {c}_SIZE = ivec2({arr.shape[1]}, {arr.shape[0]});  // width, height")
        g = m["grid"]
        if "g" in g:
            lines.append(f"const vec2 {c}_GRID = vec2({g['g'][0]!r}, {g['g'][1]!r});  // g at the first and last texel")
        else:
            r, s = g["roughness"], g["s = sqrt(1 - cos_theta_v)"]
            lines.append(f"const vec4 {c}_GRID = vec4({r[0]!r}, {r[1]!r}, {s[0]!r}, {s[1]!r});  // roughness, s ranges")
    return "\n".join(lines) + "\n"


def export_tables(out: Path, exr: bool | None = None) -> list[Path]:
    """Write every table (.bin + manifest, and .exr when OpenEXR is there or exr=True) into out."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if exr is None:
        try:
            import OpenEXR  # noqa: F401
            exr = True
        except ImportError:
            exr = False
    written, manifest = [], {}
    tables = table_manifest()
    for name, (arr, meta) in tables.items():
        arr = np.ascontiguousarray(arr, np.float32)
        (out / f"{name}.bin").write_bytes(arr.tobytes())
        entry = {"file": f"{name}.bin", "dtype": "float32", "shape": list(arr.shape),
                 "layout": "row-major: height rows x width texels x channels (GL texture upload order, row 0 first)", **meta}
        written.append(out / f"{name}.bin")
        if exr:
            rgba = np.zeros(arr.shape[:2] + (4,), np.float32)
            rgba[..., :arr.shape[2]] = arr
            _write_exr(out / f"{name}.exr", rgba)
            entry["exr"] = f"{name}.exr"
            written.append(out / f"{name}.exr")
        manifest[name] = entry
    (out / "manifest.json").write_text(json.dumps(manifest, indent=1), encoding="utf-8")
    (out / "ltsd_tables.glsl").write_text(tables_glsl(tables), encoding="utf-8")
    (out / "ltsd_inscatter.glsl").write_text(inscatter_glsl(), encoding="utf-8")
    return written + [out / "manifest.json", out / "ltsd_tables.glsl", out / "ltsd_inscatter.glsl"]


def load_exported(folder: Path) -> dict:
    """{name: float32 array} read back from an export folder through its manifest."""
    folder = Path(folder)
    manifest = json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
    return {name: np.fromfile(folder / m["file"], np.float32).reshape(m["shape"]) for name, m in manifest.items()}
