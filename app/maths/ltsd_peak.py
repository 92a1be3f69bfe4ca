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


import numpy as np

from ltsd.maths.ltsd import split_form_factors
from ltsd.maths.polygon import clip_to_upper, solid_angle


def ltsd_integral_peak_local(P_local, rows, lobe2) -> float:
    """sum_h max(a_h S_h + b_h E(M_h^-1 A_h) + c_h E(N_h^-1 A_h), 0): glsl ltsd_integral_peak.

    The second lobe's form factors are evaluated only where a c_h is non-zero (as the shader,
    whose branch on the uniform g skips them below g_on)."""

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
