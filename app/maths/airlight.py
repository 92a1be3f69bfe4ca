"""numpy twin of the whole LTSD pixel (glsl/ltsd_main.frag, airlight.glsl, surface.glsl):
Algorithm 1 evaluated with the numpy maths twins, one pixel at a time. Slow; for tests and
for checking the shader, not for making images."""

from __future__ import annotations

import numpy as np

from ltsd.maths import node_rules as nr
from ltsd.maths import raycast as rc
from ltsd.maths.ltc import ltc_shade
from ltsd.maths.ltsd import ltsd_integral
from ltsd.maths.ltsd_peak import ltsd_integral_peak_local
from ltsd.maths.polygon import local_frame, polygon_closest_point, vector_form_factor
from ltsd.maths.tables import load_ltsd, load_peak
from ltsd.scene import accuracy_options, Scene, uses_peak_table
from ltsd.scene.pack import camera_ray


def light_closest_point(light, x) -> np.ndarray:
    """The point of the light's polygon closest to x, in world space (light_transmittance.glsl)."""
    V, nl = light.vertices, light.normal
    return x + polygon_closest_point(V - x, len(V), nl, float(np.dot(nl, V[0] - x)))


def triangle_solid_angle(a, b, c, la, lb, lc) -> float:
    """Signed solid angle of the triangle (a, b, c) seen from the origin (Van Oosterom-Strackee)."""
    num = np.dot(a, np.cross(b - a, c - a))
    den = la * lb * lc + np.dot(a, b) * lc + np.dot(a, c) * lb + np.dot(b, c) * la
    return 0.0 if num == 0.0 and den == 0.0 else 2.0 * float(np.arctan2(num, den))


def fan_weight(u, lu, direction, g, weighting="phase") -> float:
    """HG p(dot(wi, d)) without its constant factor (it cancels in the ratio), or max(cos, 0)."""
    c = np.dot(u, direction) / lu
    if weighting != "phase":
        return max(c, 0.0)
    ag = abs(g)
    q = (1.0 - ag) ** 2 + 2.0 * ag * (1.0 - (-c if g < 0.0 else c))
    return 1.0 / (q * np.sqrt(q))


FAN_FINE_MIN = 0.5  # sigma_t x light diameter above which the fan rule cuts its triangles into 4


def fan_fine(scene: Scene, light) -> bool:
    """Does the fan rule cut this light's triangles into 4 (LTSD_FAN_FINE): T varies over the
    light by up to exp(sigma_t x its diameter)."""
    diameter = 2.0 * float(np.linalg.norm(light.vertices - light.centroid, axis=1).max())
    return float(np.max(scene.medium.sigma_t)) * diameter > FAN_FINE_MIN


def fan_triangle(scene: Scene, a, b, c, ia, ib, ic, om, x, direction, g, weighting="phase"):
    """(sum w T, sum w) of the 3-point rule on the spherical triangle with unit corners a, b, c
    (ia, ib, ic: each corner's dot(n, e) / h, so that the distance to the light's plane along
    u = 4a + b + c is |u| / (4 ia + ib + ic)) and solid angle om."""
    num, den = np.zeros(3), 0.0
    for u, inv_cos in ((4.0 * a + b + c, 4.0 * ia + ib + ic), (a + 4.0 * b + c, ia + 4.0 * ib + ic),
                       (a + b + 4.0 * c, ia + ib + 4.0 * ic)):
        lu = np.linalg.norm(u)
        w = om * fan_weight(u, lu, direction, g, weighting)
        num += w * np.exp(-scene.medium.sigma_t * rc.medium_length(scene, x, x + (u / lu) * (lu / inv_cos)))
        den += w
    return num, den


def _quarters(a, b, c, ia, ib, ic):
    """The 4 sub-triangles (corners, coefficients, solid angle) of the unit-vector triangle a, b, c
    cut at its arcs' midpoints (a midpoint's coefficient: the corners' sum over its length)."""
    def mid(p, ip, q, iq):
        s = p + q
        ls = np.linalg.norm(s)
        return s / ls, (ip + iq) / ls

    (ab, iab), (bc, ibc), (ca, ica) = mid(a, ia, b, ib), mid(b, ib, c, ic), mid(c, ic, a, ia)
    out = []
    for p, q, r, ip, iq, ir in ((a, ab, ca, ia, iab, ica),
                                (ab, b, bc, iab, ib, ibc), (ca, bc, c, ica, ibc, ic), (ab, bc, ca, iab, ibc, ica)):
        out.append((p, q, r, ip, iq, ir, abs(triangle_solid_angle(p, q, r, 1.0, 1.0, 1.0))))
    return out


