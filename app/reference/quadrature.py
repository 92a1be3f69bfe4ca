"""Brute-force numpy quadrature of the single-scattering pixel (SPEC §1): the independent check
of the Monte Carlo estimator (SPEC §6). Slow and deterministic; a few pixels at a time.

    L = sigma_s-weighted air-light + T(0, t_s) L_surf(x_s)   (+ T(0, t_s) Le if a light is seen)

- along the camera ray: composite Gauss-Legendre in the equiangular angle toward each light's
  centroid (t = Delta + D tan theta, which flattens the 1/r^2 falloff), split where the ray
  crosses the light's plane (a one-sided light's emission switches on there);
- over each light: its fan triangles, each cut into n^2 equal sub-triangles carrying a 6-point
  degree-4 rule (Dunavant), in the area measure dw = |cos_l| dA / r^2, with n raised where the
  ray passes close to the light (sub-triangles `quality` times smaller than the distance);
- exact transmittance T(x, y) per quadrature point (or Algorithm 1's T(A) = T(x, centroid)),
  the HG phase function itself, optional shadow rays against every object and light;
- surfaces: the same light rule (finer) with the BRDF of ltsd.maths.brdf (SPEC §5).

Everything here is independent of the GLSL code: only the scene, the camera twin
(ltsd.maths.camera.camera_ray), the ray-cast twin (ltsd.maths.raycast) and the HG formula are shared.
"""

from __future__ import annotations

import numpy as np

from ltsd.maths import raycast as rc
from ltsd.maths.brdf import brdf_cos
from ltsd.maths.phase import hg
from ltsd.maths.polygon import local_frame
from ltsd.scene import Scene
from ltsd.maths.camera import camera_ray

RAY_EPS = 1e-4  # shadow rays start and end this far from their ends (as glsl/mc_main.frag)

# Dunavant degree-4 rule on a triangle: barycentrics (6, 3), weights sum to 1
_A, _B = 0.445948490915965, 0.091576213509771
_BARY = np.array([[1 - 2 * _A, _A, _A], [_A, 1 - 2 * _A, _A], [_A, _A, 1 - 2 * _A],
                  [1 - 2 * _B, _B, _B], [_B, 1 - 2 * _B, _B], [_B, _B, 1 - 2 * _B]])
_WB = np.array([0.223381589678011] * 3 + [0.109951743655322] * 3)


def light_rule(light, n: int):
    """(points (M, 3), area weights (M,)) integrating over the light polygon: fan triangles, each
    cut into n^2 sub-triangles with the 6-point rule. Exact for polynomials of degree 4."""
    V = light.vertices
    pts, wts = [], []
    ii, jj = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    up = ii + jj < n
    dn = ii + jj < n - 1
    # sub-triangles in (u, v) barycentric grid coordinates of the fan triangle
    tris = [np.stack([np.stack([ii, jj], -1), np.stack([ii + 1, jj], -1), np.stack([ii, jj + 1], -1)], -2)[up],
            np.stack([np.stack([ii + 1, jj], -1), np.stack([ii + 1, jj + 1], -1), np.stack([ii, jj + 1], -1)], -2)[dn]]
    sub = np.concatenate(tris) / n  # (n^2, 3 corners, 2)
    q = np.einsum("qc,scu->squ", _BARY, sub)  # (n^2, 6, 2) (u, v) of each point
    for k in range(1, len(V) - 1):
        a, b, c = V[0], V[k], V[k + 1]
        area = 0.5 * np.linalg.norm(np.cross(b - a, c - a))
        P = a + q[..., :1] * (b - a) + q[..., 1:] * (c - a)
        pts.append(P.reshape(-1, 3))
        wts.append(np.broadcast_to(_WB * area / (n * n), q.shape[:2]).reshape(-1))
    return np.concatenate(pts), np.concatenate(wts)


# --------------------------------------------------------------------------- vectorised segments

