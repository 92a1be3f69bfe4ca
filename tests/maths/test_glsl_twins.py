"""GLSL functions against their numpy twins, on the same float32 inputs, through compute shaders.

The numpy twin runs in float64 on the float32-rounded inputs, so the difference measures the
shader's float32 arithmetic. Criterion: relative difference <= 1e-4 where the value exceeds
1e-6, plus, for the polygon measures, an absolute floor that float32 cancellation makes
unavoidable: the edge sum of E adds O(1) terms (|error| ~ 1e-7 each) to get a value that can be
far smaller (a sliver along the horizon). Polygons seen almost edge-on (plane within 2e-3 of
the vertex distance from the point) are ill-conditioned for any float32 method (near the plane
the solid angle jumps between 0, a corner angle, pi and 2pi as the point's projection crosses
the outline); for those only finiteness and signs are asserted and the difference is printed.
"""

import numpy as np
import pytest

from ltsd.maths import ltsd as lt
from ltsd.maths import phase as ph
from ltsd.maths import polygon as pg
from ltsd.gpu.compute import run_kernel
from polygon_cases import (
    COND, GLSL_READ_POLY, POLY_MAX, degenerate_polygons, pack, polygon_family, rel_report,
    unpack_row, well_conditioned
)

N = 10_000
@pytest.fixture(scope="module")
def polys():
    P = polygon_family(seed=21, count=N) + degenerate_polygons()
    packed = pack(P)
    P = [unpack_row(r) for r in packed]
    return packed, P, well_conditioned(P)


def test_hg(ctx):
    rng = np.random.default_rng(0)
    x = np.stack([rng.uniform(-1, 1, N), rng.uniform(-0.995, 0.995, N)], 1).astype(np.float32)
    x[:8] = [[1, 0.99], [-1, 0.99], [1, -0.99], [-1, -0.99], [0, 0], [1, 0], [0.5, 0.995], [-1, 0.995]]
    r = run_kernel(ctx, "void kernel(uint i) { OUT(y, i, 0) = hg(IN(x, i, 0), IN(x, i, 1)); }",
                   {"x": x}, {"y": 1}, includes=["phase.glsl"])
    x64 = x.astype(np.float64)
    rel_report("hg", r["y"][:, 0], ph.hg(x64[:, 0], x64[:, 1]))


def test_ltc_eval(ctx):
    rng = np.random.default_rng(1)
    w = rng.normal(size=(N, 3))
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    w[:4] = [[0, 0, 1], [0, 0, -1], [1, 0, 0], [0, 1, 1e-6]]
    a = 10 ** rng.uniform(-2, 0.5, N)
    x = np.column_stack([w, a]).astype(np.float32)
    r = run_kernel(ctx, "void kernel(uint i) { OUT(y, i, 0) = ltc_eval(vec3(IN(x, i, 0), IN(x, i, 1), IN(x, i, 2)), IN(x, i, 3)); }",
                   {"x": x}, {"y": 1}, includes=["phase.glsl"])
    x64 = x.astype(np.float64)
    rel_report("ltc_eval", r["y"][:, 0], ph.ltc_eval(x64[:, :3], x64[:, 3]))


def test_clip_and_split(ctx, polys):
    packed, P, _ = polys
    body = GLSL_READ_POLY + """
    void kernel(uint i) {
        vec3 P[POLY_MAX]; int n = read_poly(i, P);
        vec3 U[POLY_MAX]; vec3 L[POLY_MAX]; int nu; int nl;
        split_at_horizon(P, n, U, nu, L, nl);
        vec3 C[POLY_MAX]; int nc = clip_to_upper(P, n, C);
        OUT(n, i, 0) = float(nu); OUT(n, i, 1) = float(nl); OUT(n, i, 2) = float(nc);
        for (int k = 0; k < POLY_MAX; ++k) for (int j = 0; j < 3; ++j) {
            OUT(u, i, 3 * k + j) = U[k][j]; OUT(l, i, 3 * k + j) = L[k][j];
        }
    }"""
    r = run_kernel(ctx, body, {"poly": packed}, {"n": 3, "u": 3 * POLY_MAX, "l": 3 * POLY_MAX}, includes=["polygon.glsl"])
    worst = 0.0
    for i, Pi in enumerate(P):
        up, low = pg.split_at_horizon(Pi)
        assert int(r["n"][i, 0]) == len(up) and int(r["n"][i, 2]) == len(up) and int(r["n"][i, 1]) == len(low), i
        scale = np.abs(Pi).max()
        for got, ref in ((r["u"][i], up), (r["l"][i], low)):
            d = np.abs(got[:3 * len(ref)].reshape(-1, 3) - ref).max() if len(ref) else 0.0
            worst = max(worst, d / scale)
    print(f"\nclip/split: {len(P)} polygons, vertex counts identical, max vertex diff {worst:.1e} x polygon scale")
    assert worst < 1e-6