def light_transmittance_fan(scene: Scene, light, x, direction, g, weighting="phase") -> np.ndarray:
    """The fan rule: sum_k w_k T(x, y_k) / sum_k w_k over 3 points per spherical triangle
    (closest point, v_i, v_i+1), weights Omega_i / 3 times HG (phase) or max(cos, 0) (cosine);
    each triangle cut into 4 at its arcs' midpoints where fan_fine."""
    V = light.vertices
    nl = light.normal
    hd = np.dot(nl, V[0]) - np.dot(nl, x)
    sgn = 1.0 if hd > 0.0 else -1.0
    m = light_closest_point(light, x) - x
    lm = np.linalg.norm(m)
    if lm == 0.0:
        return rc.transmittance(scene, x, light.centroid)
    M = m / lm
    P = V - x
    L = np.linalg.norm(P, axis=1)
    U = P / L[:, None]
    fine = fan_fine(scene, light)
    num, den = np.zeros(3), 0.0
    k = len(V)
    for i in range(k):
        j = (i + 1) % k
        om = max(sgn * triangle_solid_angle(m, P[i], P[j], lm, L[i], L[j]), 0.0)
        tri = (M, U[i], U[j], 1.0 / lm, 1.0 / L[i], 1.0 / L[j])
        tris = [tri + (om,)] if not fine else _quarters(*tri) if om > 0.0 else []
        for t in tris:
            nu, de = fan_triangle(scene, *t, x, direction, g, weighting)
            num, den = num + nu, den + de
    return num / den if den > 0.0 else rc.transmittance(scene, x, light.centroid)


def light_transmittance_mean(scene: Scene, light, x) -> np.ndarray:
    """T along the light's mean direction (normalized vector form factor) to its plane."""
    w = vector_form_factor(light.vertices - x)
    lw = np.linalg.norm(w)
    if lw == 0.0:
        return rc.transmittance(scene, x, light.centroid)
    w = w / lw
    nl = light.normal
    h = np.dot(nl, light.vertices.mean(0)) - np.dot(nl, x)
    c = np.dot(nl, w)
    if c * h < 0.0:  # back face of a two-sided light
        w, c = -w, -c
    # r = h / c, at most the centroid distance (see light_transmittance.glsl)
    r_c = np.linalg.norm(light.centroid - x)
    r = h / c if abs(h) < r_c * abs(c) else r_c
    return rc.transmittance(scene, x, x + r * w)


def light_transmittance_T(scene: Scene, light, x, direction=None, g: float = 0.0, weighting: str = "phase",
                          rule: str = "centroid") -> np.ndarray:
    """T(A) seen from x (light_transmittance.glsl): to the centroid (the paper), along the light's
    mean direction, or by the fan rule weighted by HG about `direction` (the camera ray's d) or
    by the cosine about `direction` (a surface normal)."""
    if rule == "fan-rule":
        return light_transmittance_fan(scene, light, x, direction, g, weighting)
    if rule == "mean-direction":
        return light_transmittance_mean(scene, light, x)
    return rc.transmittance(scene, x, light.centroid)