def _slab(lo, hi, o, d):
    """(t_near, t_far) of rays o + t d (..., 3) against the axis box [lo, hi]."""
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d
        ta, tb = (lo - o) * inv, (hi - o) * inv
    tmin, tmax = np.minimum(ta, tb), np.maximum(ta, tb)
    par = d == 0.0
    inside = (o >= lo) & (o <= hi)
    tmin = np.where(par, np.where(inside, -1e30, 1e30), tmin)
    tmax = np.where(par, np.where(inside, 1e30, -1e30), tmax)
    return tmin.max(-1), tmax.min(-1)


def medium_lengths(scene: Scene, x, Y) -> np.ndarray:
    """Length inside the medium of each segment x -> Y[k] (x (..., 3) broadcast against Y)."""
    D = Y - x
    L = np.linalg.norm(D, axis=-1)
    m = scene.medium
    if not m.bounded:
        return L
    d = D / np.maximum(L, 1e-300)[..., None]
    t0, t1 = _slab(m.box_min, m.box_max, np.broadcast_to(x, D.shape), d)
    return np.maximum(np.minimum(t1, L) - np.maximum(t0, 0.0), 0.0)


def _ray_hits(scene: Scene, o, d, t_min, t_max) -> np.ndarray:
    """Does the ray o + t d hit any object or light with t in (t_min, t_max)? Vectorised twin of
    glsl ray_cast's hit tests (o, d (..., 3), d unit)."""
    hit = np.zeros(d.shape[:-1], bool)

    def within(t):
        return (t > t_min) & (t < t_max)

    for obj in scene.objects:
        p = obj.params
        with np.errstate(divide="ignore", invalid="ignore"):
            if obj.type in ("plane", "rectangle"):
                if obj.type == "plane":
                    n, off = p["normal"], p["offset"]
                else:
                    n = np.cross(p["u"], p["v"])
                    n = n / np.linalg.norm(n)
                    off = float(np.dot(n, p["center"]))
                dn = d @ n
                t = np.where(dn != 0, (off - o @ n) / dn, -1.0)
                ok = within(t) & (t > 0)
                if obj.type == "rectangle":
                    q = o + t[..., None] * d - p["center"]
                    ok &= (np.abs(q @ p["u"]) <= p["u"] @ p["u"]) & (np.abs(q @ p["v"]) <= p["v"] @ p["v"])
            elif obj.type == "sphere":
                oc = o - p["center"]
                b = np.sum(oc * d, -1)
                qq = np.sum(oc * oc, -1) - p["radius"] ** 2
                disc = b * b - qq
                s = np.sqrt(np.maximum(disc, 0.0))
                t0, t1 = -b - s, -b + s
                t = np.where(t0 > 0, t0, t1)
                ok = (disc >= 0) & (t > 0) & within(t)
            else:  # box: slab test in the box frame
                axes = p["axes"]
                E = axes / np.sum(axes * axes, 1)[:, None]
                ol = (o - p["center"]) @ E.T
                dl = d @ E.T
                tn, tf = _slab(-np.ones(3), np.ones(3), ol, dl)
                t = np.where(tn > 0, tn, tf)
                ok = (tn <= tf) & (tf > 0) & within(t)
        hit |= ok
    for light in scene.lights:
        n, V = light.normal, light.vertices
        with np.errstate(divide="ignore", invalid="ignore"):
            dn = d @ n
            t = np.where(dn != 0, (float(n @ V.mean(0)) - o @ n) / dn, -1.0)
        ok = within(t) & (t > 0)
        xh = o + t[..., None] * d
        k = len(V)
        for i in range(k):
            ok &= np.cross(V[(i + 1) % k] - V[i], xh - V[i]) @ n >= 0
        hit |= ok
    return hit


def visible(scene: Scene, x, Y) -> np.ndarray:
    """V(x, y_k): no object or light strictly between (RAY_EPS from either end)."""
    D = Y - x
    L = np.linalg.norm(D, axis=-1)
    d = D / L[..., None]
    return ~_ray_hits(scene, np.broadcast_to(x, D.shape), d, RAY_EPS, L - RAY_EPS)


