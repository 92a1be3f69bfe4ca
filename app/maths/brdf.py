"""numpy twin of glsl/brdf.glsl: the surface BRDF of SPEC §5 for the Monte Carlo reference and
the brute-force quadrature — diffuse albedo/pi + GGX specular (alpha = roughness^2, Smith
height-correlated G2, Schlick Fresnel with F0); cosine + GGX visible-normal sampling pdfs.

Tangent frame: normal = +z; v toward the viewer, l toward the light; unit vectors (..., 3).
Independent of the LTC fits (ltsd.maths.ltc): this is what those fits are measured against.
"""

from __future__ import annotations

import numpy as np

GGX_ALPHA_MIN = 1e-4


def ggx_alpha(roughness):
    return np.maximum(np.asarray(roughness, np.float64) ** 2, GGX_ALPHA_MIN)


def ggx_D(h, a):
    h = np.asarray(h, np.float64)
    a2 = a * a
    k = h[..., 0] ** 2 + h[..., 1] ** 2 + a2 * h[..., 2] ** 2
    return np.where(h[..., 2] > 0.0, a2 / (np.pi * k * k), 0.0)


def ggx_lambda(c, a):
    c = np.asarray(c, np.float64)
    a2 = a * a
    s2 = np.maximum(1.0 - c * c, 0.0)
    root = np.sqrt(c * c + a2 * s2)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(c > 0.0, a2 * s2 / (2.0 * c * (root + c)), np.inf)


def fresnel_schlick(f0, vh):
    m = 1.0 - np.clip(vh, 0.0, 1.0)
    return np.asarray(f0, np.float64) + (1.0 - np.asarray(f0, np.float64)) * (m ** 5)[..., None]


def brdf_cos(v, l, albedo, roughness, f0):
    """f_r(v, l) cos theta_l, RGB (..., 3); 0 where v or l is below the horizon."""
    v = np.asarray(v, np.float64)
    l = np.asarray(l, np.float64)
    ok = (v[..., 2] > 0.0) & (l[..., 2] > 0.0)
    h = v + l
    h = h / np.maximum(np.linalg.norm(h, axis=-1, keepdims=True), 1e-300)
    a = float(ggx_alpha(roughness))
    with np.errstate(invalid="ignore", divide="ignore"):
        G2 = 1.0 / (1.0 + ggx_lambda(v[..., 2], a) + ggx_lambda(l[..., 2], a))
        spec = ggx_D(h, a) * G2 / (4.0 * v[..., 2])
    F = fresnel_schlick(f0, np.sum(v * h, axis=-1))
    val = np.asarray(albedo, np.float64) * (l[..., 2] / np.pi)[..., None] + F * spec[..., None]
    return np.where(ok[..., None], val, 0.0)


def pdf_ggx_vndf(v, l, a):
    v = np.asarray(v, np.float64)
    l = np.asarray(l, np.float64)
    h = v + l
    h = h / np.maximum(np.linalg.norm(h, axis=-1, keepdims=True), 1e-300)
    with np.errstate(invalid="ignore", divide="ignore"):
        p = ggx_D(h, a) / ((1.0 + ggx_lambda(v[..., 2], a)) * 4.0 * v[..., 2])
    return np.where((v[..., 2] > 0) & (l[..., 2] > 0), p, 0.0)
