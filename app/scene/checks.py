"""Domain checks of a scene beyond types and ranges (issue 8): light polygons planar, convex,
simple and robust to float32 rounding; rectangles and boxes large enough for float32 and boxes
ordered; the camera clear of lights and surfaces; the image size within the GL implementation's
limits; g within the LTSD table's range (clamped, with a warning).

The check_* functions up to check_camera_clearance run inside the schema's validators
(ltsd.scene.schema) and raise DomainError, which pydantic reports at the validated key; `at`
names a key below it. Their comparisons are written so that NaN fails them (`not d > tol`)."""

from __future__ import annotations

import math
import warnings

import numpy as np

from ltsd.scene.geometry import length, unit
from ltsd.scene.limits import CAMERA_CLEARANCE, F32_AREA_TOL, F32_HALF_EXTENT_MIN, MAX_IMAGE_DIM, MAX_OBJECTS, SHADOW_CANDIDATES_MAX
from ltsd.scene.validate import DomainError, GClampWarning, SceneError


def check_polygon(vertices: list) -> list:
    """A light's polygon (3 to MAX_LIGHT_VERTS points, already validated as coordinates) must be
    planar, convex, simple and survive float32 rounding. Returns it unchanged.

    The shape tests run on the polygon centred and divided by its size, so that every threshold
    is relative and no product of tiny or huge coordinates underflows or overflows."""
    P = np.array(vertices, dtype=float)
    C = P - P.mean(0)
    scale = float(np.abs(C).max())
    if not scale > 0:
        raise DomainError("polygon has zero area (collinear or repeated vertices)")
    Q = C / scale  # the polygon at unit size
    sv, basis = np.linalg.svd(Q)[1:]  # best-fit plane: normal = basis[2]
    if sv[1] <= 1e-9:
        raise DomainError("polygon has zero area (collinear or repeated vertices)")
    off = np.abs(Q @ basis[2]).max()
    if off > 1e-4:
        raise DomainError(f"polygon is not planar (a vertex is {off * scale:.3g} off its plane; "
                          "allowed 1e-4 of its size)")
    A = _area_vector(Q)  # right-hand-rule area vector: the emitting side
    if abs(A @ basis[2]) <= 1e-9:  # spans a plane, yet its parts' areas cancel (a bow tie)
        raise DomainError("polygon is self-intersecting (the signed areas of its parts cancel): "
                          "give vertices of a convex polygon in order")
    n = unit(A)
    k = len(Q)
    for i in range(k):
        e0, e1 = Q[(i + 1) % k] - Q[i], Q[(i + 2) % k] - Q[(i + 1) % k]
        if np.dot(np.cross(e0, e1), n) < -1e-9:
            raise DomainError(f"polygon is not convex (turns the other way at vertex {(i + 1) % k}); "
                              "give vertices of a convex polygon in order")
        if np.linalg.norm(e0) <= 1e-9:
            raise DomainError("repeated vertex (zero-length edge)", at=(i,))
    # Turning one way everywhere does not make a polygon convex: a star (pentagram) does too,
    # winding around its centre twice. The turning angles of a simple convex polygon sum to 2 pi.
    E = np.roll(Q, -1, axis=0) - Q
    E1 = np.roll(E, -1, axis=0)
    turn = np.arctan2(np.cross(E, E1) @ n, np.einsum("ij,ij->i", E, E1)).sum()
    winding = int(round(turn / (2 * np.pi)))
    if winding != 1:
        raise DomainError(f"polygon is self-intersecting (its outline winds around {winding} times; allowed 1): "
                          "give vertices of a convex polygon in order")
    check_float32(P)
    return vertices


def _area_vector(P) -> np.ndarray:
    E = P[1:] - P[0]
    return 0.5 * np.sum(np.cross(E[:-1], E[1:]), axis=0)


def check_float32(P, at=()) -> None:
    """The shader stores vertices as float32: refuse a light that this rounding distorts
    (a tiny light far from the world origin collapses to a sliver or a point), or whose area
    underflows to 0 even in float64 (a side of ~1e-160 or less)."""
    a64 = length(_area_vector(P))
    if not a64 > 0:
        span = float(np.ptp(P, axis=0).max())
        raise DomainError(f"light spanning {span:.3g} is too small: its area underflows to 0 in floating point "
                          "(allowed: an area > 0): enlarge it", at)
    a32 = length(_area_vector(P.astype(np.float32).astype(np.float64)))
    change = abs(a32 - a64) / a64
    if not change <= F32_AREA_TOL:  # (NaN-safe)
        size = np.sqrt(a64)
        dist = np.abs(P).max()
        raise DomainError(f"light of size {size:.3g} at distance {dist:.3g} from the world origin is too small "
                          f"for float32 vertices (its area changes by {100 * change:.2g}% when rounded; allowed "
                          f"{100 * F32_AREA_TOL:g}%): enlarge it or move the scene closer to the origin", at)


