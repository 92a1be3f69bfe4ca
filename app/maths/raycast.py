"""numpy twins of glsl/scene.glsl (ray casting, light facing) and glsl/medium.glsl (extent,
transmittance), for one ray at a time. Used by the tests and the numpy reference renderer."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ltsd.scene import Scene


@dataclass
class Hit:
    t: float
    n: np.ndarray | None = None
    kind: int = 0  # 0 none, 1 object, 2 light
    id: int = -1


def _hit_plane(n, off, o, d):
    dn = np.dot(n, d)
    return (off - np.dot(n, o)) / dn if dn != 0 else -1.0


def _hit_box(c, axes, o, d):
    tn, tf = -1e30, 1e30
    nn = nf = None
    for a in axes:
        e = a / np.dot(a, a)
        oi, di = np.dot(o - c, e), np.dot(d, e)
        if di == 0:
            if abs(oi) > 1:
                return None
            continue
        t0, t1 = (-1 - oi) / di, (1 - oi) / di
        ax = a / np.linalg.norm(a)
        n0 = -ax * np.sign(di)
        if t0 > t1:
            t0, t1 = t1, t0
        if t0 > tn:
            tn, nn = t0, n0
        if t1 < tf:
            tf, nf = t1, -n0
    if tn > tf or tf <= 0:
        return None
    return (tn, nn) if tn > 0 else (tf, -nf)


def _hit_sphere(c, r, o, d):
    oc = o - c
    b = np.dot(oc, d)
    q = np.dot(oc, oc) - r * r
    disc = b * b - q
    if disc < 0:
        return None
    s = np.sqrt(disc)
    t0, t1 = sorted([-b - s, -b + s])
    t = t0 if t0 > 0 else t1
    if t <= 0:
        return None
    n = (o + t * d - c) / r
    return t, (-n if np.dot(n, d) > 0 else n)


def hit_object(obj, o, d):
    p = obj.params
    if obj.type == "sphere":
        return _hit_sphere(p["center"], p["radius"], o, d)
    if obj.type == "box":
        return _hit_box(p["center"], p["axes"], o, d)
    if obj.type == "plane":
        n = p["normal"]
        t = _hit_plane(n, p["offset"], o, d)
    else:
        u, v = p["u"], p["v"]
        n = np.cross(u, v)
        n /= np.linalg.norm(n)
        t = _hit_plane(n, np.dot(n, p["center"]), o, d)
        if t > 0:
            q = o + t * d - p["center"]
            if abs(np.dot(q, u)) > np.dot(u, u) or abs(np.dot(q, v)) > np.dot(v, v):
                return None
    if t <= 0:
        return None
    return t, (-n if np.dot(n, d) > 0 else n)


def hit_light(light, o, d):
    n = light.normal
    V = light.vertices
    t = _hit_plane(n, np.dot(n, V.mean(0)), o, d)
    if t <= 0:
        return None
    x = o + t * d
    k = len(V)
    for i in range(k):
        if np.dot(np.cross(V[(i + 1) % k] - V[i], x - V[i]), n) < 0:
            return None
    return t


def ray_cast(scene: Scene, o, d, t_min=0.0, t_max=1e30) -> Hit:
    h = Hit(t_max)
    for i, obj in enumerate(scene.objects):
        r = hit_object(obj, o, d)
        if r is not None and t_min < r[0] < h.t:
            h = Hit(r[0], r[1], 1, i)
    for i, light in enumerate(scene.lights):
        t = hit_light(light, o, d)
        if t is not None and t_min < t < h.t:
            h = Hit(t, light.normal, 2, i)
    return h


def light_reaches(light, x):
    """One-sided lights emit toward their normal; points within rounding of the plane don't count.
    x: a point (a bool comes back) or points (..., 3) (a bool array)."""
    n = light.normal
    w = np.dot(n, light.vertices.mean(0))
    x = np.asarray(x, np.float64)
    r = np.logical_or(light.two_sided, x @ n - w > 1e-5 * (1.0 + abs(w)))
    return bool(r) if r.ndim == 0 else np.broadcast_to(r, x.shape[:-1])


def medium_interval(scene: Scene, o, d, t_end):
    m = scene.medium
    if not m.bounded:
        return 0.0, min(t_end, m.max_distance)  # the unbounded fog reaches max_distance
    lo, hi = [], []
    for i in range(3):
        if d[i] == 0:
            inside = m.box_min[i] <= o[i] <= m.box_max[i]
            lo.append(-1e30 if inside else 1e30)
            hi.append(1e30 if inside else -1e30)
        else:
            ta, tb = (m.box_min[i] - o[i]) / d[i], (m.box_max[i] - o[i]) / d[i]
            lo.append(min(ta, tb))
            hi.append(max(ta, tb))
    return max(max(lo), 0.0), min(min(hi), t_end)


def medium_length(scene: Scene, a, b) -> float:
    L = np.linalg.norm(b - a)
    if L == 0:
        return 0.0
    if not scene.medium.bounded:
        return L
    t0, t1 = medium_interval(scene, a, (b - a) / L, L)
    return max(t1 - t0, 0.0)


def transmittance(scene: Scene, a, b) -> np.ndarray:
    return np.exp(-scene.medium.sigma_t * medium_length(scene, a, b))


def transmittance_ray(scene: Scene, iv, t) -> np.ndarray:
    return np.exp(-scene.medium.sigma_t * max(min(t, iv[1]) - iv[0], 0.0))
