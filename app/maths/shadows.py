"""numpy twin of glsl/shadows.glsl: the occluders of a light in a scene (SPEC §10).

Per pixel and light, the candidates (objects, and other lights: a light is opaque from both
sides) that can shadow some point of the ray's lit segment, or one surface point; per point,
their cones (ltsd.maths.visibility). Candidate ids: object indices, and MAX_OBJECTS + j for light j.
"""

from __future__ import annotations

import numpy as np

from ltsd.maths import visibility as vz
from ltsd.scene.checks import may_occlude  # shadows.glsl's may_occlude, beside the check that counts it
from ltsd.scene.limits import MAX_OBJECTS


def _light_plane(light):
    V = light.vertices
    return V, light.normal, float(np.dot(light.normal, V.mean(axis=0))), light.centroid


def _light_radius(light) -> float:
    return float(np.linalg.norm(light.vertices - light.vertices.mean(axis=0), axis=1).max())


def object_extent(obj) -> tuple[np.ndarray, float, np.ndarray]:
    """A box, sphere or rectangle as c + E u + r w, |u_k| <= 1, |w| <= 1 (vz.may_shadow): a box by
    its half-extent vectors, a rectangle by its two, a sphere by its radius."""
    p = obj.params
    if obj.type == "sphere":
        return p["center"], float(p["radius"]), np.zeros((3, 3))
    if obj.type == "rectangle":
        return p["center"], 0.0, np.array([p["u"], p["v"], np.zeros(3)])
    return p["center"], 0.0, np.asarray(p["axes"], np.float64)


def shadow_candidates(scene, l: int, p0, p1, self_obj: int = -1) -> list[int]:
    """The candidates that may shadow light l from some point of the segment p0 p1 (p0 = p1: a
    surface point on object self_obj, which cannot shadow itself)."""
    V, nl, wl, cl = _light_plane(scene.lights[l])
    out = []
    for i, obj in enumerate(scene.objects):
        if not may_occlude(scene, l, i):
            continue
        if obj.type == "plane":
            ok = vz.plane_may_shadow(obj.params["normal"], obj.params["offset"], V, p0, p1)
        else:
            ok = vz.may_shadow(*object_extent(obj), V, nl, wl, cl, p0, p1)
        if ok and i != self_obj:
            out.append(i)
    for j, other in enumerate(scene.lights):
        if may_occlude(scene, l, MAX_OBJECTS + j) and vz.may_shadow(other.centroid, _light_radius(other), np.zeros((3, 3)), V, nl, wl, cl, p0, p1):
            out.append(MAX_OBJECTS + j)
    return out


def scene_occluder(scene, cid: int, l: int, x) -> vz.Occluder:
    """The cone of candidate cid seen from x, for light l (world orientation, relative to x);
    none where it cannot shadow x (outside the hull of x and the light, or a box or sphere
    wholly beyond the light's plane)."""
    V, nl, wl, cl = _light_plane(scene.lights[l])
    side = 1.0 if np.dot(nl, x) - wl > 0.0 else -1.0
    none = vz._occluder([])
    if cid >= MAX_OBJECTS:
        other = scene.lights[cid - MAX_OBJECTS]
        if not vz.may_shadow(other.centroid, _light_radius(other), np.zeros((3, 3)), V, nl, wl, cl, x, x):
            return none
        return vz.polygon_occluder(x, other.vertices, nl, wl)
    obj = scene.objects[cid]
    p = obj.params
    if obj.type == "plane":
        return vz.plane_occluder(x, p["normal"], p["offset"], V)
    if not vz.may_shadow(*object_extent(obj), V, nl, wl, cl, x, x):
        return none
    hc = side * (np.dot(nl, p["center"]) - wl)
    if obj.type == "sphere":
        return none if hc + p["radius"] < 0.0 else vz.sphere_occluder(x, p["center"], p["radius"])
    if obj.type == "box":
        reach = float(np.sum(np.abs(p["axes"] @ nl)))
        return none if hc + reach < 0.0 else vz.box_occluder(x, p["center"], p["axes"])
    c, u, v = p["center"], p["u"], p["v"]
    return vz.polygon_occluder(x, np.array([c - u - v, c + u - v, c + u + v, c - u + v]), nl, wl)


def scene_occluders(scene, l: int, x, F, cand, P, sgn):
    """The occluders of light l at x, rotated into the frame F (rows), among the candidates cand:
    those whose cone meets the light P (relative to x, in F; sgn = the sign of its plane's
    distance); None if one of them covers the whole light (vz.cone_overlap)."""
    out = []
    for cid in cand:
        occ = scene_occluder(scene, cid, l, x)
        if not occ.on.any():
            continue
        occ = occ.rotated(F)
        overlap = vz.cone_overlap(occ, P, sgn)
        if overlap == vz.VIS_COVERS:
            return None
        if overlap == vz.VIS_PARTIAL:
            out.append(occ)
    return out
