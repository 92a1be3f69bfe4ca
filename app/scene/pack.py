"""Scene -> the std140 `SceneBlock` of glsl/scene.glsl (one uniform buffer), and camera uniforms."""

from __future__ import annotations

import numpy as np

from ltsd.scene.limits import MAX_LIGHT_VERTS, MAX_LIGHTS, MAX_OBJECTS, OBJECT_TYPES
from ltsd.scene.model import Scene

# vec4 counts of each member of SceneBlock, in order (std140: vec4 arrays have a 16-byte stride)
LAYOUT = [
    ("light_v", MAX_LIGHTS * MAX_LIGHT_VERTS),
    ("light_radiance", MAX_LIGHTS),
    ("light_centroid", MAX_LIGHTS),
    ("light_normal", MAX_LIGHTS),
    ("light_info", MAX_LIGHTS),
    ("obj", MAX_OBJECTS * 5),
    ("mat", MAX_OBJECTS * 2),
    ("sigma_s", 1),
    ("sigma_a", 1),
    ("box_min", 1),
    ("box_max", 1),
    ("counts", 1),
]


def pack_scene_block(scene: Scene) -> bytes:
    parts = {name: np.zeros((count, 4), np.float32) for name, count in LAYOUT}
    for i, light in enumerate(scene.lights):
        V = light.vertices
        # padded by repeating the last vertex: degenerate edges (scene.glsl, LIGHT_NV)
        parts["light_v"][i * MAX_LIGHT_VERTS: (i + 1) * MAX_LIGHT_VERTS, :3] = V[np.minimum(np.arange(MAX_LIGHT_VERTS), len(V) - 1)]
        parts["light_radiance"][i] = [*light.radiance, len(V)]
        parts["light_centroid"][i] = [*light.centroid, 1.0 if light.two_sided else 0.0]
        n = light.normal
        parts["light_normal"][i] = [*n, float(np.dot(n, V.mean(axis=0)))]
        parts["light_info"][i, 0] = np.linalg.norm(V - V.mean(axis=0), axis=1).max()
    for i, obj in enumerate(scene.objects):
        rows = np.zeros((5, 4))
        rows[0, 0] = OBJECT_TYPES.index(obj.type)
        p = obj.params
        if obj.type == "plane":
            rows[1] = [*p["normal"], p["offset"]]
        elif obj.type == "rectangle":
            rows[1, :3], rows[2, :3], rows[3, :3] = p["center"], p["u"], p["v"]
        elif obj.type == "box":
            rows[1, :3] = p["center"]
            rows[2:5, :3] = p["axes"]
        else:
            rows[1] = [*p["center"], p["radius"]]
        parts["obj"][i * 5:(i + 1) * 5] = rows
        m = obj.material
        parts["mat"][2 * i] = [*m.albedo, m.roughness]
        parts["mat"][2 * i + 1, :3] = m.f0
    med = scene.medium
    parts["sigma_s"][0, :3] = med.sigma_s
    parts["sigma_a"][0, :3] = med.sigma_a
    if med.bounded:
        parts["box_min"][0] = [*med.box_min, 1.0]
        parts["box_max"][0, :3] = med.box_max
    parts["box_max"][0, 3] = med.max_distance
    parts["counts"][0, :2] = [len(scene.lights), len(scene.objects)]
    return b"".join(parts[name].tobytes() for name, _ in LAYOUT)


def camera_uniforms(scene: Scene, width: int, height: int) -> dict:
    r, u, f = scene.camera.basis()
    return {
        "u_cam_pos": tuple(scene.camera.position),
        "u_cam_right": tuple(r),
        "u_cam_up": tuple(u),
        "u_cam_fwd": tuple(f),
        "u_tan_half_fov": float(np.tan(np.radians(scene.camera.fov) / 2)),
        "u_resolution": (float(width), float(height)),
    }