# --------------------------------------------------------------------------- the pixel

def _light_terms(scene, light, X, Y, W, *, shadows, centroid):
    """(nx, M) geometric factor |cos_l| / r^2 * weight * T(x, y) * V, and the unit directions."""
    D = Y[None, :, :] - X[:, None, :]
    r2 = np.sum(D * D, -1)
    r = np.sqrt(r2)
    wi = D / r[..., None]
    cos_l = np.abs(wi @ light.normal)
    g = W[None, :] * cos_l / r2
    if shadows:
        g = g * visible(scene, X[:, None, :], np.broadcast_to(Y[None], D.shape))
    if centroid:
        T = np.exp(-scene.medium.sigma_t[None, :] * medium_lengths(scene, X, light.centroid[None, :])[:, None])
        T = np.broadcast_to(T[:, None, :], D.shape)
    else:
        T = np.exp(-scene.medium.sigma_t * medium_lengths(scene, X[:, None, :], Y[None])[..., None])
    return g, T, wi


def _gauss_panels(a, b, panels, order):
    x, w = np.polynomial.legendre.leggauss(order)
    edges = np.linspace(a, b, panels + 1)
    h = np.diff(edges)
    mid = 0.5 * (edges[1:] + edges[:-1])
    return (mid[:, None] + 0.5 * h[:, None] * x).ravel(), (0.5 * h[:, None] * w).ravel()


def distance_to_polygon(X, V):
    """Distance from points X (K, 3) to the filled convex planar polygon V (n, 3)."""
    E = np.roll(V, -1, 0) - V
    nrm = np.sum(np.cross(V[1:-1] - V[0], V[2:] - V[0]), 0)
    nrm = nrm / np.linalg.norm(nrm)
    h = (X - V[0]) @ nrm
    foot = X - h[:, None] * nrm
    inside = np.all(np.cross(E[None], foot[:, None] - V[None]) @ nrm >= 0.0, 1)
    u = np.clip(np.einsum("kij,ij->ki", X[:, None] - V[None], E) / np.sum(E * E, 1), 0.0, 1.0)
    edge = np.linalg.norm(V[None] + u[..., None] * E[None] - X[:, None], axis=-1).min(1)
    return np.where(inside, np.abs(h), edge)


def rule_resolution(light, x, n_light: int, quality: float, n_max: int = 256) -> int:
    """Sub-triangle count per fan-triangle edge: at least n_light, and fine enough that the
    sub-triangles are `quality` times smaller than the distance from x to the light (the
    integrand ~ 1/r^2 varies on that scale). Rounded up to n_light * 2^k, so rules are shared."""
    V = light.vertices
    size = float(np.max(np.linalg.norm(V - V.mean(0), axis=1))) * 2.0
    r = max(float(distance_to_polygon(x[None], V)[0]), 1e-9)
    n = n_light
    while n < n_max and size / n > r / quality:
        n *= 2
    return min(n, n_max)


