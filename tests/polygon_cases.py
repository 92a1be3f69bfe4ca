"""Random convex polygons for tests: sizes, distances, orientations, horizon cases, degeneracies."""

from __future__ import annotations

import numpy as np

from ltsd.maths import polygon as pg

POLY_MAX = 9


def _frame(n):
    n = n / np.linalg.norm(n)
    t = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    t /= np.linalg.norm(t)
    return t, np.cross(n, t)


def random_convex_polygon(rng, k=None, *, distance=None, size=None, edge_on=False):
    """A planar convex polygon (k vertices, CCW about its normal) somewhere around the origin."""
    k = int(rng.integers(3, 9)) if k is None else k
    d = rng.normal(size=3)
    d /= np.linalg.norm(d)
    dist = 10.0 ** rng.uniform(-2, 2) if distance is None else distance
    rel = 10.0 ** rng.uniform(-2.5, 1.5) if size is None else size  # size relative to distance
    centre = d * dist
    normal = rng.normal(size=3)
    if edge_on:  # normal nearly perpendicular to the viewing direction
        normal = normal - np.dot(normal, d) * d + rng.normal(scale=1e-3) * d
    t, b = _frame(normal)
    ang = np.sort(rng.uniform(0, 2 * np.pi, size=k))
    # keep the polygon strictly convex and non-degenerate: minimum angular gap
    ang = np.sort(np.linspace(0, 2 * np.pi, k, endpoint=False) + rng.uniform(0, 2 * np.pi / k * 0.8, size=k)) + rng.uniform(0, 2 * np.pi)
    ea, eb = rel * dist * rng.uniform(0.3, 1.0, size=2)
    P = centre + np.outer(ea * np.cos(ang), t) + np.outer(eb * np.sin(ang), b)
    return P


def polygon_family(seed, count):
    """A mix: generic, tiny, huge, edge-on, straddling, vertex on the horizon, vertex on +-z axis."""
    rng = np.random.default_rng(seed)
    polys = []
    for i in range(count):
        kind = i % 8
        if kind == 0:
            P = random_convex_polygon(rng, size=10.0 ** rng.uniform(-3, -1.5))  # tiny
        elif kind == 1:
            P = random_convex_polygon(rng, size=10.0 ** rng.uniform(1, 2.5))  # huge
        elif kind == 2:
            P = random_convex_polygon(rng, edge_on=True)
        elif kind == 3:  # straddling the horizon: centre near z = 0
            P = random_convex_polygon(rng)
            P[:, 2] -= P[:, 2].mean()
        elif kind == 4:  # one vertex exactly on the horizon
            P = random_convex_polygon(rng)
            P[:, 2] -= P[int(rng.integers(len(P))), 2]
        elif kind == 5:  # one vertex exactly on the z axis (direction z = +-1)
            P = random_convex_polygon(rng)
            j = int(rng.integers(len(P)))
            P[:, :2] -= P[j, :2]
        else:
            P = random_convex_polygon(rng)
        polys.append(P)
    return polys


def degenerate_polygons():
    """Zero-length edges, collinear vertices, on-horizon and on-axis vertices, origin in plane."""
    base = np.array([[-0.5, -0.5, 1.0], [0.5, -0.5, 1.0], [0.5, 0.5, 1.0], [-0.5, 0.5, 1.0]])
    out = [
        np.array([base[0], base[1], base[1], base[2], base[3]]),  # duplicated vertex
        np.array([base[0], 0.5 * (base[0] + base[1]), base[1], base[2], base[3]]),  # collinear
        np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0]]),  # vertex on +z
        np.array([[0.0, 0.0, -1.0], [0.0, 1.0, -1.0], [1.0, 0.0, -1.0]]),  # vertex on -z
        np.array([[1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [1.0, 1.0, 1.0], [1.0, -1.0, 1.0]]),  # edge on horizon
        np.array([[1.0, -1.0, -1.0], [1.0, 1.0, -1.0], [1.0, 1.0, 0.0], [1.0, -1.0, 0.0]]),  # below, touching
        np.array([[1.0, 0.0, -1.0], [1.0, 0.0, 1.0], [2.0, 0.0, 1.0], [2.0, 0.0, -1.0]]),  # plane through origin
        np.array([[1.0, 1.0, 1.0], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0]]),  # all vertices equal
        np.array([[1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [3.0, 0.0, 0.0]]),  # collinear through horizon
    ]
    return out


