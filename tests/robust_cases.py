"""Helpers for the robustness tests (issue 8): a synthetic anisotropic LTSD table, edge-case
polygons built from a few parameters, and the numpy twin of a pixel's air-light for a given ray.

The shipped tables may be isotropic placeholders (b = 0) while the fits are being made; the
synthetic table exercises what real fits have: alpha < 1 peak lobes and negative b tails.
"""

from __future__ import annotations

import numpy as np

from ltsd.maths import airlight as al
from ltsd.maths.light_transmittance import light_transmittance_T
from ltsd.maths import phase as ph
from ltsd.maths import raycast as rc
from ltsd.maths.tables import LTSD_KIND, load_ltsd, save_table

SYNTH_G_MAX = 0.99


def synthetic_rows(g: float) -> np.ndarray:
    """(2, 3) affine rows (alpha, a, b) for HG(g): a crude but valid LTSD, positive pointwise.

    For g >= 0 the upper (tail) hemisphere is p(0) + (p(-1) - p(0)) z = a + b D_1 (b <= 0, so
    a S + b E is a difference of two terms), and the mirrored lower (peak) hemisphere is a pure
    LTC b D_alpha carrying its exact energy share b, alpha matching the peak value. g < 0 mirrors."""
    ag = abs(g)
    p = lambda mu: float(ph.hg(mu, ag))  # noqa: E731
    tail = [1.0, p(0.0), np.pi * (p(-1.0) - p(0.0))]
    share_lower = (1.0 - ag) * (1.0 + ag) / (2 * ag) * (1 / (1 - ag) - 1 / np.sqrt(1 + ag * ag)) if ag > 0 else 0.5
    alpha = min(1.0, np.sqrt(share_lower / (np.pi * p(1.0))))
    peak = [alpha, 0.0, share_lower]
    rows = np.array([tail, peak])
    return rows if g >= 0 else rows[::-1].copy()


SYNTH_G_ON = 0.6


def write_synthetic_tables(folder, n=67) -> None:
    """Synthetic LTSD tables of both forms and a synthetic two-lobe peak table: for |g| >=
    SYNTH_G_ON the peak hemisphere's lobe b D_alpha is split into 0.7 b D_alpha + 0.3 b D_(alpha/3)
    (same energy)."""
    from ltsd.maths.tables import PEAK_FILE, PEAK_KIND

    g = np.linspace(-SYNTH_G_MAX, SYNTH_G_MAX, n)
    rows = np.array([synthetic_rows(x) for x in g])
    for form in ("affine", "paper"):  # paper-form files store affine-equivalent rows too
        save_table(folder / f"ltsd_hg_{form}.npz", {"g": g, "params": rows},
                   {"kind": LTSD_KIND, "form": form, "model": "synthetic test table (tests/robust_cases.py)"})
    rows2, lobe2 = rows.copy(), np.zeros_like(rows)
    lobe2[:, :, 0] = 1.0
    for i in np.flatnonzero(np.abs(g) >= SYNTH_G_ON):
        h = 1 if g[i] > 0 else 0  # the peak hemisphere
        alpha, a, b = rows[i, h]
        rows2[i, h] = [alpha, a, 0.7 * b]
        lobe2[i, h] = [alpha / 3, 0.3 * b, 0.0]
    save_table(folder / PEAK_FILE, {"g": g, "params": rows2, "lobe2": lobe2},
               {"kind": PEAK_KIND, "form": "affine", "g_on": SYNTH_G_ON, "model": "synthetic test table (tests/robust_cases.py)"})


def phase_tables(scene):
    """((2, 3) rows, (2, 3) second lobes) the renderer uses for scene.g: the two-lobe peak table
    if the scene selects it, else the LTSD table with no second lobe."""
    if al.uses_peak_table(scene, scene.peak):
        from ltsd.maths.tables import load_peak

        return load_peak().params(scene.g)
    lobe2 = np.zeros((2, 3))
    lobe2[:, 0] = 1.0
    return load_ltsd(scene.form).params(scene.g), lobe2


# --------------------------------------------------------------------------- polygons

POLY_KINDS = ("generic", "tiny", "huge", "horizon_vertex", "horizon_edge", "straddle", "on_axis",
              "plane_through_point", "point_on_edge", "point_at_vertex", "point_inside")


def _frame(n):
    n = n / np.linalg.norm(n)
    t = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    t /= np.linalg.norm(t)
    return t, np.cross(n, t)


