"""numpy twin of the whole LTSD pixel (glsl/ltsd_main.frag, airlight.glsl, surface.glsl):
Algorithm 1 evaluated with the numpy maths twins, one pixel at a time. Slow; for tests and
for checking the shader, not for making images."""

from __future__ import annotations

import numpy as np

from . import raycast as rc
from .phase import ltsd_integral_local
from .polygon import form_factor, local_frame, to_local
from .scene import Scene
from .scene_pack import camera_ray
from .tables import load_ltsd


def airlight(scene: Scene, o, d, iv, N: int, g: float, params=None) -> np.ndarray:
    """sigma_s * trapezoid over N intervals of T(0,t) sum_l Le T(A) integral_A p (Algorithm 1)."""
    if iv[1] <= iv[0] or N < 1:
        return np.zeros(3)
    params = load_ltsd(scene.form).params(g) if params is None else params
    F = local_frame(-d)
    dt = (iv[1] - iv[0]) / N
    total = np.zeros(3)
    for light in scene.lights:
        s_sum = np.zeros(3)
        for s in range(N + 1):
            t = iv[0] + s * dt
            x = o + t * d
            if not rc.light_reaches(light, x):
                continue
            f = ltsd_integral_local((light.vertices - x) @ F.T, params, "affine")
            w = 0.5 if s in (0, N) else 1.0
            s_sum += w * f * rc.transmittance_ray(scene, iv, t) * rc.transmittance(scene, x, light.centroid)
        total += light.radiance * s_sum
    return scene.medium.sigma_s * dt * total


def surface_radiance_diffuse(scene: Scene, x, n, obj_id: int) -> np.ndarray:
    """Diffuse part of the surface term: albedo E(P) Le T(A) per light (SPEC §5)."""
    albedo = scene.objects[obj_id].material.albedo
    L = np.zeros(3)
    for light in scene.lights:
        if not rc.light_reaches(light, x):
            continue
        E = form_factor(to_local(light.vertices - x, n))
        L += light.radiance * albedo * E * rc.transmittance(scene, x, light.centroid)
    return L


def pixel(scene: Scene, px: int, py: int, *, width=None, height=None):
    """(air-light, hit) for pixel (px, py) counted from the top-left, as the shader sees it."""
    width, height = width or scene.width, height or scene.height
    o, d = camera_ray(scene, width, height, px, py)
    h = rc.ray_cast(scene, o, d)
    t_end = scene.medium.max_distance if h.kind == 0 else h.t
    iv = rc.medium_interval(scene, o, d, t_end)
    return airlight(scene, o, d, iv, scene.N, scene.g), h, o, d, iv