def pack(polys, dtype=np.float32):
    """(m, 1 + 3*POLY_MAX) rows: vertex count, then vertices (zero padded)."""
    out = np.zeros((len(polys), 1 + 3 * POLY_MAX), dtype=dtype)
    for i, P in enumerate(polys):
        out[i, 0] = len(P)
        out[i, 1:1 + 3 * len(P)] = np.asarray(P).reshape(-1)
    return out


def unpack_row(row):
    n = int(row[0])
    return np.asarray(row[1:1 + 3 * n], dtype=np.float64).reshape(n, 3)


GLSL_READ_POLY = """
int read_poly(uint i, out vec3 P[POLY_MAX]) {
    int n = int(IN(poly, i, 0));
    for (int k = 0; k < POLY_MAX; ++k) P[k] = vec3(IN(poly, i, 1 + 3 * k), IN(poly, i, 2 + 3 * k), IN(poly, i, 3 + 3 * k));
    return n;
}
"""


# the GLSL-vs-numpy criterion of tests/maths/test_glsl_twins.py, shared by the other twin tests
RTOL = 1e-4
THRESHOLD = 1e-6
COND = 2e-3  # plane distance / polygon size below which float32 measures are ill-conditioned


def well_conditioned(P):
    """Plane at least COND x (largest vertex distance) from the point, or a degenerate polygon.

    Seen edge-on, a polygon's measures depend on that plane distance h while float32 rounds its
    vertices at the scale of their distance r: the condition number is ~ r / h."""
    out = []
    for p in P:
        N = pg.polygon_normal(p)
        nn = np.linalg.norm(N)
        size = np.linalg.norm(p, axis=1).max() + 1e-300  # float32 rounding scale of the vertices
        out.append(nn == 0 or abs(np.dot(N / nn, p.mean(0))) > COND * size)
    return np.array(out)


def rel_report(name, gl, ref, *, atol=0.0, mask=None):
    """Print and assert the GLSL-vs-numpy criterion: |gl - ref| <= RTOL |ref| + atol on every value
    (only where `mask`; the values left out, edge-on polygons, have their max |diff| printed)."""
    gl = np.asarray(gl, np.float64)
    ref = np.asarray(ref, np.float64)
    assert np.all(np.isfinite(gl)), f"{name}: NaN/Inf in GLSL output"
    mask = np.ones(gl.shape, bool) if mask is None else np.asarray(mask, bool)
    big = (np.abs(ref) > THRESHOLD) & mask
    rel = np.abs(gl[big] - ref[big]) / np.abs(ref[big])
    bad = (np.abs(gl - ref) > RTOL * np.abs(ref) + atol) & mask
    ill = np.abs(gl - ref)[~mask]
    print(f"\n{name}: n={gl.size}, max rel diff (|value|>{THRESHOLD:g}) {rel.max() if rel.size else 0:.2e}, "
          f"99.9th pct {np.percentile(rel, 99.9) if rel.size else 0:.2e}, max abs diff {np.abs(gl - ref)[mask].max():.2e}, "
          f"over {RTOL:g} rel + {atol:g} abs: {int(bad.sum())}"
          + (f"; {int((~mask).sum())} edge-on: max abs diff {ill.max():.2e}" if ill.size else ""))
    assert not bad.any(), f"{name}: {int(bad.sum())} values outside tolerance"