def _unit(a, b):
    """A unit vector from two numbers in [0, 1) (area-uniform on the sphere)."""
    z = 2 * a - 1
    r = np.sqrt(max(0.0, 1 - z * z))
    return np.array([r * np.cos(2 * np.pi * b), r * np.sin(2 * np.pi * b), z])


def make_polygon(kind, k, u, jitter, dist_exp, size_exp, j):
    """Convex k-gon for `kind`, relative to the shading point, from hypothesis-drawn numbers:
    u: 6 numbers in [0, 1) (centre direction, normal, start angle, aspect), jitter: k numbers
    in [0, 1), dist_exp / size_exp: log10 of distance and of size relative to distance, j: a
    vertex index."""
    j = j % k
    dist = 10.0 ** dist_exp
    rel = 10.0 ** {"tiny": min(size_exp, -2.0) - 1.0, "huge": max(size_exp, 1.0) + 1.0}.get(kind, size_exp)
    centre = _unit(u[0], u[1]) * dist
    normal = _unit(u[2], u[3])
    t, b = _frame(normal)
    if kind == "horizon_edge":  # an in-plane axis with zero z: an edge of equal-v vertices lies flat
        t = np.cross(normal, [0.0, 0.0, 1.0])
        if np.linalg.norm(t) < 1e-3:
            t = np.array([1.0, 0.0, 0.0])
        t /= np.linalg.norm(t)
        b = np.cross(normal, t)
    ang = np.linspace(0, 2 * np.pi, k, endpoint=False) + np.asarray(jitter[:k]) * (2 * np.pi / k) * 0.8 + 2 * np.pi * u[4]
    ea, eb = rel * dist, rel * dist * (0.3 + 0.7 * u[5])
    Q = np.column_stack([ea * np.cos(ang), eb * np.sin(ang)])
    if kind == "horizon_edge":  # rotate in 2-D so edge (j, j+1) runs along t, then make it exact
        e = Q[(j + 1) % k] - Q[j]
        c, s = np.cos(-np.arctan2(e[1], e[0])), np.sin(-np.arctan2(e[1], e[0]))
        Q = Q @ np.array([[c, s], [-s, c]])
        Q[(j + 1) % k, 1] = Q[j, 1]
    if kind == "plane_through_point":
        centre = centre - np.dot(centre, normal) * normal  # the point lies in the light's plane
        if np.linalg.norm(centre) == 0:
            centre = t * dist
    P = centre + Q[:, :1] * t + Q[:, 1:] * b
    if kind == "horizon_vertex":
        P[:, 2] -= P[j, 2]
    elif kind == "horizon_edge":
        P[:, 2] -= P[j, 2]  # vertices j and j+1 both exactly at z = 0
    elif kind == "straddle":
        P[:, 2] -= P[:, 2].mean()
    elif kind == "on_axis":
        P[:, :2] -= P[j, :2]
    elif kind == "point_on_edge":
        P -= 0.5 * (P[j] + P[(j + 1) % k])
    elif kind == "point_at_vertex":
        P -= P[j]
    elif kind == "point_inside":
        P -= P.mean(axis=0)  # the point on the light itself
    return P


# --------------------------------------------------------------------------- numpy twin of a pixel

def airlight_for_ray(scene, o, d):
    """numpy twin of the shader's air-light for the ray (o, d) (ltsd.maths.airlight.pixel without the camera)."""
    h = rc.ray_cast(scene, o, d)
    t_end = scene.medium.max_distance if h.kind == 0 else h.t
    iv = rc.medium_interval(scene, o, d, t_end)
    return al.airlight(scene, o, d, iv, scene.N, scene.g)


def perturbed(scene, rng, eps):
    """The scene with every light vertex moved by up to eps x its magnitude (float32-rounding
    sized): a pixel whose value this changes by more than the test tolerance is ill-conditioned."""
    import dataclasses

    lights = []
    for L in scene.lights:
        V = L.vertices
        mag = np.abs(V).max(axis=1, keepdims=True) + 1e-30
        lights.append(dataclasses.replace(L, vertices=V + eps * mag * rng.uniform(-1, 1, V.shape)))
    return dataclasses.replace(scene, lights=tuple(lights))


