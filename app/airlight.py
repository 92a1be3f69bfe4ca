"""numpy twin of the whole LTSD pixel (glsl/ltsd_main.frag, airlight.glsl, surface.glsl):
Algorithm 1 evaluated with the numpy maths twins, one pixel at a time. Slow; for tests and
for checking the shader, not for making images."""

from __future__ import annotations

import numpy as np

from . import raycast as rc
from .phase import ltsd_integral_local
from .polygon import local_frame, vector_form_factor
from .scene import Scene
from .scene_pack import camera_ray
from .tables import load_ltsd


NODES = ("uniform", "equiangular")
LIGHT_TRANSMITTANCE = ("centroid", "mean-direction")


def light_transmittance(scene: Scene, light, x, rule: str = "centroid") -> np.ndarray:
    """T(A) seen from x: to the centroid (the paper), or along the light's mean direction."""
    if rule == "centroid":
        return rc.transmittance(scene, x, light.centroid)
    w = vector_form_factor(light.vertices - x)
    lw = np.linalg.norm(w)
    if lw == 0.0:
        return rc.transmittance(scene, x, light.centroid)
    w = w / lw
    nl = light.normal
    h = np.dot(nl, light.vertices.mean(0)) - np.dot(nl, x)
    c = np.dot(nl, w)
    if c * h < 0.0:  # back face of a two-sided light
        w, c = -w, -c
    # r = h / c, at most the centroid distance (see airlight.glsl)
    r_c = np.linalg.norm(light.centroid - x)
    r = h / c if abs(h) < r_c * abs(c) else r_c
    return rc.transmittance(scene, x, x + r * w)


def equiangular_node(o, d, iv, c, radius, k, N):
    """(t, weight) of node k of N: midpoint rule in the angle subtended at c (Kulla & Fajardo)."""
    tc = np.dot(c - o, d)
    D = np.sqrt(max(np.dot(c - o, c - o) - tc * tc, 0.0) + 0.25 * radius * radius)
    a, b = np.arctan2(iv[0] - tc, D), np.arctan2(iv[1] - tc, D)
    th = a + (k + 0.5) * (b - a) / N
    return tc + D * np.tan(th), (b - a) / N * D / np.cos(th) ** 2


def airlight(scene: Scene, o, d, iv, N: int, g: float, params=None, *, nodes="uniform",
             light_T="centroid") -> np.ndarray:
    """sigma_s * quadrature of T(0,t) sum_l Le T(A) integral_A p (Algorithm 1; see airlight.glsl)."""
    if iv[1] <= iv[0] or N < 1:
        return np.zeros(3)
    params = load_ltsd(scene.form).params(g) if params is None else params
    F = local_frame(-d)
    dt = (iv[1] - iv[0]) / N
    total = np.zeros(3)
    for light in scene.lights:
        radius = np.linalg.norm(light.vertices - light.centroid, axis=1).max()
        s_sum = np.zeros(3)
        for s in range(N if nodes == "equiangular" else N + 1):
            if nodes == "equiangular":
                t, w = equiangular_node(o, d, iv, light.centroid, radius, s, N)
            else:
                t, w = iv[0] + s * dt, (0.5 if s in (0, N) else 1.0) * dt
            x = o + t * d
            if not rc.light_reaches(light, x):
                continue
            f = ltsd_integral_local((light.vertices - x) @ F.T, params, "affine")
            s_sum += w * f * rc.transmittance_ray(scene, iv, t) * light_transmittance(scene, light, x, light_T)
        total += light.radiance * s_sum
    return scene.medium.sigma_s * total


def surface_radiance(scene: Scene, x, n, v, obj_id: int) -> np.ndarray:
    """Surface term of Algorithm 1: sum_l Le T(A) ltc_shade (diffuse + GGX LTC), surface.glsl's twin."""
    from .ltc import ltc_shade

    m = scene.objects[obj_id].material
    L = np.zeros(3)
    for light in scene.lights:
        if not rc.light_reaches(light, x):
            continue
        f = ltc_shade(light.vertices - x, n, v, m.albedo, m.roughness, m.f0, True)
        L += light.radiance * f * rc.transmittance(scene, x, light.centroid)
    return L


def pixel_total(scene: Scene, px: int, py: int) -> np.ndarray:
    """The whole LTSD pixel as ltsd_main.frag computes it (mode full)."""
    A, h, o, d, iv = pixel(scene, px, py)
    if h.kind == 1:
        A = A + rc.transmittance_ray(scene, iv, h.t) * surface_radiance(scene, o + h.t * d, h.n, -d, h.id)
    elif h.kind == 2 and rc.light_reaches(scene.lights[h.id], o):
        A = A + rc.transmittance_ray(scene, iv, h.t) * scene.lights[h.id].radiance
    return A


def pixel(scene: Scene, px: int, py: int, *, width=None, height=None, nodes="uniform", light_T="centroid"):
    """(air-light, hit) for pixel (px, py) counted from the top-left, as the shader sees it."""
    width, height = width or scene.width, height or scene.height
    o, d = camera_ray(scene, width, height, px, py)
    h = rc.ray_cast(scene, o, d)
    t_end = scene.medium.max_distance if h.kind == 0 else h.t
    iv = rc.medium_interval(scene, o, d, t_end)
    return airlight(scene, o, d, iv, scene.N, scene.g, nodes=nodes, light_T=light_T), h, o, d, iv