def airlight_reference(scene: Scene, o, d, iv, *, shadows=False, centroid_transmittance=False,
                       n_light=16, panels=48, order=8, quality=6.0, chunk=32) -> np.ndarray:
    """sigma_s * integral over the ray's medium interval of T(0,t) sum_l Le integral_A p T V."""
    t0, t1 = iv
    if t1 <= t0:
        return np.zeros(3)
    m = scene.medium
    total = np.zeros(3)
    for light in scene.lights:
        rules = {}
        c = light.centroid
        delta = float(np.dot(c - o, d))
        D = max(float(np.linalg.norm(c - o - delta * d)), 1e-9)
        # split at the light's plane (one-sided emission switches there)
        cuts = [t0, t1]
        dn = float(np.dot(d, light.normal))
        if dn != 0.0:
            tp = (float(np.dot(light.normal, c)) - float(np.dot(light.normal, o))) / dn
            if t0 < tp < t1:
                cuts = [t0, tp, t1]
        ts, ws = [], []
        for a, b in zip(cuts[:-1], cuts[1:]):
            th, wth = _gauss_panels(np.arctan2(a - delta, D), np.arctan2(b - delta, D), panels, order)
            ts.append(delta + D * np.tan(th))
            ws.append(wth * D / np.cos(th) ** 2)
        ts, ws = np.concatenate(ts), np.concatenate(ws)
        X = o + ts[:, None] * d
        reach = np.array([rc.light_reaches(light, x) for x in X])
        res = np.array([rule_resolution(light, x, n_light, quality) if ok else 0 for x, ok in zip(X, reach)])
        acc = np.zeros(3)
        for n in sorted(set(res[reach].tolist())):
            if n not in rules:
                rules[n] = light_rule(light, n)
            Y, W = rules[n]
            idx = np.nonzero(reach & (res == n))[0]
            step = max(1, int(chunk * (n_light / n) ** 2))
            for k in range(0, len(idx), step):
                sel = idx[k:k + step]
                t, wt, Xs = ts[sel], ws[sel], X[sel]
                g, T, wi = _light_terms(scene, light, Xs, Y, W, shadows=shadows, centroid=centroid_transmittance)
                p = hg(wi @ d, m.g)  # mu = dot(-wi, wo) = dot(wi, d)
                inner = np.einsum("xm,xmc->xc", g * p, T)
                Tcam = np.exp(-m.sigma_t[None, :] * (t - t0)[:, None])
                acc += np.sum((wt[:, None] * Tcam) * inner, axis=0)
        total += light.radiance * acc
    return m.sigma_s * total


def surface_reference(scene: Scene, x, n, v, obj_id: int, *, shadows=False, centroid_transmittance=False,
                      n_light=96) -> np.ndarray:
    """sum_l Le integral_A f_r cos T(x, y) V dw at the surface point x (normal n facing v)."""
    mat = scene.objects[obj_id].material
    F = local_frame(n)
    vl = F @ v
    L = np.zeros(3)
    for light in scene.lights:
        if not rc.light_reaches(light, x):
            continue
        Y, W = light_rule(light, n_light)
        g, T, wi = _light_terms(scene, light, x[None], Y, W, shadows=shadows, centroid=centroid_transmittance)
        f = brdf_cos(np.broadcast_to(vl, (len(Y), 3)), wi[0] @ F.T, mat.albedo, mat.roughness, mat.f0)
        L += light.radiance * np.sum(g[0][:, None] * T[0] * f, axis=0)
    return L


def pixel_reference(scene: Scene, px: int, py: int, *, shadows=False, centroid_transmittance=False,
                    n_light=16, panels=48, order=8, quality=6.0, n_light_surface=96) -> dict:
    """Reference radiance of pixel (px, py) (from the top-left; pixel centre, as both renderers),
    at the scene's resolution: {'air', 'surface', 'total'} RGB (surface includes T(0, t_s) and a
    directly seen light's Le)."""
    o, d = camera_ray(scene, scene.width, scene.height, px, py)
    h = rc.ray_cast(scene, o, d)
    t_end = scene.medium.max_distance if h.kind == 0 else h.t
    iv = rc.medium_interval(scene, o, d, t_end)
    air = np.zeros(3)
    if scene.mode != "surface":
        air = airlight_reference(scene, o, d, iv, shadows=shadows, centroid_transmittance=centroid_transmittance,
                                 n_light=n_light, panels=panels, order=order, quality=quality)
    surf = np.zeros(3)
    if scene.mode != "airlight" and h.kind != 0:
        x = o + h.t * d
        if h.kind == 1:
            Ls = surface_reference(scene, x, h.n, -d, h.id, shadows=shadows,
                                   centroid_transmittance=centroid_transmittance, n_light=n_light_surface)
        else:
            Ls = scene.lights[h.id].radiance if rc.light_reaches(scene.lights[h.id], o) else np.zeros(3)
        surf = rc.transmittance_ray(scene, iv, h.t) * Ls
    return {"air": air, "surface": surf, "total": air + surf, "hit": h.kind}