def check_half_extents(half, what: str, at=()) -> None:
    """The shader squares a rectangle's or a box's half-extents in float32 (dot(u, u),
    cross(u, v) in scene.glsl): refuse one whose square underflows there (and whose area or
    length the loader's own float64 geometry would round to 0 or NaN). `what`: the value as the
    message names it."""
    h = float(np.min(half))
    if not h >= F32_HALF_EXTENT_MIN:
        raise DomainError(f"{what} is too small: a half-extent of {h:.3g} underflows when the shader squares it in "
                          f"float32; allowed sizes of at least {2 * F32_HALF_EXTENT_MIN:.3g}", at)


def check_ordered(lo, hi, name: str, at=("max",)) -> None:
    """A box's max exceeds its min (`name`: how the message names min) in every component."""
    if np.any(np.array(hi) <= np.array(lo)):
        raise DomainError(f"must exceed {name} in every component ({name} = {list(lo)}, got {list(hi)})", at)


def _polygon_distance(P, x) -> float:
    """Distance from point x to the convex planar polygon P (filled), in 3-D."""
    n = unit(_area_vector(P))
    h = float(np.dot(x - P[0], n))
    foot = x - h * n
    E = np.roll(P, -1, axis=0) - P
    if np.all(np.cross(E, foot - P) @ n >= 0.0):
        return abs(h)
    EE = np.einsum("ij,ij->i", E, E)
    t = np.clip(np.divide(np.einsum("ij,ij->i", x - P, E), EE, out=np.zeros_like(EE), where=EE > 0), 0.0, 1.0)
    return float(np.linalg.norm(P + t[:, None] * E - x, axis=1).min())


def _surface_distance(obj, x) -> float:
    p = obj.params
    if obj.type == "plane":
        return abs(float(np.dot(p["normal"], x)) - p["offset"])
    if obj.type == "rectangle":
        return _polygon_distance(obj.corners, x)
    if obj.type == "sphere":
        return abs(float(np.linalg.norm(x - p["center"])) - p["radius"])
    axes = p["axes"]  # box: rows are half-extent vectors
    half = np.linalg.norm(axes, axis=1)
    q = np.abs((axes / half[:, None]) @ (x - p["center"])) - half
    outside = np.linalg.norm(np.maximum(q, 0.0))
    return float(outside if outside > 0 else -q.max())


def check_camera_clearance(position, light_polygons, objects, at=()) -> None:
    """The camera keeps CAMERA_CLEARANCE x (1 + |position|) from every light polygon and every
    object surface (objects: the schema's object tables, with `type`, `params` and a rectangle's
    `corners`). A distance that is NaN counts as too close: no check passes by NaN."""
    x = np.asarray(position, dtype=float)
    tol = CAMERA_CLEARANCE * (1.0 + float(np.abs(x).max()))
    for kind, items, dist in (("lights", light_polygons, lambda P: _polygon_distance(P, x)),
                              ("objects", objects, lambda o: _surface_distance(o, x))):
        for i, item in enumerate(items):
            d = dist(item)
            if not d > tol:
                what = "light" if kind == "lights" else f"surface of a {item.type}"
                raise DomainError(f"{x.tolist()} lies on {kind}[{i}] (the {what}, {d:.3g} away); allowed: at least "
                                  f"{tol:.3g} = {CAMERA_CLEARANCE:g} x (1 + |position|) from every light and surface "
                                  "(rays starting on a surface hit it or not by rounding)", at)


