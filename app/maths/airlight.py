"""numpy twin of glsl/airlight.glsl: the air-light of Algorithm 1 (its nodes along the ray and
their in-scatter), and with surface.glsl's twin the whole LTSD pixel of glsl/ltsd_main.frag,
one pixel at a time. Slow; for tests and for checking the shader, not for making images."""

from __future__ import annotations

import numpy as np

from ltsd.maths import node_rules as nr
from ltsd.maths import raycast as rc
from ltsd.maths.light_transmittance import light_transmittance_T
from ltsd.maths.ltsd import ltsd_integral
from ltsd.maths.ltsd_peak import ltsd_integral_peak_local
from ltsd.maths.polygon import local_frame
from ltsd.maths.surface import surface_radiance
from ltsd.maths.tables import load_ltsd, load_peak
from ltsd.scene import accuracy_options, Scene, uses_peak_table
from ltsd.maths.camera import camera_ray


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