def test_solid_angle_form_factor_vector_form_factor(ctx, polys):
    packed, P, well = polys
    body = GLSL_READ_POLY + """
    void kernel(uint i) {
        vec3 P[POLY_MAX]; int n = read_poly(i, P);
        OUT(s, i, 0) = solid_angle(P, n);
        OUT(e, i, 0) = form_factor(P, n);
        vec3 F = vector_form_factor(P, n);
        OUT(f, i, 0) = F.x; OUT(f, i, 1) = F.y; OUT(f, i, 2) = F.z;
        OUT(o, i, 0) = faces_origin(P, n) ? 1.0 : 0.0;
    }"""
    r = run_kernel(ctx, body, {"poly": packed}, {"s": 1, "e": 1, "f": 3, "o": 1}, includes=["polygon.glsl"])
    S = np.array([pg.solid_angle(p) for p in P])
    E = np.array([pg.form_factor(p) for p in P])
    F = np.array([pg.vector_form_factor(p) for p in P])
    print(f"\n{int(well.sum())} well-conditioned polygons, {int((~well).sum())} seen edge-on: plane within {COND:g} x vertex distance of the point")
    rel_report("solid_angle", r["s"][:, 0], S, mask=well)
    rel_report("form_factor", r["e"][:, 0], E, atol=2e-6, mask=well)
    Fn = np.linalg.norm(F, axis=1)
    rel_report("vector_form_factor (|difference| vs |F|)", np.linalg.norm(r["f"] - F, axis=1) + Fn, Fn, atol=2e-6, mask=well)
    _ill_report("solid_angle", r["s"][:, 0], S, well)
    _ill_report("form_factor", r["e"][:, 0], E, well)
    assert np.all(r["s"] >= 0) and np.all(r["e"] >= 0)
    agree = (r["o"][:, 0] > 0.5) == np.array([pg.faces_origin(p) for p in P])
    assert agree[well].all()


def _ill_report(name, gl, ref, well):
    assert np.all(np.isfinite(gl)) and np.all(gl >= 0)
    d = np.abs(np.asarray(gl, float) - ref)[~well]
    print(f"{name}, ill-conditioned polygons: max abs diff {d.max() if d.size else 0:.2e}, median {np.median(d) if d.size else 0:.1e}")


def test_ltsd_integral(ctx, polys):
    packed, P, well = polys
    rng = np.random.default_rng(5)
    params = np.column_stack([10 ** rng.uniform(-1.5, 0.3, (N + len(degenerate_polygons()), 1)),
                              rng.uniform(0, 0.2, (len(P), 1)), rng.uniform(-0.5, 1.0, (len(P), 1)),
                              10 ** rng.uniform(-1.5, 0.3, (len(P), 1)),
                              rng.uniform(0, 0.2, (len(P), 1)), rng.uniform(0, 1.0, (len(P), 1))])
    params[::2, 5] = -1.0  # paper form: the lower hemisphere is the peak lobe on even rows
    body = GLSL_READ_POLY + """
    void kernel(uint i) {
        vec3 P[POLY_MAX]; int n = read_poly(i, P);
        vec3 up = vec3(IN(par, i, 0), IN(par, i, 1), IN(par, i, 2));
        vec3 lo = vec3(IN(par, i, 3), IN(par, i, 4), IN(par, i, 5));
        OUT(y, i, 0) = ltsd_integral(P, n, up, lo);
        vec2 E = split_form_factors(P, n, up.x, lo.x);
        OUT(e, i, 0) = E.x; OUT(e, i, 1) = E.y;
    }"""
    r = run_kernel(ctx, body, {"poly": packed, "par": params}, {"y": 1, "e": 2}, includes=["ltsd.glsl"])
    p32 = params.astype(np.float32).astype(np.float64)
    aff = np.array([lt.ltsd_integral(p, q.reshape(2, 3)) for p, q in zip(P, p32)])
    E = np.array([lt.split_form_factors(p, q[0], q[3]) for p, q in zip(P, p32)])
    rel_report("split_form_factors (upper)", r["e"][:, 0], E[:, 0], atol=2e-6, mask=well)
    rel_report("split_form_factors (lower)", r["e"][:, 1], E[:, 1], atol=2e-6, mask=well)
    rel_report("ltsd_integral affine", r["y"][:, 0], aff, atol=2e-6, mask=well)
    _ill_report("ltsd_integral affine", np.abs(r["y"][:, 0]), np.abs(aff), well)


