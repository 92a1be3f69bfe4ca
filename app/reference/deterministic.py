"""Deterministic whole-image reference of the unshadowed single-scattering image (SPEC §1):

    L = sigma_s integral_ray T(0, t) sum_l Le_l integral_{A_l} p(mu) T(x, y) d omega dt
        + T(0, t_s) (sum_l Le_l integral_{A_l} f_r cos T(x_s, y) d omega   or   Le of a light seen)

the quantity LTSD approximates, without Monte Carlo noise. Vectorised over each pixel's ray nodes;
pixels in parallel processes. Independent of the GLSL code and of its numpy twins: only the
scene, the camera ray (ltsd.maths.camera.camera_ray), the ray cast (ltsd.maths.raycast), the HG
formula and the BRDF (ltsd.maths.brdf, itself checked against MC) are shared.

- Along the ray, per light: composite Gauss-Legendre in the equiangular angle about the ray's
  point closest to the light polygon (t = t* + D tan theta, which flattens the 1/r^2 falloff and
  concentrates nodes where the light is near), in pieces split where the ray crosses the light's
  plane (a one-sided light switches on or off there).
- Over the light, per node: the polar rule (ltsd.reference.polar_rule) about the HG peak
  direction, graded toward it by the lobe's width 1 - |g| (a g = 0.9 lobe looking into a light is
  resolved), with the exact transmittance along every direction (the box medium's chord), or
  Algorithm 1's T(A) = T(x, centroid) with `centroid=True`.
- Surfaces: the light clipped to the surface's upper half-space, the polar rule about the mirror
  direction graded by the GGX width, the BRDF of SPEC §5 and the exact transmittance.

Its accuracy is measured, not assumed: `Orders.refined()` doubles every order, and
tests/reference/test_deterministic.py checks that both runs agree (and that the image agrees
with the converged MC within its standard error).

Shadows (`shadows=True`, SPEC §10's ground truth): every direction of both light rules (the
air-light nodes' and the surface points') is weighted by the visibility V(x, y) of the light
point y it aims at, by ltsd.reference.quadrature.visible (shadow rays against every object and
every light, a light's back opaque: the MC's convention). V is a step inside the light, which
the polar rule resolves only by its node density (the error falls about as 1 / order, not
spectrally): `SHADOW_ORDERS` are the orders measured for it (docs/accuracy_refs/
deterministic_shadowed/refinement.json, tests/reference/test_deterministic_shadowed.py).
"""

from __future__ import annotations

import hashlib
import json
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np
from numpy.polynomial.legendre import leggauss

from ltsd.maths import raycast as rc
from ltsd.errors import UserError
from ltsd.image import atomic_write
from ltsd.maths.brdf import brdf_cos, ggx_alpha
from ltsd.maths.phase import hg
from ltsd.maths.polygon import local_frame
from ltsd.reference.polar_rule import polar_grade, polar_rule
from ltsd.reference.quadrature import distance_to_polygon, medium_lengths, visible
from ltsd.scene import Scene
from ltsd.maths.camera import camera_ray


@dataclass(frozen=True)
class Orders:
    """Quadrature orders (node counts) of the reference; refined() doubles each of them."""
    ray_panels: int = 12        # Gauss panels per ray piece (pieces: split at the light's plane)
    ray_order: int = 8          # nodes per ray panel
    phi_order: int = 3          # nodes per azimuth panel of the polar rule (2n pieces x graded panels)
    theta_order: int = 8        # polar nodes per azimuth node
    surface_phi_order: int = 6
    surface_theta_order: int = 16
    phi_panels: int = 4         # equal azimuth panels per piece between vertex azimuths, plus
    grade_levels: int = 2       # panels graded toward the vertex azimuths down to 0.5 x 10^-levels

    def refined(self) -> "Orders":
        return Orders(**{f.name: 2 * getattr(self, f.name) for f in fields(self)})


# The shadowed reference's orders: V(x, y) is a step inside the light, which the polar rule
# integrates only to about 1 / order (not spectrally), so the light rules are finer than
# Orders()'s; the ray rule is not (measured on shafts' shafts, docs/accuracy.md: the air-light's
# light-rule error falls 3.5e-3 -> 1.0e-3 from Orders()'s (3, 8) to (6, 16), the surfaces'
# 1e-2 -> 2e-4 from (6, 16) to (12, 128); the refinement check:
# docs/accuracy_refs/deterministic_shadowed/refinement.json).
SHADOW_ORDERS = Orders(phi_order=6, theta_order=16, surface_phi_order=12, surface_theta_order=128)


