"""Validation of the GGX LTC tables: the fixed random quad families and the error statistics.

Two fixed random families of quads, in the tangent frame (normal +z), relative to the point:
- "lobe" family (the acceptance family): quad centres in directions drawn from the node's own
  f_r cos lobe (GGX visible-normal sampling with fixed random numbers), i.e. lights placed where
  the surface reflects them, in proportion to how much it reflects. 1 in 4 has its centre's
  elevation replaced by a uniform one within 10 degrees of the horizon (straddling quads).
- "uniform" family (the same quads at every node): centre directions uniform in solid angle
  over the hemisphere, 1 in 4 within 10 degrees of the horizon. Most of these lights sit in the
  far tails of a glossy lobe, where a single LTC cannot follow GGX pointwise (the fit report
  shows the ratio); it is reported as the harder, geometry-only measure.
Common to both: distance log-uniform in [0.5, 5], half-extent log-uniform in [0.05, 1] x distance
(angular radius ~0.6 to ~45 degrees), aspect ratio in [0.3, 1], random in-plane rotation; facing
the point, tilted away from it by up to 70 degrees.
The error of a quad is |closed form - brute force| / brute force over the quads with a non-zero
brute-force integral (quads entirely below the horizon are excluded; they must give exactly 0).
"""

from __future__ import annotations

import numpy as np

from ltsd.maths import brdf as B
from ltsd.maths import ltc as L
from ltsd.reference import ggx_cubature as C

UNIFORM_SEED = 20250614
LOBE_SEED = 20250615
FAMILY_COUNT = 256


def _quad(rng, d):
    dist = 10.0 ** rng.uniform(np.log10(0.5), np.log10(5.0))
    half = 10.0 ** rng.uniform(np.log10(0.05), 0.0)
    aspect = rng.uniform(0.3, 1.0)
    tilt = np.radians(rng.uniform(0.0, 70.0))
    t = np.cross(d, [0.0, 0.0, 1.0] if abs(d[2]) < 0.9 else [1.0, 0.0, 0.0])
    t /= np.linalg.norm(t)
    b = np.cross(d, t)
    psi = rng.uniform(0.0, 2.0 * np.pi)
    axis = np.cos(psi) * t + np.sin(psi) * b
    nrm = -np.cos(tilt) * d + np.sin(tilt) * axis  # facing the point, tilted
    e1 = np.cross(nrm, axis)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(nrm, e1)
    rot = rng.uniform(0.0, 2.0 * np.pi)
    u = np.cos(rot) * e1 + np.sin(rot) * e2
    w = np.cross(nrm, u)
    c = dist * d
    hx, hy = dist * half, dist * half * aspect
    P = np.array([c - hx * u - hy * w, c + hx * u - hy * w, c + hx * u + hy * w, c - hx * u + hy * w])
    if np.dot(np.cross(P[1] - P[0], P[2] - P[0]), -P[0]) < 0:  # counter-clockwise seen from the point
        P = P[::-1].copy()
    return P


def _straddle(rng, d):
    z = np.sin(np.radians(rng.uniform(-10.0, 10.0)))
    xy = d[:2] / max(np.linalg.norm(d[:2]), 1e-12)
    if np.linalg.norm(d[:2]) < 1e-12:
        xy = np.array([1.0, 0.0])
    return np.array([*(np.sqrt(1.0 - z * z) * xy), z])


def uniform_family(seed=UNIFORM_SEED, count=FAMILY_COUNT):
    """The same quads at every node: centres uniform over the hemisphere (1 in 4 straddling)."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(count):
        z = rng.uniform(0.0, 1.0)
        ph = rng.uniform(0.0, 2.0 * np.pi)
        s = np.sqrt(max(0.0, 1.0 - z * z))
        d = np.array([s * np.cos(ph), s * np.sin(ph), z])
        if i % 4 == 3:
            d = _straddle(rng, d)
        out.append(_quad(rng, d))
    return out


def lobe_family(cos_theta_v, roughness, seed=LOBE_SEED, count=FAMILY_COUNT):
    """Quads centred on directions drawn from the node's f_r cos lobe (1 in 4 straddling)."""
    rng = np.random.default_rng(seed)
    v = B.view_vector(max(float(cos_theta_v), B.COS_MIN))
    alpha = float(B.ggx_alpha(roughness))
    out = []
    for i in range(count):
        while True:  # rejection of the (weight-0) directions below the horizon, same random stream
            l, w = B.sample_vndf(rng.uniform(0.0, 1.0, 2), v, alpha)
            if w > 0:
                break
        d = l / np.linalg.norm(l)
        if i % 4 == 3:
            d = _straddle(rng, d)
        out.append(_quad(rng, d))
    return out


def closed_form(quads, cos_theta_v, roughness, table=None, minv=None):
    """Closed-form integrals: through the table lookup (ggx_polygon_integral), or, with `minv`
    ((4,) params), the fitted LTC of the node itself with the node's exact albedo."""
    if minv is not None:
        A = C.directional_moments(cos_theta_v, roughness)[0]
        hs = L.horizon_share(minv)
        return np.array([A * L.ltc_evaluate(P, minv) / hs for P in quads])
    return np.array([L.ggx_polygon_integral(P, cos_theta_v, roughness, table=table) for P in quads])


def relative_errors(approx, ref):
    ok = ref > 0
    return np.abs(approx[ok] - ref[ok]) / ref[ok]