@pytest.mark.parametrize("name", ["cosine", "inverse_cosine"])
def test_samplers_and_pdfs(ctx, name):
    rng = np.random.default_rng(2)
    u = rng.random((N, 2)).astype(np.float32)
    u[:4] = [[0, 0], [0.999999, 0.999999], [0.5, 0], [0.25, 1.0]]
    r = run_kernel(ctx, f"""void kernel(uint i) {{
        vec3 w = sample_{name}(vec2(IN(u, i, 0), IN(u, i, 1)));
        OUT(w, i, 0) = w.x; OUT(w, i, 1) = w.y; OUT(w, i, 2) = w.z; OUT(p, i, 0) = pdf_{name}(w); }}""",
                   {"u": u}, {"w": 3, "p": 1}, includes=["phase.glsl"])
    w_ref = getattr(ph, f"sample_{name}")(u.astype(np.float64))
    d = np.abs(r["w"] - w_ref).max()
    print(f"\nsample_{name}: max abs direction diff {d:.1e}")
    assert d < 2e-4 and np.all(np.isfinite(r["w"]))  # absolute: components near 0 have no relative scale
    pdf_ref = getattr(ph, f"pdf_{name}")(r["w"].astype(np.float64))
    rel_report(f"pdf_{name}", r["p"][:, 0], pdf_ref)


def test_local_frame(ctx):
    rng = np.random.default_rng(3)
    wo = rng.normal(size=(N, 3))
    wo /= np.linalg.norm(wo, axis=1, keepdims=True)
    wo[:4] = [[0, 0, 1], [0, 0, -1], [0, 0, -1 + 1e-7], [1, 0, 0]]
    wo /= np.linalg.norm(wo, axis=1, keepdims=True)
    v = rng.normal(size=(N, 3))
    x = np.column_stack([wo, v]).astype(np.float32)
    r = run_kernel(ctx, """void kernel(uint i) {
        mat3 F = local_frame(vec3(IN(x, i, 0), IN(x, i, 1), IN(x, i, 2)));
        vec3 l = to_local(vec3(IN(x, i, 3), IN(x, i, 4), IN(x, i, 5)), F);
        OUT(y, i, 0) = l.x; OUT(y, i, 1) = l.y; OUT(y, i, 2) = l.z; }""", {"x": x}, {"y": 3}, includes=["polygon.glsl"])
    x64 = x.astype(np.float64)
    ref = np.array([pg.to_local(xi[None, 3:], xi[:3])[0] for xi in x64])
    d = np.abs(r["y"] - ref).max()
    print(f"\nto_local: max abs diff {d:.1e} (|v| ~ 1)")
    assert d < 1e-4 and np.all(np.isfinite(r["y"]))


def test_polygon_closest_point(ctx, polys):
    """polygon_closest_point (polygon.glsl) against its twin on the polygon family (non-degenerate
    ones: the normal and plane distance come from the float64 polygon, as the pass passes them).
    Where the foot is within rounding of an edge, float32 may take the other side of the inside
    test (a jump of that rounding's size): 99.9 % within 1e-5 of the vertex distance (measured
    max 2.4e-4)."""
    packed, P, well = polys
    rows, ref, keep = [], [], []
    for i, p in enumerate(P):
        N = pg.polygon_normal(p)
        nn = np.linalg.norm(N)
        if nn == 0 or not well[i]:
            continue
        nh = N / nn
        keep.append(i)
        rows.append(np.r_[nh, np.dot(nh, p[0])])
        ref.append(pg.polygon_closest_point(p, len(p), nh, float(np.dot(nh, p[0]))))
    body = GLSL_READ_POLY + """
    void kernel(uint i) {
        vec3 P[POLY_MAX]; int n = read_poly(i, P);
        vec3 q = polygon_closest_point(P, n, vec3(IN(nh, i, 0), IN(nh, i, 1), IN(nh, i, 2)), IN(nh, i, 3));
        OUT(q, i, 0) = q.x; OUT(q, i, 1) = q.y; OUT(q, i, 2) = q.z;
    }"""
    r = run_kernel(ctx, body, {"poly": packed[keep], "nh": np.array(rows, np.float32)}, {"q": 3}, includes=["polygon.glsl"])
    ref = np.array(ref)
    scale = np.array([np.linalg.norm(P[i], axis=1).max() for i in keep])
    d = np.linalg.norm(r["q"] - ref, axis=1) / scale
    print(f"\npolygon_closest_point: {len(keep)} polygons, max |difference| / vertex distance {d.max():.1e}")
    assert np.percentile(d, 99.9) < 1e-5 and d.max() < 1e-3