# --------------------------------------------------------------------------- geometry helpers

def clip_to_halfspace(P, x, n):
    """Sutherland-Hodgman clip of the convex polygon P (k, 3) to {y: (y - x).n >= 0}."""
    s = (P - x) @ n
    out = []
    k = len(P)
    for i in range(k):
        j = (i + 1) % k
        if s[i] >= 0.0:
            out.append(P[i])
        if (s[i] >= 0.0) != (s[j] >= 0.0):
            out.append(P[i] + (s[i] / (s[i] - s[j])) * (P[j] - P[i]))
    return np.array(out)


VIS_CHUNK = 1 << 16  # shadow rays per vectorised visibility call (bounds the temporaries)


def plane_distances(light, X, omega, valid):
    """Distance from the points X (K, 3) along the directions omega (K, M, 3) to the light's
    plane (0 where not valid): (K, M)."""
    sd = (light.vertices[0] - X) @ light.normal  # signed distance to the light's plane
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(valid, sd[:, None] / (omega @ light.normal), 0.0)


def _bounds(item):
    """(centre, radius) of a bounding sphere of an object or a light; None for a plane."""
    if hasattr(item, "vertices"):  # a light
        c = item.vertices.mean(0)
        return c, float(np.max(np.linalg.norm(item.vertices - c, axis=1)))
    p = item.params
    if item.type == "plane":
        return None
    if item.type == "sphere":
        return p["center"], float(p["radius"])
    if item.type == "box":
        return p["center"], float(np.sqrt(np.sum(p["axes"] ** 2)))
    return p["center"], float(np.sqrt(p["u"] @ p["u"] + p["v"] @ p["v"]))  # rectangle


def occluder_candidates(scene: Scene, light, X):
    """(K, objects + lights) bool: may the item block a segment from x_k to a point of `light`?
    A cull only (the shadow rays decide): False where the item's bounding sphere misses the
    cone from x_k over the light's bounding sphere (every such segment lies within the light's
    radius of the segment x_k -> its centre), or a plane has x_k and the whole light strictly on
    one side; the light itself never blocks its own points (they end the segment)."""
    cl, rl = _bounds(light)
    cols = []
    for item in [*scene.objects, *scene.lights]:
        if item is light:
            cols.append(np.zeros(len(X), bool))
            continue
        b = _bounds(item)
        if b is None:  # a plane
            n, off = item.params["normal"], item.params["offset"]
            sv, sx = light.vertices @ n - off, X @ n - off
            cols.append(~(((sv > 0).all() & (sx > 0)) | ((sv < 0).all() & (sx < 0))))
            continue
        c, rc_ = b
        e = cl - X
        u = np.clip(np.einsum("ki,ki->k", c - X, e) / np.maximum(np.einsum("ki,ki->k", e, e), 1e-300), 0.0, 1.0)
        dist = np.linalg.norm(X + u[:, None] * e - c, axis=1)
        cols.append(dist <= (rc_ + rl) * (1.0 + 1e-9) + 1e-9)
    return np.stack(cols, 1)


def visibility_toward_light(scene: Scene, light, X, omega, valid):
    """V(x_k, y_km) (K, M) float: 1 where the light point y_km = x_k + r omega_km (on the light's
    plane) is seen from x_k, by quadrature.visible's shadow rays (against the items
    occluder_candidates leaves for x_k: the others cannot be hit); 0 where not valid."""
    from types import SimpleNamespace

    r = np.abs(plane_distances(light, X, omega, valid))
    V = valid.astype(np.float64)
    items = [*scene.objects, *scene.lights]
    cand = occluder_candidates(scene, light, X)
    n_obj = len(scene.objects)
    for mask in np.unique(cand, axis=0):
        if not mask.any():
            continue  # nothing can block: V = 1 where valid
        sub = SimpleNamespace(objects=[it for it, on in zip(items[:n_obj], mask[:n_obj]) if on],
                              lights=[it for it, on in zip(items[n_obj:], mask[n_obj:]) if on])
        k, m = np.nonzero(valid & np.all(cand == mask, 1)[:, None])
        for i in range(0, len(k), VIS_CHUNK):
            kk, mm = k[i:i + VIS_CHUNK], m[i:i + VIS_CHUNK]
            V[kk, mm] = visible(sub, X[kk], X[kk] + r[kk, mm, None] * omega[kk, mm])
    return V


# --------------------------------------------------------------------------- the air-light

