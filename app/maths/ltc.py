"""GGX surface shading of polygonal lights with Linearly Transformed Cosines (SPEC §5).

numpy twin of glsl/ltc.glsl (the closed form). The GGX BRDF itself is ltsd.maths.brdf (one
implementation for this, the Monte Carlo reference and the brute force); the brute-force
polygon and hemisphere references are ltsd.reference.ggx_cubature; the table is ltsd.maths.tables.
After Heitz, Dupuy, Hill, Neubelt 2016, "Real-Time Polygonal-Light Shading with Linearly
Transformed Cosines"; this project's own fit (fit_tables/fit_ltc.py) and code.

Conventions (binding for every function here):
- Tangent frame: normal = +z, the view direction is v = (sin theta_v, 0, cos theta_v); polygons
  are vertex arrays (n, 3) RELATIVE TO THE SHADING POINT in that frame (`P_local`).
- `roughness` is perceptual; GGX alpha = roughness^2 (clamped below at brdf.GGX_ALPHA_MIN).
- GGX NDF D(h) = alpha^2 / (pi (h_x^2 + h_y^2 + alpha^2 h_z^2)^2) (h unit), Smith
  height-correlated masking-shadowing G2 = 1 / (1 + Lambda(v) + Lambda(l)),
  Lambda(w) = (sqrt(1 + alpha^2 tan^2 theta_w) - 1) / 2.
- f_r(v, l) = F D G2 / (4 cos theta_v cos theta_l); the functions integrate f_r cos theta_l,
  with F = 1 unless an `f0` (Schlick F = f0 + (1 - f0) (1 - v.h)^5) is given.

The LTC model. For each (roughness, cos theta_v) the table holds M^-1 normalised to
    M^-1 = [[a, 0, b], [0, 1, 0], [c, 0, d]]     (the x-z plane symmetry of the BRDF)
and (A, B, h): the directional albedo A = integral_H f_r cos (F = 1), the Schlick split term
B = integral_H f_r cos (1 - v.h)^5, and h = E(M^-1 H), the share of the LTC lobe that lies above
the surface's horizon H. The closed form is
    integral_P f_r cos  ~  (F0 A + (1 - F0) B) * E(M^-1 clip_H(P)) / h
i.e. the LTC is restricted to the upper hemisphere and renormalised there, so a light covering
the whole hemisphere returns the exact albedo. The polygon is clipped to the SURFACE horizon
before the transform (a light below the surface never leaks onto it) and, after the transform,
to the cosine's horizon (the lobe's own support).

Table lookup: texel-centre bilinear on a uniform grid, x = roughness over [r0, r1], y =
sqrt(1 - cos theta_v) over [s0, s1] (more texels near grazing incidence), clamped; the shader
reads texels with texelFetch and interpolates in float, exactly as LTCTable.lookup does.
"""

from __future__ import annotations


import numpy as np

from ltsd.maths.polygon import (
    clip_to_upper, faces_origin, form_factor, local_frame, polygon_normal, vector_form_factor
)
from ltsd.maths.tables import load_ltc
from ltsd.maths.visibility import visible_form_factor


def minv_matrix(minv_params) -> np.ndarray:
    """M^-1 = [[a, 0, b], [0, 1, 0], [c, 0, d]] from (..., 4) parameters (a, b, c, d)."""
    p = np.asarray(minv_params, dtype=np.float64)
    m = np.zeros(p.shape[:-1] + (3, 3))
    m[..., 0, 0], m[..., 0, 2], m[..., 2, 0], m[..., 2, 2] = p[..., 0], p[..., 1], p[..., 2], p[..., 3]
    m[..., 1, 1] = 1.0
    return m


def minv_params_of(Minv) -> np.ndarray:
    """(a, b, c, d) of a matrix with the x-z plane symmetry, normalised so that entry (1,1) = 1."""
    Minv = np.asarray(Minv, dtype=np.float64)
    Minv = Minv / Minv[..., 1:2, 1:2]
    return np.stack([Minv[..., 0, 0], Minv[..., 0, 2], Minv[..., 2, 0], Minv[..., 2, 2]], -1)


def horizon_share(minv_params):
    """h = E(M^-1 H): the part of the LTC lobe above the surface's horizon H = {z >= 0}.

    M^-1 H is the half-space {y : n.y >= 0} with n ~ row 2 of M ~ sign(det) (-c, 0, a), and
    E of a half-space with unit normal n is (1 + n_z) / 2."""
    p = np.asarray(minv_params, dtype=np.float64)
    a, b, c, d = p[..., 0], p[..., 1], p[..., 2], p[..., 3]
    det = a * d - b * c
    return 0.5 * (1.0 + np.sign(det) * a / np.sqrt(a * a + c * c))


