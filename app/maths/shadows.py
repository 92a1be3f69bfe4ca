"""numpy twin of glsl/shadows.glsl: the occluders of a light in a scene (SPEC §10).

Per pixel and light, the candidates (objects, and other lights: a light is opaque from both
sides) that can shadow some point of the ray's lit segment, or one surface point; per point,
their cones (ltsd.maths.visibility); per ray, the part of it that each can shadow
(candidate_span, shadow_spans) and per node the candidates whose parts hold it (candidates_at).
Candidate ids: object indices, and MAX_OBJECTS + j for light j.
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


def clip_to_separating_plane(m, off, V, o, d, span):
    """span narrowed to the part of the ray o + t d on the far side m.x <= off of the plane when
    the whole light V is on its near side (m.v >= off), else span (shadows.glsl)."""
    m = np.asarray(m, np.float64)
    if np.min(V @ m - off) < -1e-5 * (1.0 + abs(off)):
        return span
    a, b = float(m @ o - off), float(m @ d)
    if b > 0.0:
        return span[0], min(span[1], -a / b)
    if b < 0.0:
        return max(span[0], -a / b), span[1]
    return (span[1], span[0]) if a > 0.0 else span


def occluder_corners(scene, cid: int) -> np.ndarray:
    """The corners of candidate cid (a box, a rectangle, a light)."""
    if cid >= MAX_OBJECTS:
        return scene.lights[cid - MAX_OBJECTS].vertices
    obj = scene.objects[cid]
    c, _, E = object_extent(obj)
    signs = np.array([[1.0 if k & b else -1.0 for b in (1, 2, 4)] for k in range(8)])
    Y = c + signs @ E  # c + sum_i s_i axis_i (E's rows are the axes)
    return Y[:4] if obj.type == "rectangle" else Y


def separating_planes(scene, cid: int, l: int) -> list[tuple[np.ndarray, float]]:
    """The planes (m, off) that candidate_span tries for candidate cid of light l (shadows.glsl): a
    box's faces, a sphere's tangent plane facing the light's centre, a flat occluder's own plane
    both ways, and per light edge the plane through it that touches the occluder (its corners, or
    a sphere's tangent)."""
    light = scene.lights[l]
    if cid >= MAX_OBJECTS:
        other = scene.lights[cid - MAX_OBJECTS]
        w = float(other.normal @ other.vertices[0])
        out = [(other.normal, w), (-other.normal, -w)]
    else:
        obj = scene.objects[cid]
        p = obj.params
        if obj.type == "plane":
            return [(p["normal"], float(p["offset"])), (-p["normal"], -float(p["offset"]))]
        if obj.type == "sphere":
            m = light.centroid - p["center"]
            m = m / np.linalg.norm(m)
            out = [(m, float(m @ p["center"]) + float(p["radius"]))]
        elif obj.type == "rectangle":
            m = np.cross(p["u"], p["v"])
            m = m / np.linalg.norm(m)
            out = [(m, float(m @ p["center"])), (-m, -float(m @ p["center"]))]
        else:
            out = []
            for a in np.asarray(p["axes"], np.float64):
                e = float(np.linalg.norm(a))
                m = a / e
                out += [(m, float(m @ p["center"]) + e), (-m, e - float(m @ p["center"]))]
    sphere = cid < MAX_OBJECTS and scene.objects[cid].type == "sphere"
    V, nl = light.vertices, light.normal
    if sphere:
        c, r = scene.objects[cid].params["center"], float(scene.objects[cid].params["radius"])
        hc = float((c - V[0]) @ nl)
        h = np.array([hc - r, hc + r])
    else:
        Y = occluder_corners(scene, cid)
        h = (Y - V[0]) @ nl
    side = 1.0 if h.min() > 0.0 else (-1.0 if h.max() < 0.0 else 0.0)
    if side != 0.0:
        for i in range(len(V)):
            a, q = V[i], np.cross(nl, V[(i + 1) % len(V)] - V[i])
            if sphere:  # the plane's tangent: A + tau B = r |m|, |m|^2 = tau^2 + Q^2, the larger root
                A, B, Q2 = -float(q @ (c - a)), side * hc, float(q @ q)
                tau = (-A * B + r * np.sqrt(A * A + Q2 * (B * B - r * r))) / (B * B - r * r)
            else:
                tau = float(np.max(((Y - a) @ q) / (side * ((Y - a) @ nl))))
            m = tau * side * nl - q  # the occluder is on the far side m.(x - a) >= 0
            out.append((-m, -float(m @ a)))
    return out


def candidate_span(scene, l: int, cid: int, V, o, d, seg) -> tuple[float, float]:
    """The part of the ray segment seg that candidate cid of light l (vertices V) can shadow, or a
    superset (t0 >= t1: none): the part beyond all of its separating planes (shadows.glsl's
    candidate_span)."""
    span = tuple(seg)
    for m, off in separating_planes(scene, cid, l):
        span = clip_to_separating_plane(m, off, V, o, d, span)
    return span


def shadow_spans(scene, l: int, o, d, seg, cand) -> tuple[list[tuple[float, float]], tuple[float, float]]:
    """The spans of the candidates cand of light l on seg (candidate_span) and their hull, the part
    of seg that any of them can shadow (t0 >= t1: none; shadows.glsl's shadow_spans)."""
    V = scene.lights[l].vertices
    spans = [candidate_span(scene, l, cid, V, o, d, seg) for cid in cand]
    hull = (seg[1], seg[0])
    for span in spans:
        if span[0] < span[1]:
            hull = (min(hull[0], span[0]), max(hull[1], span[1]))
    return spans, hull


def candidates_at(t: float, cand, span) -> list[int]:
    """The candidates whose spans hold t: the only ones that can shadow the node x(t)
    (shadows.glsl's candidates_at)."""
    return [cid for cid, (t0, t1) in zip(cand, span) if t0 <= t <= t1]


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


def node_occluders(scene, l: int, o, d, t: float, F, cand, span):
    """The occluders of light l at the air-light node x(t) = o + t d, rotated into the frame F:
    among the ray's candidates cand, those whose spans hold t (candidates_at) and whose cones meet
    the light; None if one of them covers it (shadows.glsl's node_occluders)."""
    V, nl, wl, _ = _light_plane(scene.lights[l])
    x = np.asarray(o, np.float64) + t * np.asarray(d, np.float64)
    sgn = 1.0 if np.dot(nl, x) - wl < 0.0 else -1.0
    return scene_occluders(scene, l, x, F, candidates_at(t, cand, span), (V - x) @ np.asarray(F).T, sgn)