def ray_nodes(light, o, d, t0, t1, orders: Orders):
    """(t, weight) Gauss nodes on [t0, t1] for one light.

    The in-scattered light falls off as 1/r^2 far from the light and saturates within about its
    size, so the panels are uniform in the equiangular angle theta = atan((t - t*) / D) about the
    ray's point t* closest to the polygon, with D = max(that distance, size / 2); panels are
    added graded geometrically toward t* down to the closest distance (a ray passing just beside an
    edge sees the light change on that scale) and toward where a ray close under the light passes
    its outline, and the ray is split where it crosses the light's plane (a one-sided light
    switches on or off there)."""
    V = light.vertices
    size = float(np.max(np.linalg.norm(V - V.mean(0), axis=1)))
    ts = np.linspace(t0, t1, 129)
    dist = distance_to_polygon(o + ts[:, None] * d, V)
    k = int(np.argmin(dist))
    fine = np.linspace(ts[max(k - 1, 0)], ts[min(k + 1, 128)], 65)  # one refinement of the bracket
    dfine = distance_to_polygon(o + fine[:, None] * d, V)
    t_star, d_min = float(fine[np.argmin(dfine)]), float(dfine.min())
    D = max(d_min, 0.5 * size)
    th0, th1 = np.arctan2(t0 - t_star, D), np.arctan2(t1 - t_star, D)
    br = list(np.linspace(th0, th1, orders.ray_panels + 1))
    s = 0.5 * size
    while s > max(d_min, 1e-6 * size):
        br += [np.arctan2(s, D), -np.arctan2(s, D)]
        s *= 0.25
    dn = float(d @ light.normal)
    if dn != 0.0:
        tp = float(light.normal @ (V[0] - o)) / dn
        if t0 < tp < t1:
            br.append(np.arctan2(tp - t_star, D))
    # a ray passing close under the light (within a quarter of its radius of the plane) sees it
    # switch on and off where its projection on the plane crosses the outline: breaks there,
    # graded geometrically from the height h at the crossing
    for tb in outline_crossings(light, o, d):
        hb = abs(float(light.normal @ (o + tb * d - V[0])))
        if t0 < tb < t1 and hb < 0.25 * size:
            br.append(np.arctan2(tb - t_star, D))
            s = max(hb, 1e-6 * size)
            while s < size:
                br += [np.arctan2(tb + s - t_star, D), np.arctan2(tb - s - t_star, D)]
                s *= 4.0
    edges = np.unique(np.clip(br, th0, th1))
    xg, wg = leggauss(orders.ray_order)
    h = np.diff(edges)
    th = (0.5 * (edges[1:] + edges[:-1]))[:, None] + 0.5 * h[:, None] * xg
    return (t_star + D * np.tan(th)).ravel(), (0.5 * h[:, None] * wg * D / np.cos(th) ** 2).ravel()


def outline_crossings(light, o, d):
    """The ray parameters where the ray's projection on the light's plane crosses its outline."""
    V, n = light.vertices, light.normal
    out = []
    for i in range(len(V)):
        a, b = V[i], V[(i + 1) % len(V)]
        m = np.cross(n, b - a)  # the edge's in-plane normal: the crossing solves (o + t d - a).m = 0
        dm = float(d @ m)
        if dm == 0.0:
            continue
        t = float((a - o) @ m) / dm
        y = o + t * d - n * float(n @ (o + t * d - a))  # its projection on the plane
        u = float((y - a) @ (b - a)) / float((b - a) @ (b - a))
        if 0.0 <= u <= 1.0:
            out.append(t)
    return out


def inscatter(scene: Scene, light, X, d, orders: Orders, shadows: bool = False):
    """integral_A p(mu) T(x, y) [V(x, y)] d omega at the points X (K, 3) for the ray direction d:
    RGB (2, K, 3), [0] with the exact transmittance of every direction, [1] with Algorithm 1's
    T(x, centroid); with shadows, every direction weighted by its visibility."""
    g = scene.medium.g
    axis = d if g >= 0.0 else -d  # the HG peak: mu = wi.d
    F = local_frame(axis)
    ok = rc.light_reaches(light, X)
    out = np.zeros((2, len(X), 3))
    if not ok.any():
        return out
    Xk = X[ok]
    Q = (light.vertices[None] - Xk[:, None]) @ F.T
    omega_l, w = polar_rule(Q, max(1.0 - abs(g), 1e-3), orders.phi_order, orders.theta_order,
                            polar_grade(orders.grade_levels, orders.phi_panels))
    pw = hg(omega_l[..., 2], abs(g)) * w  # (K, M)
    omega = omega_l @ F
    if shadows:
        pw = pw * visibility_toward_light(scene, light, Xk, omega, w != 0.0)
    T = transmittance_toward_light(scene, light, Xk, omega, w != 0.0)
    out[0, ok] = np.einsum("km,kmc->kc", pw, T) if T.shape[-1] == 3 else (pw * T[..., 0]).sum(1)[:, None]
    out[1, ok] = pw.sum(1)[:, None] * centroid_transmittance(scene, light, Xk)
    return out


