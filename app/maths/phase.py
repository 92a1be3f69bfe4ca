"""Henyey-Greenstein phase function, the LTC lobe and the samplers (numpy twin of glsl/phase.glsl),
the LTSD integral of a world-oriented polygon with the table lookup (twin of ltsd_table.glsl's and
ltsd_peak.glsl's analytic_in_scatter; the closed form itself is ltsd.maths.ltsd; the
brute-force HG reference over polygons is ltsd.reference.polar_rule). Conventions (SPEC §2): local frame z = wo;
scattering cosine mu = dot(-wi, wo) = -wi.z, so for g > 0 the HG peak is in the lower
hemisphere (z < 0).
"""

from __future__ import annotations

import numpy as np

from ltsd.maths.ltsd import ltsd_integral
from ltsd.maths.ltsd_peak import ltsd_integral_peak_local
from ltsd.maths.polygon import to_local, vector_form_factor
from ltsd.maths.tables import load_ltsd, load_peak
from ltsd.scene import ACCURACY_DEFAULTS, PEAK_LOBES


def hg(mu, g):
    """Henyey-Greenstein p(mu) = (1 - g^2) / (4 pi (1 + g^2 - 2 g mu)^(3/2)); integrates to 1."""
    mu = np.asarray(mu, dtype=np.float64)
    # 1 + g^2 - 2 g mu as (1 - |g|)^2 + 2 |g| (1 - sign(g) mu): no cancellation at the peak
    ag = np.abs(g)
    d = (1.0 - ag) ** 2 + 2.0 * ag * (1.0 - np.copysign(1.0, g) * mu)
    return (1.0 - g * g) / (4.0 * np.pi * d * np.sqrt(d))


def ltc_eval(w, alpha):
    """LTC density D_M(w) for M = diag(alpha, alpha, 1), base D_o = max(cos, 0)/pi; w unit (..., 3)."""
    w = np.asarray(w, dtype=np.float64)
    x, y, z = w[..., 0] / alpha, w[..., 1] / alpha, w[..., 2]
    l2 = x * x + y * y + z * z
    # D_o(M^-1 w / l) * |det M^-1| / l^3 with D_o = max(z/l, 0)/pi  ->  max(z, 0) / (pi alpha^2 l^4)
    return np.maximum(z, 0.0) / (np.pi * alpha * alpha * l2 * l2)


def transform_inv(P, alpha):
    """Apply M^-1 = diag(1/alpha, 1/alpha, 1) to polygon vertices."""
    return np.asarray(P, dtype=np.float64) * np.array([1.0 / alpha, 1.0 / alpha, 1.0])


def ltc_form_factor(P_upper, alpha) -> float:
    """E(M^-1 P) for a polygon already in the upper hemisphere: the integral of D_M over P."""
    if len(P_upper) < 3:
        return 0.0
    return abs(vector_form_factor(transform_inv(P_upper, alpha))[2])


def analytic_in_scatter(P_world, wo, g, form: str = "affine", peak: str | None = None) -> float:
    """Closed-form integral_A p over a light polygon (relative to the medium point, world
    orientation; wo the unit direction toward the camera), the parameters looked up in the shipped
    table exactly as the shader does: the twin of glsl analytic_in_scatter (ltsd_table.glsl), or
    with peak="two" and the affine form of analytic_in_scatter_peak (ltsd_peak.glsl).
    peak=None: the renderer's default (render.peak). With explicit parameters in the wo-frame:
    ltsd.maths.ltsd.ltsd_integral."""
    peak = ACCURACY_DEFAULTS["peak"] if peak is None else peak
    if peak not in PEAK_LOBES:
        raise ValueError(f"peak must be one of {PEAK_LOBES}, got {peak!r}")
    if peak == "two" and form == "affine":
        rows, lobe2 = load_peak().params(g)
        return ltsd_integral_peak_local(to_local(P_world, wo), rows, lobe2)

    params = load_ltsd(form).params(g)
    # table rows are affine (paper-form tables store their affine equivalents), as in the shader
    return ltsd_integral(to_local(P_world, wo), params)


def _spherical(phi, cos_theta):
    sin_theta = np.sqrt(np.maximum(0.0, 1.0 - cos_theta * cos_theta))
    return np.stack([np.cos(phi) * sin_theta, np.sin(phi) * sin_theta, cos_theta], axis=-1)


def sample_cosine(u):
    """Cosine-weighted direction on the upper hemisphere from u in [0,1)^2 (..., 2) -> (..., 3)."""
    u = np.asarray(u, dtype=np.float64)
    return _spherical(2.0 * np.pi * u[..., 0], np.sqrt(1.0 - u[..., 1]))


def pdf_cosine(w):
    """Solid-angle pdf of sample_cosine: max(cos theta, 0) / pi."""
    return np.maximum(np.asarray(w, dtype=np.float64)[..., 2], 0.0) / np.pi


def sample_inverse_cosine(u):
    """Inverse-cosine distribution (supplement §1): phi = 2 pi u1, theta = acos(1 - sqrt(u2))."""
    u = np.asarray(u, dtype=np.float64)
    return _spherical(2.0 * np.pi * u[..., 0], 1.0 - np.sqrt(u[..., 1]))


def pdf_inverse_cosine(w):
    """Solid-angle pdf of sample_inverse_cosine on the upper hemisphere: (1 - cos theta) / pi."""
    z = np.asarray(w, dtype=np.float64)[..., 2]
    return np.where(z >= 0.0, (1.0 - z) / np.pi, 0.0)
