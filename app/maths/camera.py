"""numpy twin of glsl/camera.glsl: the pinhole camera's ray through a pixel centre, from the
uniforms the renderer sets (ltsd.scene.pack.camera_uniforms)."""

from __future__ import annotations

import numpy as np

from ltsd.scene import Scene
from ltsd.scene.pack import camera_uniforms


def camera_ray(scene: Scene, width: int, height: int, px: float, py: float):
    """numpy twin of camera_ray (camera.glsl): (origin, direction) through pixel (px, py), py counted from the TOP."""
    cu = camera_uniforms(scene, width, height)
    fx, fy = px + 0.5, height - (py + 0.5)  # gl_FragCoord of that pixel's centre
    ndc = np.array([2 * fx / width - 1, 2 * fy / height - 1])
    aspect = width / height
    t = cu["u_tan_half_fov"]
    d = np.array(cu["u_cam_fwd"]) + ndc[0] * aspect * t * np.array(cu["u_cam_right"]) + ndc[1] * t * np.array(cu["u_cam_up"])
    return np.array(cu["u_cam_pos"]), d / np.linalg.norm(d)