def transmittance_toward_light(scene: Scene, light, X, omega, valid):
    """T from the points X (K, 3) along the directions omega (K, M, 3) to the light's plane:
    (K, M, 3), or (K, M, 1) in a grey medium (one exponential)."""
    r = plane_distances(light, X, omega, valid)
    length = medium_lengths(scene, X[:, None], X[:, None] + np.abs(r)[..., None] * omega)
    sig = scene.medium.sigma_t
    return np.exp(-length[..., None] * (sig[:1] if np.all(sig == sig[0]) else sig))


def centroid_transmittance(scene: Scene, light, X):
    """Algorithm 1's T(A) = T(x, centroid) at the points X (K, 3): (K, 3)."""
    return np.exp(-np.outer(medium_lengths(scene, X, light.centroid[None]), scene.medium.sigma_t))


def airlight(scene: Scene, o, d, iv, orders: Orders, shadows: bool = False):
    """sigma_s integral over the ray's medium interval of T(0, t) sum_l Le_l integral_A p T [V] d omega:
    RGB (2, 3), exact transmittance and centroid T(A)."""
    t0, t1 = iv
    total = np.zeros((2, 3))
    if t1 <= t0 or not np.any(scene.medium.sigma_s > 0):
        return total
    sig = scene.medium.sigma_t
    for light in scene.lights:
        t, wt = ray_nodes(light, o, d, t0, t1, orders)
        inner = inscatter(scene, light, o + t[:, None] * d, d, orders, shadows)
        total += light.radiance * np.sum((wt[:, None] * np.exp(-np.outer(t - t0, sig)))[None] * inner, 1)
    return scene.medium.sigma_s * total


# --------------------------------------------------------------------------- surfaces

def surface(scene: Scene, x, n, v, obj_id: int, orders: Orders, shadows: bool = False):
    """sum_l Le_l integral_A f_r cos T(x, y) [V(x, y)] d omega at the surface point x (normal n,
    view v): RGB (2, 3), exact transmittance and centroid T(A)."""
    mat = scene.objects[obj_id].material
    Fn = local_frame(n)
    vl = Fn @ v
    alpha = float(ggx_alpha(mat.roughness))
    axis = 2.0 * float(n @ v) * n - v if vl[2] > 0 else n  # the mirror direction: the GGX lobe's axis
    F = local_frame(axis)
    L = np.zeros((2, 3))
    for light in scene.lights:
        if not rc.light_reaches(light, x):
            continue
        P = clip_to_halfspace(light.vertices, x, n)
        if len(P) < 3:
            continue
        omega_l, w = polar_rule(((P - x) @ F.T)[None], float(np.clip(2.0 * alpha, 0.02, 1.0)), orders.surface_phi_order,
                                orders.surface_theta_order, polar_grade(orders.grade_levels, orders.phi_panels))
        omega = omega_l @ F
        f = w[0][:, None] * brdf_cos(np.broadcast_to(vl, omega[0].shape), omega[0] @ Fn.T, mat.albedo, mat.roughness, mat.f0)
        if shadows:
            f = f * visibility_toward_light(scene, light, x[None], omega, w != 0.0)[0][:, None]
        T = transmittance_toward_light(scene, light, x[None], omega, w != 0.0)[0]
        L += light.radiance * np.stack([np.sum(f * T, 0), f.sum(0) * centroid_transmittance(scene, light, x[None])[0]])
    return L


# --------------------------------------------------------------------------- pixels and images

