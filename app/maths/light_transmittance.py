"""numpy twin of glsl/light_transmittance.glsl: T(A), the transmittance between a point and a
light, by the paper's centroid, the light's mean direction, or the fan rule (3 points per
spherical triangle of the fan about the light's closest point; docs/accuracy.md)."""

from __future__ import annotations

import numpy as np

from ltsd.maths import raycast as rc
from ltsd.maths.polygon import polygon_closest_point, triangle_solid_angle, vector_form_factor
from ltsd.scene import Scene


def light_closest_point(light, x) -> np.ndarray:
    """The point of the light's polygon closest to x, in world space (light_transmittance.glsl)."""
    V, nl = light.vertices, light.normal
    return x + polygon_closest_point(V - x, len(V), nl, float(np.dot(nl, V[0] - x)))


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
