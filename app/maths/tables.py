"""Lookup tables shipped with the package: loading, validation, interpolation, GPU upload.

A table file is a numpy `.npz` holding arrays plus one `meta` entry: a JSON document with
`format_version`, `kind`, the grid, the fit settings and errors, and the generator version.

LTSD (Henyey-Greenstein) tables, kind "ltsd-hg": `g` (n,) a uniform grid over
[-g_max, g_max] and `params` (n, 2, 3): per g the rows for the upper (z > 0, z = wo) and the
mirrored lower hemisphere, each (alpha, a, b) with integral_{A_h} p ~ a S(A_h) + b E(M^-1 A_h).
Paper-form tables store the same affine-equivalent rows (tail lobe a = amp, b = -c amp; peak
lobe a = 0, b = amp), so the shader has one evaluation path for both forms.

Interpolation (`LTSDTable.params`) is texel-centre linear on the g grid, clamped at the ends:
exactly what glsl/ltsd_table.glsl computes from two texelFetch reads. (Hardware linear
filtering is not used: GPUs interpolate with ~8-bit weights.)
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from ltsd.scene.limits import FORMS

FORMAT_VERSION = 1
LTSD_KIND = "ltsd-hg"


class TableError(RuntimeError):
    """A table file is missing, truncated or of the wrong version; says how to regenerate it."""


def data_dir() -> Path:
    return Path(str(resources.files("ltsd.data")))


TABLE_DIR_ENV = "LTSD_TABLE_DIR"  # a folder of LTSD table files to use instead of the shipped ones


def ltsd_table_path(form: str) -> Path:
    """The LTSD table file of `form`: in $LTSD_TABLE_DIR if set, else the shipped one."""
    folder = os.environ.get(TABLE_DIR_ENV)
    return (Path(folder) if folder else data_dir()) / f"ltsd_hg_{form}.npz"


def regenerate_hint(kind: str, form: str | None = None) -> str:
    if kind == LTSD_KIND:
        return f"ltsd fit-ltsd --form {form} -o {ltsd_table_path(form)}"
    return "ltsd fit-ltc"


def save_table(path, arrays: dict[str, np.ndarray], meta: dict) -> None:
    """Write a table file atomically (temporary file, then rename)."""
    path = Path(path)
    meta = {"format_version": FORMAT_VERSION, **meta}
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        np.savez_compressed(f, meta=np.array(json.dumps(meta, indent=1)), **arrays)
    tmp.replace(path)


def read_table(path, kind: str, required: tuple[str, ...], hint: str) -> tuple[dict, dict]:
    """(arrays, meta) of a table file, or a TableError naming the file and the fix."""
    path = Path(path)
    if not path.is_file():
        raise TableError(f"table file {path} is missing; regenerate it with: {hint}")
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        meta = json.loads(str(arrays.pop("meta")))
    except Exception as exc:  # zip/npy/json errors: truncated or corrupt
        raise TableError(f"table file {path} is unreadable ({type(exc).__name__}: {exc}); "
                         f"regenerate it with: {hint}") from None
    if not isinstance(meta, dict):
        raise TableError(f"table file {path} has no metadata table; regenerate it with: {hint}")
    if meta.get("format_version") != FORMAT_VERSION or meta.get("kind") != kind:
        raise TableError(f"table file {path} has format {meta.get('kind')!r} v{meta.get('format_version')}, "
                         f"expected {kind!r} v{FORMAT_VERSION}; regenerate it with: {hint}")
    missing = [k for k in required if k not in arrays]
    if missing:
        raise TableError(f"table file {path} lacks arrays {missing}; regenerate it with: {hint}")
    return arrays, meta


def lerp_index(x, lo: float, hi: float, n: int):
    """Texel-centre linear interpolation on a uniform grid of n samples over [lo, hi]:
    (i0, t) with value = (1 - t) v[i0] + t v[i0 + 1], clamped to the ends."""
    u = np.clip((np.asarray(x, dtype=np.float64) - lo) / (hi - lo), 0.0, 1.0) * (n - 1)
    i0 = np.minimum(np.floor(u).astype(int), n - 2)
    return i0, u - i0


@dataclass
class LTSDTable:
    g: np.ndarray
    rows: np.ndarray  # (n, 2, 3)
    form: str
    meta: dict = field(default_factory=dict)
    path: Path | None = None

    @property
    def g_max(self) -> float:
        return float(self.g[-1])

    def params(self, g) -> np.ndarray:
        """(2, 3) affine rows at g (clamped to [-g_max, g_max]), as the shader interpolates them."""
        i0, t = lerp_index(g, float(self.g[0]), float(self.g[-1]), len(self.g))
        return (1.0 - t) * self.rows[i0] + t * self.rows[i0 + 1]

    def texture_data(self) -> np.ndarray:
        """(2, n, 3) float32: texture rows (row 0 upper, row 1 lower), texels along g."""
        return np.ascontiguousarray(np.transpose(self.rows, (1, 0, 2)).astype(np.float32))

    def uniforms(self) -> dict:
        """Non-sampler uniforms of glsl/ltsd_table.glsl."""
        return {"u_ltsd_grid": (float(self.g[0]), float(self.g[-1]))}

    def texture_arrays(self) -> dict:
        """Sampler uniform name -> texels (height 2, width n, RGB) of glsl/ltsd_table.glsl."""
        return {"u_ltsd_table": self.texture_data()}


_cache: dict = {}


def cached_table(path: Path, build):
    """The table at `path`, built by build(path) once per file version (path, mtime): one cache
    for the LTSD, peak and LTC tables; a rewritten file is read again."""
    key = (str(path), path.stat().st_mtime_ns if path.is_file() else None)
    if key not in _cache:
        _cache[key] = build(path)
    return _cache[key]


def load_ltsd(form: str = "affine", path=None) -> LTSDTable:
    """The shipped LTSD table for `form` ("affine" or "paper"), or the file at `path`."""
    if form not in FORMS:
        raise ValueError(f"form must be one of {FORMS}, got {form!r}")
    path = Path(path) if path is not None else ltsd_table_path(form)

    def build(path):
        arrays, meta = read_table(path, LTSD_KIND, ("g", "params"), regenerate_hint(LTSD_KIND, form))
        g, rows = arrays["g"].astype(np.float64), arrays["params"].astype(np.float64)
        if (g.ndim != 1 or len(g) < 2 or rows.shape != (len(g), 2, 3) or not np.all(np.isfinite(rows))
                or not np.all(np.isfinite(g)) or not np.all(np.diff(g) > 0) or not np.all(rows[:, :, 0] > 0)):
            raise TableError(f"table file {path}: arrays have wrong shapes, non-finite values, alpha <= 0 or "
                             f"a g grid that does not increase; "
                             f"regenerate it with: {regenerate_hint(LTSD_KIND, form)}")
        if meta.get("form") != form:
            raise TableError(f"table file {path} holds form {meta.get('form')!r}, expected {form!r}; "
                             f"regenerate it with: {regenerate_hint(LTSD_KIND, form)}")
        return LTSDTable(g, rows, form, meta, path)

    return cached_table(path, build)


LTC_KIND = "ltc-ggx"


HINT = "ltsd fit-ltc"


def ltc_table_path() -> Path:
    return data_dir() / "ltc_ggx.npz"


@dataclass
class LTCTable:
    """GGX LTC table: minv (n_r, n_s, 4) = (a, b, c, d) of M^-1, amp (n_r, n_s, 2) = (A, B), on a
    uniform grid of roughness (axis 0, texture x) and s = sqrt(1 - cos theta_v) (axis 1, y)."""

    roughness: np.ndarray
    s: np.ndarray
    minv: np.ndarray
    amp: np.ndarray
    meta: dict = field(default_factory=dict)
    path: Path | None = None

    @property
    def grid(self) -> tuple[float, float, float, float]:
        return (float(self.roughness[0]), float(self.roughness[-1]), float(self.s[0]), float(self.s[-1]))

    def lookup(self, cos_theta_v, roughness):
        """(minv params (4,), A, B) at one (cos theta_v, roughness), exactly as glsl/ltc.glsl
        interpolates: texel-centre bilinear on the grid, clamped, in float."""
        r0, r1, s0, s1 = self.grid
        c = min(max(float(cos_theta_v), 0.0), 1.0)
        i0, tu = lerp_index(float(roughness), r0, r1, len(self.roughness))
        j0, tw = lerp_index(np.sqrt(1.0 - c), s0, s1, len(self.s))
        i0, j0, tu, tw = int(i0), int(j0), float(tu), float(tw)

        def bil(T):
            lo = (1.0 - tu) * T[i0, j0] + tu * T[i0 + 1, j0]
            hi = (1.0 - tu) * T[i0, j0 + 1] + tu * T[i0 + 1, j0 + 1]
            return (1.0 - tw) * lo + tw * hi

        amp = bil(self.amp)
        return bil(self.minv), float(amp[0]), float(amp[1])

    def uniforms(self) -> dict:
        """Non-sampler uniforms of glsl/ltc.glsl."""
        return {"u_ltc_grid": self.grid}

    def texture_arrays(self) -> dict:
        """Sampler uniform name -> float32 texel data (height = s, width = roughness, channels)."""
        return {name: np.ascontiguousarray(np.transpose(data, (1, 0, 2)).astype(np.float32))  # rows = s
                for name, data in (("u_ltc_minv", self.minv), ("u_ltc_amp", self.amp))}



def load_ltc(path=None) -> LTCTable:
    """The shipped GGX LTC table (app/data/ltc_ggx.npz), or the file at `path`; validated."""
    path = Path(path) if path is not None else ltc_table_path()

    def build(path):
        arrays, meta = read_table(path, LTC_KIND, ("roughness", "s", "minv", "amp"), HINT)
        r, s = arrays["roughness"].astype(np.float64), arrays["s"].astype(np.float64)
        minv, amp = arrays["minv"].astype(np.float64), arrays["amp"].astype(np.float64)
        ok = (r.ndim == 1 and s.ndim == 1 and len(r) >= 2 and len(s) >= 2
              and minv.shape == (len(r), len(s), 4) and amp.shape == (len(r), len(s), 2)
              and np.all(np.isfinite(minv)) and np.all(np.isfinite(amp))
              and np.all(np.diff(r) > 0) and np.all(np.diff(s) > 0))
        if not ok:
            raise TableError(f"table file {path}: arrays have wrong shapes or non-finite values; "
                             f"regenerate it with: {HINT}")
        return LTCTable(r, s, minv, amp, meta, path)

    return cached_table(path, build)


PEAK_KIND = "ltsd-hg-peak2"


PEAK_FILE = "ltsd_hg_peak2.npz"


def peak_table_path() -> Path:
    """The two-lobe table: in $LTSD_TABLE_DIR if set (next to the LTSD tables it extends), else the shipped one."""
    folder = os.environ.get(TABLE_DIR_ENV)
    return (Path(folder) if folder else data_dir()) / PEAK_FILE


@dataclass
class PeakTable:
    g: np.ndarray
    rows: np.ndarray   # (n, 2, 3) alpha, a, b
    lobe2: np.ndarray  # (n, 2, 3) beta, c, 0
    meta: dict = field(default_factory=dict)
    path: Path | None = None

    @property
    def g_max(self) -> float:
        return float(self.g[-1])

    def params(self, g) -> tuple[np.ndarray, np.ndarray]:
        """((2, 3) rows, (2, 3) second lobes) at g, interpolated as the shader does."""
        i0, t = lerp_index(g, float(self.g[0]), float(self.g[-1]), len(self.g))
        return ((1.0 - t) * self.rows[i0] + t * self.rows[i0 + 1],
                (1.0 - t) * self.lobe2[i0] + t * self.lobe2[i0 + 1])

    def texture_data(self) -> np.ndarray:
        """(4, n, 3) float32: rows 0-1 params (upper, lower), rows 2-3 the second lobes."""
        d = np.concatenate([np.transpose(self.rows, (1, 0, 2)), np.transpose(self.lobe2, (1, 0, 2))])
        return np.ascontiguousarray(d.astype(np.float32))

    def texture_arrays(self) -> dict:
        """Sampler uniform name -> texels (height 4, width n, RGB) of glsl/ltsd_peak.glsl."""
        return {"u_ltsd_peak": self.texture_data()}


def load_peak(path=None) -> PeakTable:
    """The two-lobe peak table (ltsd_hg_peak2.npz, beside the LTSD tables), or the file at `path`."""
    path = Path(path) if path is not None else peak_table_path()

    def build(path):
        hint = f"python -m ltsd.fit_tables.ltsd_peak --fit --out {path}"
        arrays, meta = read_table(path, PEAK_KIND, ("g", "params", "lobe2"), hint)
        g, rows, lobe2 = (arrays[k].astype(np.float64) for k in ("g", "params", "lobe2"))
        if (g.ndim != 1 or len(g) < 2 or rows.shape != (len(g), 2, 3) or lobe2.shape != (len(g), 2, 3)
                or not all(np.all(np.isfinite(a)) for a in (g, rows, lobe2)) or not np.all(np.diff(g) > 0)):
            raise TableError(f"table file {path}: arrays have wrong shapes, non-finite values or a g grid "
                             f"that does not increase; regenerate it with: {hint}")
        return PeakTable(g, rows, lobe2, meta, path)

    return cached_table(path, build)