def pixel(scene: Scene, px: int, py: int, orders: Orders = Orders(), shadows: bool = False):
    """(air-light, surface term), each RGB (2, 3) [exact transmittance, centroid T(A)], of pixel
    (px, py) from the top-left, at the pixel centre (as LTSD and the MC reference). The surface
    term carries T(0, t_s), and is a directly seen light's Le where the ray hits a light.
    shadows: the shadowed image (every light direction weighted by its visibility)."""
    o, d = camera_ray(scene, scene.width, scene.height, px, py)
    h = rc.ray_cast(scene, o, d)
    iv = rc.medium_interval(scene, o, d, scene.medium.max_distance if h.kind == 0 else h.t)
    air = airlight(scene, o, d, iv, orders, shadows) if scene.mode != "surface" else np.zeros((2, 3))
    surf = np.zeros((2, 3))
    if scene.mode != "airlight" and h.kind != 0:
        x = o + h.t * d
        if h.kind == 1:
            Ls = surface(scene, x, h.n, -d, h.id, orders, shadows)
        else:
            Ls = scene.lights[h.id].radiance if rc.light_reaches(scene.lights[h.id], o) else np.zeros(3)
        surf = rc.transmittance_ray(scene, iv, h.t) * np.broadcast_to(Ls, (2, 3))
    return air, surf


def _pixels(job):
    scene, pixels, orders, shadows = job
    return [pixel(scene, px, py, orders, shadows) for px, py in pixels]


def reference_pixels(scene: Scene, pixels, orders: Orders = Orders(), workers=None, progress=None,
                     shadows: bool = False) -> dict:
    """The reference at the listed (px, py) pixels, in `workers` processes (default: one per
    core): {'air', 'surface', 'air_centroid', 'surface_centroid'}, each (P, 3); shadowed with
    `shadows`."""
    pixels = [(int(px), int(py)) for px, py in pixels]
    workers = (os.cpu_count() or 1) if workers is None else workers
    jobs = [(scene, pixels[i:i + 16], orders, bool(shadows)) for i in range(0, len(pixels), 16)]
    pool = ProcessPoolExecutor(workers) if workers > 1 and len(jobs) > 1 else None
    out = []
    for res in (pool.map(_pixels, jobs) if pool else map(_pixels, jobs)):
        out += res
        if progress:
            progress(len(res))
    if pool:
        pool.shutdown()
    A = np.array([a for a, _ in out]).reshape(-1, 2, 3)
    S = np.array([s for _, s in out]).reshape(-1, 2, 3)
    return {"air": A[:, 0], "surface": S[:, 0], "air_centroid": A[:, 1], "surface_centroid": S[:, 1]}


def reference_image(scene: Scene, orders: Orders = Orders(), workers=None, progress=None,
                    shadows: bool = False) -> dict:
    """reference_pixels over the whole image: (height, width, 3) float64 images, rows from the top."""
    pix = [(px, py) for py in range(scene.height) for px in range(scene.width)]
    res = reference_pixels(scene, pix, orders, workers, progress, shadows)
    return {k: v.reshape(scene.height, scene.width, 3) for k, v in res.items()}


def reference_hash(scene: Scene, shadows: bool = False) -> str:
    """What the reference depends on: the scene's camera, medium, lights, objects and materials,
    the image size (not LTSD's settings in [render]) and, only when set, the shadows switch (so
    that the unshadowed references' hashes are what they were before it existed)."""
    doc = {k: v for k, v in scene.raw.items() if k not in ("render", "title", "description")}
    doc["size"] = [scene.width, scene.height]
    if shadows:
        doc["shadows"] = True
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()[:24]


def save_reference(path, scene: Scene, images: dict, orders: Orders, seconds: float, shadows: bool = False,
                   workers: int | None = None) -> None:
    arrays = {k: np.asarray(v, np.float32) for k, v in images.items()}
    meta = {"scene_hash": reference_hash(scene, shadows), "orders": asdict(orders), "seconds": seconds}
    if shadows:
        meta["shadows"] = True
    if workers is not None:
        meta["workers"] = int(workers)
    meta = json.dumps(meta)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, lambda p: np.savez_compressed(open(p, "wb"), meta=meta, **arrays))


def load_reference(path, scene: Scene, shadows: bool = False) -> dict:
    """The committed reference images of `scene` (as save_reference wrote them); a UserError if
    they were rendered for another version of the scene or size (or with the other shadows
    switch)."""
    if not Path(path).is_file():
        raise UserError(f"{path}: no deterministic reference; render it with `ltsd ground-truth`")
    with np.load(path) as z:
        meta = json.loads(str(z["meta"]))
        images = {k: z[k].astype(np.float64) for k in z.files if k != "meta"}
    if meta["scene_hash"] != reference_hash(scene, shadows):
        raise UserError(f"{path}: rendered for another version of {scene.source} (or another size"
                        f"{'' if shadows else ', or with shadows'}); regenerate it with `ltsd ground-truth"
                        f"{' --shadows' if shadows else ''}`")
    return images | {"meta": meta}
