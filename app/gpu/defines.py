"""Compile-time constants of the LTSD pass (SPEC §9): what `Renderer.ltsd_defines` and the web
page (ltsd.web, ltsd.js) add to glsl/ltsd_main.frag for a scene. One definition for both."""

from __future__ import annotations

import numpy as np

from ltsd.maths.light_transmittance import fan_fine
from ltsd.scene import LIGHT_TRANSMITTANCE, NODES, OBJECT_TYPES, Scene, accuracy_options, uses_peak_table
from ltsd.scene.checks import check_analytic_shadows


def pass_defines(scene: Scene, peak_table, nodes: str | None = None, light_T: str | None = None,
                 peak: str | None = None) -> dict:
    """Compile-time constants of the LTSD pass for `scene` (SPEC §9: llvmpipe pays for
    untaken branches on uniforms, and loops with runtime bounds index arrays at run time):
    the accuracy switches, which hemisphere's second peak lobe is non-zero at this g, and
    the light vertex count (lights with fewer vertices are padded by repeating their last
    vertex, so the extra edges are degenerate and add exactly 0), whether the medium is
    bounded and whether sigma_t is grey (one exp per transmittance instead of three), the
    light count and the object types (each object intersected by its own primitive only);
    the air-light loop unrolled over the lights with each one's own vertex count; analytic
    shadows, the most occluders a light can have (scene.checks.check_analytic_shadows) and their
    kinds. The web page (ltsd.web, ltsd.js) follows the same rules."""
    nodes, light_T, peak = accuracy_options(scene, nodes, light_T, peak)
    lobe2 = 0
    if uses_peak_table(scene, peak):
        _, second = peak_table.params(scene.g)  # as ltsd_peak_fetch interpolates it
        lobe2 = (1 if second[0, 1] != 0.0 else 0) + (2 if second[1, 1] != 0.0 else 0)
    nv = max((len(light.vertices) for light in scene.lights), default=3)
    analytic = scene.shadows == "analytic"  # SPEC §10; "ratio" corrects the unshadowed image outside the pass
    st = np.float32(scene.medium.sigma_s) + np.float32(scene.medium.sigma_a)  # as the shader sums them
    return {"LTSD_NODES": NODES.index(nodes), "LTSD_LIGHT_T": LIGHT_TRANSMITTANCE.index(light_T),
            "LTSD_PEAK": int(uses_peak_table(scene, peak)), "LTSD_LOBE2": lobe2, "LIGHT_NV": nv, "POLY_MAX": nv + 1,
            "MEDIUM_BOUNDED": int(scene.medium.bounded), "MEDIUM_GREY": int(st[0] == st[1] == st[2]),
            "LIGHT_COUNT": len(scene.lights),
            "LTSD_FAN_FINE": sum(1 << i for i, light in enumerate(scene.lights) if fan_fine(scene, light)),
            "AIRLIGHT_LIGHTS": " ".join(f"AIRLIGHT_LIGHT({i}, {len(light.vertices)})" for i, light in enumerate(scene.lights)),
            "OBJECT_TYPES": ", ".join(str(OBJECT_TYPES.index(o.type)) for o in scene.objects) + (", -1" if scene.objects else "-1"),
            "SHADOWS": int(analytic), "GAUSS_CUTS": 1 if analytic else 0, "SHADOW_CANDIDATES": check_analytic_shadows(scene) if analytic else 1,
            "OCCLUDER_KINDS": occluder_kinds(scene)}


def occluder_kinds(scene: Scene) -> int:
    """shadows.glsl's OCCLUDER_KINDS: bit t for the object type OBJECT_TYPES[t] in the scene, bit
    len(OBJECT_TYPES) when a light has other lights to cast shadows (only these kinds compile)."""
    bits = sum(1 << OBJECT_TYPES.index(t) for t in {o.type for o in scene.objects})
    return bits | (1 << len(OBJECT_TYPES) if len(scene.lights) > 1 else 0)