def ltc_evaluate(P_local, minv_params, two_sided=True) -> float:
    """E(M^-1 clip_H(P)) clipped again to the cosine's horizon: the integral over the light's
    directions of the LTC D_M (the full-sphere normalised lobe), restricted to the surface's
    upper hemisphere. 0 for a one-sided light the point is behind (decided from P's plane).

    The order matters: clipping P at the SURFACE horizon first is what keeps a light below the
    surface dark; the second clip (after M^-1) is the clamped cosine's own support."""
    P = np.asarray(P_local, dtype=np.float64)
    if len(P) < 3 or (not two_sided and not faces_origin(P)):
        return 0.0
    Q = clip_to_upper(P)
    if len(Q) < 3:
        return 0.0
    Q = clip_to_upper(Q @ minv_matrix(minv_params).T)
    if len(Q) < 3:
        return 0.0
    return float(abs(vector_form_factor(Q)[2]))


def diffuse_evaluate(P_local, two_sided=True) -> float:
    """E(clip_H(P)), the LTC with M = I: a Lambertian surface reflects albedo * E * Le."""
    P = np.asarray(P_local, dtype=np.float64)
    if len(P) < 3 or (not two_sided and not faces_origin(P)):
        return 0.0
    return float(form_factor(P))


# --------------------------------------------------------------------------------------------
# The shipped table


def ggx_polygon_integral(P_local, cos_theta_v, roughness, *, table=None, two_sided=True) -> float:
    """Closed-form integral over the polygon of f_r cos (F = 1), from the shipped table:
    A E(M^-1 clip_H(P)) / h. Same conventions as ggx_polygon_reference."""
    table = load_ltc() if table is None else table
    minv, A, _ = table.lookup(cos_theta_v, roughness)
    return A * ltc_evaluate(P_local, minv, two_sided) / float(horizon_share(minv))


def shading_frame(N, V) -> np.ndarray:
    """Rows (T, B, N): N the unit normal, T the unit projection of V on the tangent plane (any
    tangent when V is along N), B = N x T. In it V = (sin theta_v, 0, cos theta_v)."""
    N = np.asarray(N, dtype=np.float64)
    V = np.asarray(V, dtype=np.float64)
    T = V - N * np.dot(N, V)
    lt = np.linalg.norm(T)
    if lt > 1e-6:
        T = T / lt
    else:
        T = local_frame(N)[0]
    return np.stack([T, np.cross(N, T), N])


def ltc_shade(P_world, N, V, albedo, roughness, F0, two_sided=True, *, table=None) -> np.ndarray:
    """Reflected radiance per unit emitted radiance Le of a light polygon (numpy twin of GLSL ltc_shade).

    P_world: (n, 3) light vertices relative to the shading point, world orientation; N unit
    normal; V unit direction toward the viewer; albedo, F0 RGB. Returns (3,):
        albedo * E(P) + (F0 A + (1 - F0) B) * E(M^-1 clip_H(P)) / h
    i.e. Lambertian albedo/pi plus GGX with Schlick Fresnel, each integrated with the cosine:
    a Lambertian surface under a hemisphere of radiance 1 returns albedo, and the GGX term under
    it returns the directional albedo F0 A + (1 - F0) B. cos theta_v = clamp(N.V, 0, 1)."""
    table = load_ltc() if table is None else table
    F = shading_frame(N, V)
    P = np.asarray(P_world, dtype=np.float64) @ F.T
    cv = min(max(float(np.dot(N, V)), 0.0), 1.0)
    minv, A, B = table.lookup(cv, roughness)
    E_d = diffuse_evaluate(P, two_sided)
    E_s = ltc_evaluate(P, minv, two_sided) / float(horizon_share(minv))
    albedo = np.asarray(albedo, dtype=np.float64)
    F0 = np.asarray(F0, dtype=np.float64)
    return albedo * E_d + (F0 * A + (1.0 - F0) * B) * E_s


def ltc_shade_visible(P_world, N, V, albedo, roughness, F0, two_sided=True, occluders=(), *, table=None) -> np.ndarray:
    """ltc_shade over the part of the light that the point sees behind `occluders` (numpy twin of
    GLSL ltc_shade_visible; ltsd.maths.visibility.Occluder, relative to the point, world
    orientation): E(clip_H(P)) and E(M^-1 clip_H(P)) over the visible region's boundary."""
    table = load_ltc() if table is None else table
    F = shading_frame(N, V)
    P = np.asarray(P_world, dtype=np.float64) @ F.T
    if len(P) < 3 or (not two_sided and not faces_origin(P)):
        return np.zeros(3)
    occs = [o.rotated(F) for o in occluders]
    cv = min(max(float(np.dot(N, V)), 0.0), 1.0)
    minv, A, B = table.lookup(cv, roughness)
    sgn = 1.0 if np.dot(polygon_normal(P), P[0]) > 0.0 else -1.0
    E_d = visible_form_factor(P, sgn, occs)
    E_s = visible_form_factor(P, sgn, occs, minv_matrix(minv)) / float(horizon_share(minv))
    return np.asarray(albedo, np.float64) * E_d + (np.asarray(F0, np.float64) * A + (1.0 - np.asarray(F0, np.float64)) * B) * E_s
