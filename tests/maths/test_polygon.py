"""numpy twins of the polygon toolbox against independent references.

Brute force: stratified (jittered) sampling of directions inside a spherical cap that bounds
the polygon, with an independent ray/polygon inside test (ray-plane hit + edge half-planes).
With G x G = 192^2 strata only the strata on the polygon's outline (at most ~4G of them) carry
variance, so the estimate's standard deviation is below sqrt(G/3) * cap / G^2 = 2.2e-4 * cap:
the tolerance is 1% of the value plus 5 of those bounds (1.1e-3 of the sampled cap's area).
"""

import numpy as np
import pytest

from ltsd.maths import polygon as pg
from polygon_cases import polygon_family

G = 192


def _brute_force(P, rng):
    """(solid angle, form factor) by stratified sampling of the bounding cap."""
    P = np.asarray(P, float)
    dirs = P / np.linalg.norm(P, axis=1, keepdims=True)
    c = dirs.mean(axis=0)
    c /= np.linalg.norm(c)
    cos_max = min(1.0, np.min(dirs @ c))
    # The cap around c through the farthest vertex contains the spherical polygon while the cap
    # is convex (narrower than a hemisphere); wider polygons sample the whole sphere.
    cos_cap = np.cos(np.arccos(np.clip(cos_max, -1, 1)) * 1.0001 + 1e-9) if cos_max > 0.1 else -1.0
    u = (np.arange(G)[:, None] + rng.random((G, G))) / G
    v = (np.arange(G)[None, :] + rng.random((G, G))) / G
    cz = 1.0 - u * (1.0 - cos_cap)
    phi = 2 * np.pi * v
    sz = np.sqrt(np.maximum(0, 1 - cz * cz))
    t = np.cross(c, [1.0, 0, 0] if abs(c[0]) < 0.9 else [0, 1.0, 0])
    t /= np.linalg.norm(t)
    b = np.cross(c, t)
    w = (sz * np.cos(phi))[..., None] * t + (sz * np.sin(phi))[..., None] * b + cz[..., None] * c
    w = w.reshape(-1, 3)
    n = np.cross(P[1] - P[0], P[2] - P[0])
    for i in range(3, len(P)):  # robust normal for near-degenerate first triangles
        n = n + np.cross(P[i - 1] - P[0], P[i] - P[0])
    denom = w @ n
    with np.errstate(divide="ignore", invalid="ignore"):
        tt = (P[0] @ n) / denom
    hit = tt > 0
    X = w * tt[:, None]
    inside = hit.copy()
    for i in range(len(P)):
        e = P[(i + 1) % len(P)] - P[i]
        inside &= (np.cross(e, X - P[i]) @ n) >= 0
    cap = 2 * np.pi * (1 - cos_cap)
    S = cap * inside.mean()
    E = cap * np.mean(inside * np.maximum(w[:, 2], 0)) / np.pi
    return S, E, 5 * np.sqrt(G / 3) * cap / G**2


def test_solid_angle_and_form_factor_vs_brute_force():
    rng = np.random.default_rng(7)
    polys = polygon_family(seed=11, count=2000)
    used_s, used_e, rel_s, rel_e = [], [], [], []
    for P in polys:
        S_ref, E_ref, tol = _brute_force(P, rng)
        S, E = pg.solid_angle(P), pg.form_factor(P)
        assert S >= 0 and E >= 0
        used_s.append(abs(S - S_ref) / (0.01 * S_ref + tol))
        used_e.append(abs(E - E_ref) / (0.01 * E_ref + tol / np.pi))
        rel_s.append(abs(S - S_ref) / S_ref)
        if E_ref > 0:
            rel_e.append(abs(E - E_ref) / E_ref)
        assert abs(S - S_ref) <= 0.01 * S_ref + tol, (P, S, S_ref)
        assert abs(E - E_ref) <= 0.01 * E_ref + tol / np.pi, (P, E, E_ref)
    print(f"\nvs brute force, {len(polys)} polygons: median rel. error S {np.median(rel_s):.1e}, "
          f"E {np.median(rel_e):.1e}; largest fraction of the tolerance used S {max(used_s):.2f}, E {max(used_e):.2f}")


def _rect(a, b, d, cx=0.0, cy=0.0):
    """Rectangle [cx-a, cx+a] x [cy-b, cy+b] at height d, facing the origin (CCW seen from below)."""
    return np.array([[cx - a, cy - b, d], [cx - a, cy + b, d], [cx + a, cy + b, d], [cx + a, cy - b, d]])


def _corner_form_factor(X, Y):
    """Differential-area-to-parallel-rectangle form factor, rectangle corner above the point."""
    A, B = np.sqrt(1 + X * X), np.sqrt(1 + Y * Y)
    return (X / A * np.arctan(Y / A) + Y / B * np.arctan(X / B)) / (2 * np.pi)


@pytest.mark.parametrize("a,b,d", [(1.0, 1.0, 1.0), (0.5, 2.0, 3.0), (1e-3, 2e-3, 1.0), (50.0, 20.0, 0.1)])
def test_rectangle_head_on_closed_forms(a, b, d):
    P = _rect(a, b, d)
    omega = 4 * np.arctan(a * b / (d * np.sqrt(a * a + b * b + d * d)))
    E = 4 * _corner_form_factor(a / d, b / d)
    assert pg.faces_origin(P)
    assert pg.solid_angle(P) == pytest.approx(omega, rel=1e-12)
    assert pg.form_factor(P) == pytest.approx(E, rel=1e-12)


def test_hemisphere_covering_polygon():
    P = _rect(1e7, 1e7, 1.0)
    assert pg.solid_angle(P) == pytest.approx(2 * np.pi, rel=1e-6)
    assert pg.form_factor(P) == pytest.approx(1.0, rel=1e-6)


def test_below_horizon_has_no_form_factor_and_split_conserves_solid_angle():

    for P in polygon_family(seed=5, count=300):
        up, low = pg.split_at_horizon(P)
        total = pg.solid_angle(up) + pg.solid_angle(low)
        assert total == pytest.approx(pg.solid_angle(P), rel=1e-9, abs=1e-12)

        below = P.copy()
        below[:, 2] = -np.abs(below[:, 2]) - 1e-3
        assert pg.form_factor(below) == 0.0



def test_clip_vertex_counts():
    quad = _rect(1, 1, 1) + [0, 0, -1.0]  # on the horizon plane exactly: degenerate
    assert len(pg.clip_to_upper(quad)) == 4  # vertices with z == 0 count as inside (the docstring)
    tilted = np.array([[1, -1, -1], [1, 1, -1], [1, 1, 1], [1, -1, 1.0]])
    assert len(pg.clip_to_upper(tilted)) == 4
    corner = np.array([[1, 0, -1], [1, 1, 0.5], [1, -1, 0.5], [1, 0, 2.0]])  # cut off one corner
    assert len(pg.clip_to_upper(corner)) == 5


def test_to_local_puts_wo_on_z():
    rng = np.random.default_rng(1)
    for _ in range(200):
        wo = rng.normal(size=3)
        wo /= np.linalg.norm(wo)
        F = pg.local_frame(wo)
        assert np.allclose(F @ F.T, np.eye(3), atol=1e-12)
        assert np.allclose(pg.to_local(wo[None], wo), [[0, 0, 1]], atol=1e-12)
        assert np.linalg.det(F) == pytest.approx(1.0)
