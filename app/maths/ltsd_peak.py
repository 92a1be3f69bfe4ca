"""The two-lobe peak table (issue 10, item 3): a second LTC lobe on the hemisphere that holds the
HG forward peak, and the numpy twin of its closed form (glsl/ltsd_peak.glsl).

Model per hemisphere h (SPEC §4's affine form plus one lobe):

    integral_{A_h} p ~ a_h S(A_h) + b_h E(M_h^-1 A_h) + c_h E(N_h^-1 A_h),
    M_h = diag(alpha_h, alpha_h, 1), N_h = diag(beta_h, beta_h, 1),

with c_h = 0 on the tail hemisphere and, on the peak hemisphere, c_h = 0 for |g| < g_on (there
the table row is the shipped one-lobe row). Above g_on the peak hemisphere is fitted with two
lobes (fit_tables/ltsd_peak.py): a wide lobe (alpha, b; continuous with the one-lobe fit, which
it equals at g_on) and a narrow one (beta, c) for the peak's theta^-3 shoulder, same relative
pointwise norm and exact energy share 2 pi a + b + c = W_h as the shipped fit.

Table file `ltsd_hg_peak2.npz`, kind "ltsd-hg-peak2": `g` (n,) (the shipped grid), `params`
(n, 2, 3) rows (alpha, a, b) as the shipped table, `lobe2` (n, 2, 3) rows (beta, c, 0).
Interpolation: texel-centre linear in g, as ltsd.maths.tables.LTSDTable. GPU texture: RGB32F, width n,
height 4 (rows 0-1 params upper/lower, rows 2-3 lobe2 upper/lower), read by texelFetch.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ltsd.maths.tables import TABLE_DIR_ENV, TableError, data_dir, lerp_index, read_table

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

    def texture(self, ctx):
        import moderngl

        tex = ctx.texture((len(self.g), 4), 3, self.texture_data().tobytes(), dtype="f4")
        tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        tex.repeat_x = tex.repeat_y = False
        return tex


_cache: dict = {}


def load_peak(path=None) -> PeakTable:
    path = Path(path) if path is not None else peak_table_path()
    key = (str(path), path.stat().st_mtime_ns if path.is_file() else None)
    if key not in _cache:
        hint = f"python -m ltsd.fit_tables.ltsd_peak --fit --out {path}"
        arrays, meta = read_table(path, PEAK_KIND, ("g", "params", "lobe2"), hint)
        g, rows, lobe2 = (arrays[k].astype(np.float64) for k in ("g", "params", "lobe2"))
        if (g.ndim != 1 or len(g) < 2 or rows.shape != (len(g), 2, 3) or lobe2.shape != (len(g), 2, 3)
                or not all(np.all(np.isfinite(a)) for a in (g, rows, lobe2)) or not np.all(np.diff(g) > 0)):
            raise TableError(f"table file {path}: arrays have wrong shapes, non-finite values or a g grid "
                             f"that does not increase; regenerate it with: {hint}")
        _cache[key] = PeakTable(g, rows, lobe2, meta, path)
    return _cache[key]


def ltsd_integral_peak_local(P_local, rows, lobe2) -> float:
    """sum_h max(a_h S_h + b_h E(M_h^-1 A_h) + c_h E(N_h^-1 A_h), 0): glsl ltsd_integral_peak.

    The second lobe's form factors are evaluated only where a c_h is non-zero (as the shader,
    whose branch on the uniform g skips them below g_on)."""
    from ltsd.maths.phase import split_form_factors
    from ltsd.maths.polygon import clip_to_upper, solid_angle

    P = np.asarray(P_local, dtype=np.float64)
    r, q = np.asarray(rows, float), np.asarray(lobe2, float)
    S_u = solid_angle(clip_to_upper(P))
    S_l = max(solid_angle(P) - S_u, 0.0)
    E_u, E_l = split_form_factors(P, r[0, 0], r[1, 0])
    up = r[0, 1] * S_u + r[0, 2] * E_u
    lo = r[1, 1] * S_l + r[1, 2] * E_l
    if q[0, 1] != 0.0 or q[1, 1] != 0.0:
        F_u, F_l = split_form_factors(P, q[0, 0], q[1, 0])
        up += q[0, 1] * F_u
        lo += q[1, 1] * F_l
    return max(up, 0.0) + max(lo, 0.0)
