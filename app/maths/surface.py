"""numpy twin of glsl/surface.glsl: the surface term of Algorithm 1, sum over the lights of
Le T(A) ltc_shade (diffuse + GGX LTC)."""

from __future__ import annotations

import numpy as np

from ltsd.maths import raycast as rc
from ltsd.maths.light_transmittance import light_transmittance_T
from ltsd.maths.ltc import ltc_shade
from ltsd.scene import Scene


def surface_radiance(scene: Scene, x, n, v, obj_id: int, light_T=None) -> np.ndarray:
    """Surface term of Algorithm 1: sum_l Le T(A) ltc_shade (diffuse + GGX LTC), surface.glsl's twin
    (T(A) by the rule light_T, the fan rule cosine-weighted about the normal n)."""
    light_T = scene.light_T if light_T is None else light_T
    m = scene.objects[obj_id].material
    L = np.zeros(3)
    for light in scene.lights:
        if not rc.light_reaches(light, x):
            continue
        f = ltc_shade(light.vertices - x, n, v, m.albedo, m.roughness, m.f0, True)
        L += light.radiance * f * light_transmittance_T(scene, light, x, n, 0.0, "cosine", rule=light_T)
    return L