def nodes_conditioned(scene, o, d, params, cond, cond_clip) -> bool:
    """True if at every quadrature node of the ray (ltsd.maths.airlight.quadrature_nodes, the scene's
    node rule) each light that reaches it is a well-conditioned polygon for float32 — its plane
    at least `cond` x its vertex distance from the node, and `cond_clip` x after the LTSD's M^-1
    scaling, for each lobe (the criteria of tests/maths/test_glsl_twins.py and tests/maths/test_properties.py's
    polygon test). A node in a light's plane (seen edge-on) makes the shader's polygon measures
    float32 noise. params: phase_tables(scene)."""
    from ltsd.maths.polygon import local_frame, polygon_normal

    h = rc.ray_cast(scene, o, d)
    iv = rc.medium_interval(scene, o, d, scene.medium.max_distance if h.kind == 0 else h.t)
    if iv[1] <= iv[0]:
        return True
    F = local_frame(-d)
    rows, lobe2 = (np.asarray(p, dtype=np.float64) for p in params)
    alpha = float(min(np.min(rows[:, 0]), np.min(np.where(lobe2[:, 1] != 0.0, lobe2[:, 0], np.inf))))
    M_inv = np.array([1 / alpha, 1 / alpha, 1.0])
    for L in scene.lights:
        for t, _ in al.quadrature_nodes(o, d, iv, L, scene.N, scene.nodes):
            x = o + t * d
            if not rc.light_reaches(L, x):
                continue
            P = (L.vertices - x) @ F.T
            for Q, c in ((P, cond), (P * M_inv, cond_clip)):
                N = polygon_normal(Q)
                nn = np.linalg.norm(N)
                if nn > 0 and abs(np.dot(N / nn, Q.mean(0))) <= c * np.linalg.norm(Q, axis=1).max():
                    return False
    return True


def _edge_sum_abs(Q) -> float:
    """(1/2pi) sum_edges |theta_e unit(v_i+1 x v_i).z|: the magnitude of what the form factor's
    edge sum adds up (its float32 error scales with this, not with the cancelled result)."""
    total = 0.0
    for i in range(len(Q)):
        a, b = Q[i], Q[(i + 1) % len(Q)]
        c = np.cross(b - a, a)
        s = np.linalg.norm(c)
        if s > 0:
            total += abs(c[2]) * np.arctan2(s, np.dot(a, b)) / s
    return total / (2 * np.pi)


def phase_integral_magnitude(P_local, params) -> float:
    """|a_u| S_u + |b_u| E^_u + |c_u| F^_u + (the same for the lower part), E^ / F^ the edge-sum
    magnitudes of E(M^-1 part) / E(N^-1 part): the size of the terms the LTSD integral cancels,
    which sets its float32 error. params: phase_tables(scene)."""
    from ltsd.maths.polygon import clip_to_upper, mirror_z, solid_angle

    rows, lobe2 = (np.asarray(p, dtype=np.float64).reshape(2, 3) for p in params)
    total = 0.0
    for part, (alpha, a, b), (beta, c, _) in zip((clip_to_upper(P_local), clip_to_upper(mirror_z(P_local))), rows, lobe2):
        if len(part) >= 3:
            total += abs(a) * solid_angle(part) + abs(b) * _edge_sum_abs(part * np.array([1 / alpha, 1 / alpha, 1.0]))
            if c != 0.0:
                total += abs(c) * _edge_sum_abs(part * np.array([1 / beta, 1 / beta, 1.0]))
    return total


def airlight_magnitude(scene, o, d, params) -> np.ndarray:
    """The air-light quadrature of ltsd.maths.airlight (the scene's node and T(A) rules) with each
    phase integral replaced by its phase_integral_magnitude: what the pixel's float32 error is
    relative to (RGB). params: phase_tables(scene)."""
    from ltsd.maths.polygon import local_frame

    h = rc.ray_cast(scene, o, d)
    iv = rc.medium_interval(scene, o, d, scene.medium.max_distance if h.kind == 0 else h.t)
    if iv[1] <= iv[0]:
        return np.zeros(3)
    F = local_frame(-d)
    total = np.zeros(3)
    for L in scene.lights:
        acc = np.zeros(3)
        for t, w in al.quadrature_nodes(o, d, iv, L, scene.N, scene.nodes):
            x = o + t * d
            if rc.light_reaches(L, x):
                acc += w * phase_integral_magnitude((L.vertices - x) @ F.T, params) \
                    * rc.transmittance_ray(scene, iv, t) * light_transmittance_T(scene, L, x, d, scene.g, rule=scene.light_T)
        total += L.radiance * acc
    return scene.medium.sigma_s * total