def check_image_size(scene, max_texture_size, max_viewport_dims, width=None, height=None) -> None:
    """Refuse an image the GL implementation cannot hold, before anything is allocated.

    The render target is one float texture of the image size, drawn with a viewport of that
    size: both GL_MAX_TEXTURE_SIZE and GL_MAX_VIEWPORT_DIMS bound it (see ltsd.gpu.context.describe)."""
    width = scene.width if width is None else width
    height = scene.height if height is None else height
    lim_w = lim_h = int(max_texture_size) if max_texture_size else MAX_IMAGE_DIM
    if max_viewport_dims:
        lim_w, lim_h = min(lim_w, int(max_viewport_dims[0])), min(lim_h, int(max_viewport_dims[1]))
    for key, value, lim in (("render.width", width, lim_w), ("render.height", height, lim_h)):
        if value > lim:
            raise SceneError(
                f"{scene.source}: {key}: {value} exceeds this OpenGL implementation's limit "
                f"(GL_MAX_TEXTURE_SIZE {max_texture_size}, GL_MAX_VIEWPORT_DIMS "
                f"{tuple(max_viewport_dims) if max_viewport_dims else '?'}); allowed [1, {lim}]")


def check_g_range(scene, g_max: float) -> bool:
    """Warn (GClampWarning) if |g| exceeds the LTSD table's g_max: the shader's table lookup
    clamps g to [-g_max, g_max]. Returns True if it clamps."""
    g = scene.medium.g
    if abs(g) <= g_max:
        return False
    warnings.warn(GClampWarning(
        f"{scene.source}: medium.g: {g:g} is beyond the LTSD table's range; allowed without clamping "
        f"[{-g_max:g}, {g_max:g}]: the LTSD lookup clamps it to {math.copysign(g_max, g):g} "
        f"(render.form = {scene.form!r})"), stacklevel=3)
    return True


def object_reach(obj, n) -> float:
    """How far object obj (not a plane) extends from its centre along the unit vector n."""
    p = obj.params
    if obj.type == "sphere":
        return float(p["radius"])
    axes = p["axes"] if obj.type == "box" else np.array([p["u"], p["v"]])
    return float(np.sum(np.abs(axes @ n)))


def may_occlude(scene, l: int, cid: int) -> bool:
    """Can candidate cid (an object index, or MAX_OBJECTS + a light index) shadow light l at all?
    Not a box, sphere or rectangle wholly behind a one-sided light, nor another light behind it or
    in its plane. check_analytic_shadows counts the others; numpy twin of shadows.glsl's
    may_occlude (ltsd.maths.shadows imports it from here)."""
    light = scene.lights[l]
    n = light.normal
    w = float(n @ light.centroid)
    if cid >= MAX_OBJECTS:
        j = cid - MAX_OBJECTS
        d = scene.lights[j].vertices @ n - w
        return bool(j != l and (light.two_sided or d.max() > 0.0) and np.abs(d).max() > 1e-5 * (1.0 + abs(w)))
    obj = scene.objects[cid]
    return bool(obj.type == "plane" or light.two_sided or float(n @ obj.params["center"]) - w + object_reach(obj, n) > 0.0)


def check_analytic_shadows(scene) -> int:
    """render.shadows = "analytic" (SPEC §10): every box and sphere lies on one side of each
    light's plane (the pass does not clip them there; rectangles and lights it clips), and no
    light has more than SHADOW_CANDIDATES_MAX possible occluders (objects and other lights not
    wholly behind a one-sided light or on its plane). Returns the most any light has: the pass's
    SHADOW_CANDIDATES, at least 1. Raises SceneError naming the objects and the limit."""
    most = 1
    for l, light in enumerate(scene.lights):
        n = light.normal
        w = float(n @ light.centroid)
        for i, obj in enumerate(scene.objects):
            if obj.type in ("box", "sphere"):
                h, reach = float(n @ obj.params["center"]) - w, object_reach(obj, n)
                if abs(h) < reach * (1.0 - 1e-6):
                    raise SceneError(f"{scene.source}: objects[{i}] ({obj.type}) crosses the plane of lights[{l}]; "
                                     "analytic shadows (render.shadows = \"analytic\") need every box and sphere on one "
                                     "side of each light's plane (move it, or make the light smaller)")
        ids = list(range(len(scene.objects))) + [MAX_OBJECTS + j for j in range(len(scene.lights))]
        most = max(most, int(sum(bool(may_occlude(scene, l, cid)) for cid in ids)))
    if most > SHADOW_CANDIDATES_MAX:
        raise SceneError(f"{scene.source}: analytic shadows (render.shadows = \"analytic\"): a light has {most} possible "
                         f"occluders (objects and other lights in front of it); at most {SHADOW_CANDIDATES_MAX} "
                         "(SHADOW_CANDIDATES_MAX)")
    return most
