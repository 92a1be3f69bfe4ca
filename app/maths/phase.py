"""Henyey-Greenstein phase function, the LTC lobe and the samplers (numpy twin of glsl/phase.glsl;
the LTSD integral with the table lookup is ltsd.maths.ltsd_table, the closed form
ltsd.maths.ltsd, the brute-force HG reference over polygons ltsd.reference.polar_rule).
Conventions (SPEC §2): local frame z = wo;
scattering cosine mu = dot(-wi, wo) = -wi.z, so for g > 0 the HG peak is in the lower
hemisphere (z < 0).
"""

from __future__ import annotations

import numpy as np

from ltsd.maths.polygon import vector_form_factor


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
