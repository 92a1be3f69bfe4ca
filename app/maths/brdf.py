"""numpy twin of glsl/brdf.glsl: the surface BRDF of SPEC §5 for the Monte Carlo reference and
the brute-force quadrature — diffuse albedo/pi + GGX specular (alpha = roughness^2, Smith
height-correlated G2, Schlick Fresnel with F0); cosine + GGX visible-normal sampling pdfs.

Tangent frame: normal = +z; v toward the viewer, l toward the light; unit vectors (..., 3).
Independent of the LTC fits (ltsd.maths.ltc): this is what those fits are measured against.
"""

from __future__ import annotations

import numpy as np

GGX_ALPHA_MIN = 1e-4  # GGX alpha used for roughness < 0.01 (a mirror is outside the model)
COS_MIN = 1e-3        # cos theta_v used for the LTC fit at (and the lookup clamps to) grazing incidence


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
        spec = ggx_d(h, a) * G2 / (4.0 * v[..., 2])
    F = fresnel_schlick(f0, np.sum(v * h, axis=-1))
    val = np.asarray(albedo, np.float64) * (l[..., 2] / np.pi)[..., None] + F * spec[..., None]
    return np.where(ok[..., None], val, 0.0)


def pdf_ggx_vndf(v, l, a):
    v = np.asarray(v, np.float64)
    l = np.asarray(l, np.float64)
    h = v + l
    h = h / np.maximum(np.linalg.norm(h, axis=-1, keepdims=True), 1e-300)
    with np.errstate(invalid="ignore", divide="ignore"):
        p = ggx_d(h, a) / ((1.0 + ggx_lambda(v[..., 2], a)) * 4.0 * v[..., 2])
    return np.where((v[..., 2] > 0) & (l[..., 2] > 0), p, 0.0)


# --------------------------------------------------------------------------------------------
# GGX microfacet BRDF (F = 1 unless f0 is given)

def ggx_alpha(roughness):
    r = np.asarray(roughness, dtype=np.float64)
    return np.maximum(r * r, GGX_ALPHA_MIN)


def view_vector(cos_theta_v):
    c = np.clip(np.asarray(cos_theta_v, dtype=np.float64), 0.0, 1.0)
    return np.stack([np.sqrt(1.0 - c * c), np.zeros_like(c), c], axis=-1)


def ggx_d(h, alpha):
    """GGX normal distribution D(h) for unit half vectors h (..., 3); integral D cos = 1."""
    h = np.asarray(h, dtype=np.float64)
    a2 = np.asarray(alpha, dtype=np.float64) ** 2
    k = h[..., 0] ** 2 + h[..., 1] ** 2 + a2 * h[..., 2] ** 2  # = 1 + h_z^2 (a^2 - 1), no cancellation
    return np.where(h[..., 2] > 0.0, a2 / (np.pi * k * k), 0.0)


def ggx_lambda(cos_theta, alpha):
    """Smith Lambda for GGX: (sqrt(1 + a^2 tan^2) - 1)/2, in a form exact for small a and tan."""
    c = np.asarray(cos_theta, dtype=np.float64)
    a2 = np.asarray(alpha, dtype=np.float64) ** 2
    s2 = np.maximum(1.0 - c * c, 0.0)
    root = np.sqrt(c * c + a2 * s2)
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = a2 * s2 / (2.0 * c * (root + c))
    return np.where(c > 0.0, lam, np.inf)


def ggx_g2(cos_v, cos_l, alpha):
    """Smith height-correlated masking-shadowing 1 / (1 + Lambda(v) + Lambda(l)); 0 below the horizon."""
    with np.errstate(invalid="ignore"):
        g = 1.0 / (1.0 + ggx_lambda(cos_v, alpha) + ggx_lambda(cos_l, alpha))
    return np.where((np.asarray(cos_v) > 0) & (np.asarray(cos_l) > 0), g, 0.0)


def ggx_brdf_cos(l, v, alpha, f0=None):
    """f_r(v, l) cos theta_l for unit l, v (..., 3), F = 1 (or Schlick with f0); 0 below the horizon."""
    l = np.asarray(l, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    h = l + v
    hn = np.linalg.norm(h, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        h = h / hn
    cl, cv = l[..., 2], v[..., 2]
    ok = (cl > 0.0) & (cv > 0.0) & (hn[..., 0] > 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        val = ggx_d(h, alpha) * ggx_g2(cv, cl, alpha) / (4.0 * cv)
        if f0 is not None:
            vh = np.clip(np.sum(v * h, axis=-1), 0.0, 1.0)
            val = val * (f0 + (1.0 - f0) * (1.0 - vh) ** 5)
    return np.where(ok, val, 0.0)


def sample_vndf(u, v, alpha):
    """GGX visible-normal sampling (Heitz 2018) -> (l, weight) with weight = f_r cos / pdf = G2/G1(v).

    u (..., 2) in [0,1)^2; v (..., 3) unit view with v_z > 0; alpha (...) broadcast. Directions
    below the horizon get weight 0."""
    u = np.asarray(u, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    alpha = np.asarray(alpha, dtype=np.float64)
    vh = np.stack([alpha * v[..., 0], alpha * v[..., 1], v[..., 2]], axis=-1)
    vh /= np.linalg.norm(vh, axis=-1, keepdims=True)
    lensq = vh[..., 0] ** 2 + vh[..., 1] ** 2
    inv = np.where(lensq > 0, 1.0 / np.sqrt(np.where(lensq > 0, lensq, 1.0)), 0.0)
    t1 = np.where(lensq[..., None] > 0, np.stack([-vh[..., 1] * inv, vh[..., 0] * inv, np.zeros_like(inv)], -1),
                  np.array([1.0, 0.0, 0.0]))
    t2 = np.cross(vh, t1)
    r = np.sqrt(u[..., 0])
    phi = 2.0 * np.pi * u[..., 1]
    p1, p2 = r * np.cos(phi), r * np.sin(phi)
    s = 0.5 * (1.0 + vh[..., 2])
    p2 = (1.0 - s) * np.sqrt(np.maximum(1.0 - p1 * p1, 0.0)) + s * p2
    nh = p1[..., None] * t1 + p2[..., None] * t2 + np.sqrt(np.maximum(0.0, 1.0 - p1 * p1 - p2 * p2))[..., None] * vh
    ne = np.stack([alpha * nh[..., 0], alpha * nh[..., 1], np.maximum(nh[..., 2], 0.0)], axis=-1)
    ne /= np.linalg.norm(ne, axis=-1, keepdims=True)
    l = 2.0 * np.sum(v * ne, axis=-1, keepdims=True) * ne - v
    cl = l[..., 2]
    lam_v = ggx_lambda(v[..., 2], alpha)
    with np.errstate(invalid="ignore"):
        w = (1.0 + lam_v) / (1.0 + lam_v + ggx_lambda(cl, alpha))
    return l, np.where(cl > 0.0, w, 0.0)