def quadrature_nodes(o, d, iv, light, N: int, nodes: str, in_scatter=None) -> list[tuple[float, float]]:
    """[(t, weight)] of the air-light quadrature for `light` on the ray segment iv, as
    airlight.glsl: the paper's N-interval trapezoid (N + 1 nodes, shared by all lights), or N
    nodes of one of node_rules.glsl's rules for this light. in_scatter(t): the light's in-scatter
    without T(A), by which the gauss rule shares its nodes among its pieces."""
    if nodes == "uniform":
        dt = (iv[1] - iv[0]) / N
        return [(iv[0] + s * dt, (0.5 if s in (0, N) else 1.0) * dt) for s in range(N + 1)]
    radius = np.linalg.norm(light.vertices - light.centroid, axis=1).max()
    c = light.centroid
    if nodes == "equiangular":
        eq = nr.equiangular_setup(o, d, iv, c, radius)
        return [nr.equiangular_node(eq, k, N) for k in range(N)]
    if nodes == "mis":
        return [nr.mis_node(o, d, iv, c, radius, k, N) for k in range(N)]
    plane = np.append(light.normal, light.normal @ light.vertices[0])
    seg = nr.lit_segment(o, d, iv, plane, light.two_sided)
    if seg[1] <= seg[0]:
        return []
    r = nr.gauss_setup(o, d, seg, c, radius, light.vertices - o, plane, light.two_sided, N)
    if len(r["piece"]) > 1 and in_scatter is not None:
        wt = []
        for j in range(len(r["piece"])):
            t, w = nr.gauss_piece_map(r, j, 0.5, 1.0)
            wt.append(max(w * in_scatter(t), 0.0) ** nr.GAUSS_SHARE_POW)
        nr.gauss_share(r, wt, N)
    return [nr.gauss_pieces_node(r, k) for k in range(N)]


def airlight(scene: Scene, o, d, iv, N: int, g: float, params=None, *, nodes=None,
             light_T=None, peak=None) -> np.ndarray:
    """sigma_s * quadrature of T(0,t) sum_l Le T(A) integral_A p (Algorithm 1; see airlight.glsl)."""
    nodes, light_T, peak = accuracy_options(scene, nodes, light_T, peak)
    if iv[1] <= iv[0] or N < 1:
        return np.zeros(3)
    if uses_peak_table(scene, peak):
        pk = load_peak()
        rows, lobe2 = pk.params(g)
        integral = lambda P: ltsd_integral_peak_local(P, rows, lobe2)  # noqa: E731
        grid = pk.g
    else:
        table = load_ltsd(scene.form)
        params = table.params(g) if params is None else params
        integral = lambda P: ltsd_integral(P, params)  # noqa: E731
        grid = table.g
    gc = float(np.clip(g, grid[0], grid[-1]))  # the fan rule's phase weight: g as the table lookup clamps it
    F = local_frame(-d)
    total = np.zeros(3)
    for light in scene.lights:
        s_sum = np.zeros(3)
        def in_scatter(t, light=light):  # T(0,t) integral_A p, without T(A)
            x = o + t * d
            if not rc.light_reaches(light, x):
                return np.zeros(3)
            return integral((light.vertices - x) @ F.T) * rc.transmittance_ray(scene, iv, t)

        for t, w in quadrature_nodes(o, d, iv, light, N, nodes, lambda t: float(np.sum(in_scatter(t)))):
            x = o + t * d
            if not rc.light_reaches(light, x):
                continue
            s_sum += w * in_scatter(t) * light_transmittance_T(scene, light, x, d, gc, rule=light_T)
        total += light.radiance * s_sum
    return scene.medium.sigma_s * total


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


def pixel_total(scene: Scene, px: int, py: int, *, nodes=None, light_T=None, peak=None) -> np.ndarray:
    """The whole LTSD pixel as ltsd_main.frag computes it (mode full)."""
    nodes, light_T, peak = accuracy_options(scene, nodes, light_T, peak)
    A, h, o, d, iv = pixel(scene, px, py, nodes=nodes, light_T=light_T, peak=peak)
    if h.kind == 1:
        A = A + rc.transmittance_ray(scene, iv, h.t) * surface_radiance(scene, o + h.t * d, h.n, -d, h.id, light_T)
    elif h.kind == 2 and rc.light_reaches(scene.lights[h.id], o):
        A = A + rc.transmittance_ray(scene, iv, h.t) * scene.lights[h.id].radiance
    return A


def pixel(scene: Scene, px: int, py: int, *, width=None, height=None, nodes=None, light_T=None, peak=None):
    """(air-light, hit) for pixel (px, py) counted from the top-left, as the shader sees it."""
    width, height = width or scene.width, height or scene.height
    o, d = camera_ray(scene, width, height, px, py)
    h = rc.ray_cast(scene, o, d)
    t_end = scene.medium.max_distance if h.kind == 0 else h.t
    iv = rc.medium_interval(scene, o, d, t_end)
    return airlight(scene, o, d, iv, scene.N, scene.g, nodes=nodes, light_T=light_T, peak=peak), h, o, d, iv
