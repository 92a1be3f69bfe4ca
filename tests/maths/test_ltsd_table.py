"""The shipped LTSD (HG) tables against independent references (issue 3's acceptance checks).

- hg_integral_reference (the brute-force HG integral) against S/4pi, an area-space scipy dblquad
  and a closed-form polar antiderivative (HG's CDF) — none of them share its code;
- pointwise errors of the affine table *between* grid points, with scipy quad in theta;
- median relative error of integral_A p over a random quad family, through the public
  ltsd.maths.ltsd_table.analytic_in_scatter(P_world, wo, g) against hg_integral_reference;
- g = 0 reproduces S/4pi; mirror symmetry g <-> -g; energy shares; metadata;
- GLSL ltsd_fetch and analytic_in_scatter against their numpy twins (LTSDTable.params and
  ltsd_integral) on >= 10,000 random (polygon, wo, g), through a compute shader with the table
  texture bound. Criterion as in tests/maths/test_glsl_twins.py (its mask and constants imported from
  there): relative difference <= 1e-4 where the value exceeds 1e-6, plus the absolute floor
  2e-6 that float32 cancellation in the form-factor edge sums makes unavoidable, on the
  well-conditioned polygons (plane farther than 2e-3 x vertex distance from the point); the
  edge-on rest is only checked for finiteness and sign, and printed;
- a --quick fit reproduces the shipped parameters at its g values (so the file comes from the
  program); table loading errors.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy import integrate

from ltsd.maths import ltsd as lt
from ltsd.maths import ltsd_table as lt_table
from ltsd.maths import phase as ph
from ltsd.maths import polygon as pg
from ltsd.reference.polar_rule import hg_integral_reference
from ltsd.fit_tables import ltsd_validate as V
from ltsd.gpu.tables import table_textures
from ltsd.gpu.shaders import build_program, compose
from ltsd.maths.tables import LTSD_KIND, TableError, lerp_index, load_ltsd, save_table
from ltsd.scene.limits import FORMS
from polygon_cases import (
    GLSL_READ_POLY, RTOL, THRESHOLD, degenerate_polygons, pack, polygon_family, unpack_row, well_conditioned
)

QUICK_TOL = 1e-6  # relative (floor 1e-9 absolute): Brent's tolerance in log alpha is ~1e-8


@pytest.fixture(scope="module")
def tables():
    return {f: load_ltsd(f) for f in FORMS}


def _random_rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.diag(r))


def _unit(rng, n):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


# --------------------------------------------------------------------------- the reference


def test_reference_isotropic_equals_solid_angle():
    P = [p for p in polygon_family(seed=31, count=64) if pg.solid_angle(p) > 1e-9]
    rng = np.random.default_rng(4)
    worst = 0.0
    for p, wo in zip(P, _unit(rng, len(P))):
        worst = max(worst, abs(hg_integral_reference(p, wo, 0.0) * 4 * np.pi / pg.solid_angle(p) - 1))
    print(f"\nreference at g = 0 vs S/4pi: max rel diff {worst:.1e} over {len(P)} polygons")
    assert worst < 1e-8


def _hg_cdf_polar(t, gam):
    """integral_0^t HG(cos t', gam) sin t' dt' (peak at t = 0): HG's CDF in mu, times 1/(2 pi)."""
    if gam == 0.0:
        return (1 - np.cos(t)) / (4 * np.pi)
    d = np.sqrt(1 + gam * gam - 2 * gam * np.cos(t))
    cdf = (1 - gam * gam) / (2 * gam) * (1 / d - 1 / (1 + gam))  # HG's CDF F(mu = cos t) from mu = -1
    return (1 - cdf) / (2 * np.pi)


@pytest.mark.parametrize("g", [0.5, 0.95, 0.999, -0.99])
def test_reference_against_polar_antiderivative(g):
    # a regular hexagon in the plane z = -h (the peak side for g > 0; z = +h for g < 0), centred
    # slightly off the axis: integral = int dphi G(t(phi)), G from HG's CDF, t(phi) the boundary,
    # by scipy quad — independent of the reference's code.
    h, R, off = 1.0, 0.3, np.array([0.05, -0.02])
    ang = np.linspace(0, 2 * np.pi, 7)[:-1]
    xy = off + R * np.stack([np.cos(ang), np.sin(ang)], 1)
    zs = -h if g >= 0 else h
    P = np.column_stack([xy, np.full(6, zs)])
    gam = abs(g)

    def boundary(phi):  # distance from the axis to the hexagon outline along azimuth phi
        d = np.array([np.cos(phi), np.sin(phi)])
        best = np.inf
        for i in range(6):
            a, b = xy[i], xy[(i + 1) % 6]
            M = np.column_stack([d, a - b])
            if abs(np.linalg.det(M)) < 1e-15:
                continue
            s, u = np.linalg.solve(M, a)
            if s > 0 and -1e-12 <= u <= 1 + 1e-12:
                best = min(best, s)
        return best

    brk = np.sort(np.mod(np.arctan2(xy[:, 1], xy[:, 0]), 2 * np.pi))
    edges = np.concatenate([[0.0], brk, [2 * np.pi]])
    val = sum(integrate.quad(lambda phi: _hg_cdf_polar(np.arctan(boundary(phi) / h), gam), a, b,
                             epsabs=0, epsrel=1e-12, limit=200)[0] for a, b in zip(edges[:-1], edges[1:]))
    wo = np.array([0.0, 0.0, 1.0])
    got = hg_integral_reference(P, wo, g)
    print(f"\ng = {g}: reference {got:.12g}, polar antiderivative {val:.12g}, rel diff {abs(got / val - 1):.1e}")
    assert got == pytest.approx(val, rel=1e-8)


@pytest.mark.parametrize("case", range(4))
def test_reference_against_area_quadrature(case):
    # an off-axis quad integrated over its own area with scipy dblquad: p(mu) cos(theta_light) / r^2 dA
    rng = np.random.default_rng(100 + case)
    g = [0.6, -0.8, 0.9, 0.3][case]
    c = _unit(rng, 1)[0] * rng.uniform(0.5, 2.0)
    n = -c / np.linalg.norm(c) + 0.4 * rng.normal(size=3)
    n /= np.linalg.norm(n)
    t = np.cross(n, [1.0, 0, 0])
    t /= np.linalg.norm(t)
    b = np.cross(n, t)
    ea, eb = rng.uniform(0.2, 0.8, 2)
    P = np.array([c - ea * t - eb * b, c + ea * t - eb * b, c + ea * t + eb * b, c - ea * t + eb * b])
    wo = _unit(rng, 1)[0]

    def f(v, u):
        x = c + u * ea * t + v * eb * b
        r2 = x @ x
        w = x / np.sqrt(r2)
        return ph.hg(-np.dot(w, wo), g) * abs(np.dot(n, w)) / r2 * ea * eb

    val = integrate.dblquad(f, -1, 1, -1, 1, epsabs=0, epsrel=1e-10)[0]
    got = hg_integral_reference(P, wo, g)
    print(f"\ncase {case}, g = {g}: reference {got:.12g}, area dblquad {val:.12g}, rel diff {abs(got / val - 1):.1e}")
    assert got == pytest.approx(val, rel=1e-8)


# --------------------------------------------------------------------------- metadata, structure


@pytest.mark.parametrize("form", FORMS)
def test_metadata_and_structure(tables, form):
    t = tables[form]
    m = t.meta
    assert m["kind"] == LTSD_KIND and m["form"] == form and not m.get("placeholder", False)
    assert m["g_max"] >= 0.99 and t.g_max == pytest.approx(m["g_max"])
    n = len(t.g)
    assert m["grid"]["n"] == n and n >= 129
    assert np.allclose(np.diff(t.g), t.g[1] - t.g[0], rtol=0, atol=1e-12) and t.g[0] == -t.g[-1]
    assert 0.0 in t.g
    for key in ("model", "norm", "integration", "fit_settings", "generator", "energy"):
        assert m[key], key
    assert m["generator"]["module"] == "ltsd.fit_tables.fit_ltsd" and m["generator"]["version"] >= 1
    fe = m["fit_errors"]
    assert np.allclose(fe["g"], t.g) and all(len(fe[h][k]) == n for h in ("upper", "lower", "sphere")
                                             for k in ("rel_rms", "l2_rel", "max_rel"))
    # mirror symmetry of the rows: row(-g) = row(g) with the hemispheres swapped
    half = n // 2
    assert np.array_equal(t.rows[:half], t.rows[::-1][:half][:, ::-1])
    assert np.all(t.rows[:, :, 0] > 0)
    # every row is a non-negative density on its hemisphere (checked on a dense theta grid)
    th = np.concatenate([np.geomspace(1e-6, 1e-2, 400), np.linspace(1e-2, np.pi / 2, 2000)])
    w = np.stack([np.sin(th), 0 * th, np.cos(th)], -1)
    for row in t.rows.reshape(-1, 3):
        assert np.min(row[1] + row[2] * ph.ltc_eval(w, row[0])) >= 0.0, row
    if form == "paper":
        ts = m["tail_scale"]
        assert ts["choice"] in ts["options"] and ts["measured"]
        with np.load(t.path) as z:
            paper = z["paper_params"]
        assert np.allclose(np.array([lt.paper_to_affine(p) for p in paper]), t.rows, rtol=1e-12, atol=1e-15)
        # Eq. 21's roles: for g > 0 the upper row is a tail lobe (c >= 0), the lower row a peak lobe (a = 0)
        pos = t.g > 0
        assert np.all(paper[pos, 0, 2] >= 0) and np.all(paper[pos, 1, 2] < 0) and np.all(t.rows[pos, 1, 1] == 0)


@pytest.mark.parametrize("form", FORMS)
def test_energy_shares(tables, form):
    # 2 pi a + b = integral of HG over the hemisphere, by scipy quad in mu (not the fit's closed form)
    t = tables[form]
    for i in range(0, len(t.g), 16):
        g = float(t.g[i])
        up = integrate.quad(lambda mu: 2 * np.pi * ph.hg(mu, g), -1, 0, epsabs=0, epsrel=1e-12, limit=200)[0]
        lo = integrate.quad(lambda mu: 2 * np.pi * ph.hg(mu, g), 0, 1, points=[1 - 1e-3, 1 - 1e-5],
                            epsabs=0, epsrel=1e-12, limit=200)[0]
        for (alpha, a, b), W in zip(t.rows[i], (up, lo)):
            assert 2 * np.pi * a + b == pytest.approx(W, rel=1e-9), (g, W)


# --------------------------------------------------------------------------- pointwise errors


def _pointwise(g, rows, lobe2=None):
    """{hemisphere: (relative RMS, ||q - p|| / ||p||)} by scipy quad in theta, breakpoints at the
    scales of the HG peak and the LTC lobes; lobe2: the two-lobe peak table's (beta, c, 0) rows."""
    out = {}
    lobe2 = np.array([[1.0, 0.0, 0.0]] * 2) if lobe2 is None else lobe2
    for hemi, (alpha, a, b), (beta, c, _) in zip(("upper", "lower"), rows, lobe2):
        sgn = -1.0 if hemi == "upper" else 1.0

        def pq(th):
            w = np.array([np.sin(th), 0.0, np.cos(th)])
            return ph.hg(sgn * np.cos(th), g), a + b * ph.ltc_eval(w, alpha) + c * ph.ltc_eval(w, beta)

        pts = sorted({x for x in (0.25 * (1 - abs(g)), 1 - abs(g), 4 * (1 - abs(g)), alpha, 0.25 * alpha, 4 * alpha,
                                  beta, 0.25 * beta, 4 * beta) if 0 < x < np.pi / 2})
        kw = dict(points=pts, epsabs=0, epsrel=1e-9, limit=400)
        r2 = integrate.quad(lambda th: ((lambda p, q: ((q - p) / p) ** 2)(*pq(th))) * np.sin(th), 0, np.pi / 2, **kw)[0]
        e2 = integrate.quad(lambda th: ((lambda p, q: (q - p) ** 2)(*pq(th))) * np.sin(th), 0, np.pi / 2, **kw)[0]
        f2 = integrate.quad(lambda th: pq(th)[0] ** 2 * np.sin(th), 0, np.pi / 2, **kw)[0]
        out[hemi] = (np.sqrt(r2), np.sqrt(e2 / f2))  # the 2 pi of dw cancels in both
    return out


def _between_grid(t, gmax_abs, step=6):
    mids = 0.5 * (t.g[1:] + t.g[:-1])
    sel = mids[np.abs(mids) <= gmax_abs]
    return np.unique(np.concatenate([sel[::step], sel[-3:], sel[:3], sel[np.argsort(np.abs(np.abs(sel) - 0.9))[:2]]]))


def _peak_tail(g, e):
    return (e["lower"], e["upper"]) if g >= 0 else (e["upper"], e["lower"])


@pytest.fixture(scope="module")
def pointwise_between(tables):
    """(g, peak, tail) errors of the one-lobe affine table (ltsd_hg_affine.npz)."""
    t = tables["affine"]
    return [(float(g), *_peak_tail(g, _pointwise(float(g), t.params(float(g))))) for g in _between_grid(t, 0.95)]


@pytest.fixture(scope="module")
def pointwise_between_two_lobes(tables):
    """(g, peak, tail) errors of the affine form with the two-lobe peak table (ltsd_hg_peak2.npz,
    render.peak = "two", the default), at the same g between grid points."""
    from ltsd.maths.tables import load_peak

    pk = load_peak()
    return [(float(g), *_peak_tail(g, _pointwise(float(g), *pk.params(float(g))))) for g in _between_grid(tables["affine"], 0.95)]


def test_pointwise_tail_between_grid_points(pointwise_between):
    worst_rel = max(t[0] for _, _, t in pointwise_between)
    worst_l2 = max(t[1] for _, _, t in pointwise_between)
    print(f"\naffine tail hemisphere, {len(pointwise_between)} g between grid points, |g| <= 0.95: "
          f"max relative RMS {worst_rel:.4f}, max ||q-p||/||p|| {worst_l2:.4f}")
    assert worst_rel <= 0.02 and worst_l2 <= 0.02


def test_pointwise_one_lobe_peak(pointwise_between):
    """One lobe: <= 7% up to |g| = 0.85, and not at 0.95 (its theta^-4 tail against HG's
    theta^-3: the reason for the second lobe, issue 10)."""
    sel = [(g, p) for g, p, _ in pointwise_between if abs(g) <= 0.85]
    worst = max(p[0] for _, p in sel)
    high = max(max(p) for g, p, _ in pointwise_between if abs(g) > 0.94)
    print(f"\none-lobe affine peak hemisphere: |g| <= 0.85 max relative RMS {worst:.4f}; near |g| = 0.95 {high:.4f}")
    assert worst <= 0.07 and high > 0.07


def test_pointwise_peak_between_grid_points_acceptance(pointwise_between_two_lobes):
    """Issue 3's acceptance on the shipped default (affine form, two-lobe peak table): both
    hemispheres' relative RMS and ||q-p||/||p|| at g between grid points, |g| <= 0.95."""
    worst = max(max(p) for _, p, _ in pointwise_between_two_lobes)
    g_worst = max(pointwise_between_two_lobes, key=lambda r: max(r[1]))[0]
    tail = max(max(t) for _, _, t in pointwise_between_two_lobes)
    print(f"\ntwo-lobe affine peak hemisphere, |g| <= 0.95: max pointwise error {worst:.4f} at g = {g_worst:+.4f}; "
          f"tail {tail:.4f}")
    assert worst <= 0.07 and tail <= 0.02


# --------------------------------------------------------------------------- polygon integrals

QUAD_G = (0.3, 0.7, 0.9, -0.9, 0.95)  # all between grid points


@pytest.fixture(scope="module")
def quad_errors():
    quads, kinds = V.quad_family(seed=5, count=180)
    rng = np.random.default_rng(8)
    errs = {f: {g: [] for g in QUAD_G} for f in FORMS + ("affine, two-lobe peak",)}
    for P in quads:  # random world orientation: wo = R z, polygon R P
        R = _random_rotation(rng)
        Pw, wo = P @ R.T, R[:, 2]
        ref = hg_integral_reference(Pw, wo, np.array(QUAD_G))
        for f in FORMS:
            for g, r in zip(QUAD_G, ref):
                errs[f][g].append(abs(lt_table.analytic_in_scatter(Pw, wo, g, form=f, peak="one") / r - 1))
        for g, r in zip(QUAD_G, ref):
            errs["affine, two-lobe peak"][g].append(abs(lt_table.analytic_in_scatter(Pw, wo, g, peak="two") / r - 1))
    return {f: {g: np.array(v) for g, v in d.items()} for f, d in errs.items()}


def test_quad_integral_median_errors(tables, quad_errors):
    for g in QUAD_G:
        k = int(np.searchsorted(tables["affine"].g, g))
        assert tables["affine"].g[k - 1] < g < tables["affine"].g[k]
    print()
    for f in quad_errors:
        for g in QUAD_G:
            e = quad_errors[f][g]
            print(f"{f:21s} g = {g:+.2f}: median {np.median(e):.4f}, 95th pct {np.percentile(e, 95):.4f} (180 quads)")
    for f in ("affine", "affine, two-lobe peak"):
        for g in QUAD_G:
            med = np.median(quad_errors[f][g])
            assert med <= (0.02 if abs(g) <= 0.9 else 0.05), (f, g, med)


def test_isotropic_g0(tables):
    rng = np.random.default_rng(12)
    P = [p for p in polygon_family(seed=13, count=200) if pg.solid_angle(p) > 1e-9]
    worst = 0.0
    for p in P:
        R = _random_rotation(rng)
        v = lt_table.analytic_in_scatter(p @ R.T, R[:, 2], 0.0)
        worst = max(worst, abs(v / (pg.solid_angle(p) / (4 * np.pi)) - 1))
    print(f"\naffine at g = 0 vs S/4pi: max rel diff {worst:.1e}")
    assert worst <= 1e-3


@pytest.mark.parametrize("form,peak", [("affine", "one"), ("affine", "two"), ("paper", "one")])
def test_mirror_symmetry(tables, form, peak):
    rng = np.random.default_rng(14)
    P = polygon_family(seed=15, count=240)
    t = tables[form]
    dg = t.g[1] - t.g[0]
    gs = rng.uniform(-0.999, 0.999, len(P))
    gs[:9] = [0.0, 1e-4, 0.5 * dg, t.g_max, 0.995, t.g[130], 0.9, 0.3, 0.95]
    if form == "paper":  # Algorithm 1 takes the g >= 0 branch at g = 0 exactly (tail upper, peak lower), so
        gs = np.where(np.abs(gs) < dg, 0.5, gs)  # the paper table is mirror-symmetric only for |g| >= one grid step
    worst = 0.0
    for p, g in zip(P, gs):
        wo = _unit(rng, 1)[0]
        mirrored = (p - 2 * np.outer(p @ wo, wo))[::-1]  # through the plane perpendicular to wo
        a, b = lt_table.analytic_in_scatter(p, wo, g, form=form, peak=peak), lt_table.analytic_in_scatter(mirrored, wo, -g, form=form, peak=peak)
        worst = max(worst, abs(a - b) / max(abs(a), 1e-300))
        assert a == pytest.approx(b, rel=1e-9, abs=1e-15)
    print(f"\n{form} (peak {peak}): ltsd_integral(P, wo, g) vs ltsd_integral(mirror(P), wo, -g): max rel diff {worst:.1e}")


# --------------------------------------------------------------------------- GLSL twins

N_GLSL = 10_000


# the GLSL under test: the project's files, or the standalone file `ltsd export-tables` writes
SOURCES = {"files": '#include "ltsd_table.glsl"\n#include "ltsd_peak.glsl"',
           "standalone ltsd_inscatter.glsl": None}


def _source(which):
    from ltsd.web.export import inscatter_glsl

    return SOURCES[which] if SOURCES[which] is not None else inscatter_glsl()


def _run_with_table(ctx, body, inputs, outputs, table, peak=None, source="files"):
    """Like ltsd.gpu.compute.run_kernel, plus the LTSD table texture and grid uniform bound (and the
    two-lobe peak table's, if given); `source` picks the GLSL under test (SOURCES)."""
    arrays = {k: np.ascontiguousarray(np.asarray(v, np.float32).reshape(len(v), -1)) for k, v in inputs.items()}
    n = len(next(iter(arrays.values())))
    decl, binding = [], 0
    for name, a in arrays.items():
        decl += [f"layout(std430, binding={binding}) readonly buffer In_{name} {{ float in_{name}[]; }};",
                 f"const int K_in_{name} = {a.shape[1]};"]
        binding += 1
    for name, k in outputs.items():
        decl += [f"layout(std430, binding={binding}) writeonly buffer Out_{name} {{ float out_{name}[]; }};",
                 f"const int K_out_{name} = {k};"]
        binding += 1
    main = "\n".join(["layout(local_size_x = 64) in;", _source(source)] + decl + [
        "#define IN(name, i, j) in_##name[int(i) * K_in_##name + (j)]",
        "#define OUT(name, i, j) out_##name[int(i) * K_out_##name + (j)]",
        f"const uint N_ITEMS = {n}u;", body,
        "void main() { uint i = gl_GlobalInvocationID.x; if (i < N_ITEMS) kernel(i); }"])
    prog = build_program(ctx, compute=compose(main, main_name="<test_ltsd_table>"))
    tex, tex_peak = table_textures(ctx, table.texture_arrays())["u_ltsd_table"], None
    if peak is None:
        tex.use(location=0)
        prog["u_ltsd_table"] = 0
        prog["u_ltsd_grid"] = table.uniforms()["u_ltsd_grid"]
    else:  # the peak kernel reads only the peak table
        tex_peak = table_textures(ctx, peak.texture_arrays())["u_ltsd_peak"]
        tex_peak.use(location=1)
        prog["u_ltsd_peak"] = 1
        prog["u_ltsd_peak_grid"] = (float(peak.g[0]), float(peak.g[-1]))
    bufs, binding = [], 0
    for a in arrays.values():
        buf = ctx.buffer(a.tobytes())
        buf.bind_to_storage_buffer(binding)
        bufs.append(buf)
        binding += 1
    outs = {}
    for name, k in outputs.items():
        buf = ctx.buffer(reserve=n * k * 4)
        buf.bind_to_storage_buffer(binding)
        outs[name] = buf
        binding += 1
    prog.run(group_x=(n + 63) // 64)
    ctx.finish()
    res = {name: np.frombuffer(b.read(), np.float32).reshape(n, outputs[name]).copy() for name, b in outs.items()}
    for b in bufs + list(outs.values()):
        b.release()
    tex.release()
    if tex_peak is not None:
        tex_peak.release()
    prog.release()
    return res


@pytest.mark.parametrize("source", list(SOURCES))
@pytest.mark.parametrize("form", FORMS)
def test_glsl_fetch_and_in_scatter(ctx, tables, form, source):
    t = tables[form]
    rng = np.random.default_rng(40 + FORMS.index(form))
    P = polygon_family(seed=41, count=N_GLSL) + degenerate_polygons()
    packed = pack(P)
    P = [unpack_row(r) for r in packed]  # float32-rounded, as the shader sees them
    m = len(P)
    wo = _unit(rng, m)
    g = rng.uniform(-0.999, 0.999, m)
    g[::7] = t.g[rng.integers(0, len(t.g), len(g[::7]))]  # exact grid points
    g[1::13] = rng.choice([-1, 1], len(g[1::13])) * rng.uniform(t.g_max, 0.9999, len(g[1::13]))  # clamped
    x = np.column_stack([wo, g]).astype(np.float32)
    body = GLSL_READ_POLY + """
    void kernel(uint i) {
        vec3 P[POLY_MAX]; int n = read_poly(i, P);
        vec3 wo = vec3(IN(x, i, 0), IN(x, i, 1), IN(x, i, 2));
        float g = IN(x, i, 3);
        vec3 up, lo; ltsd_fetch(g, up, lo);
        OUT(par, i, 0) = up.x; OUT(par, i, 1) = up.y; OUT(par, i, 2) = up.z;
        OUT(par, i, 3) = lo.x; OUT(par, i, 4) = lo.y; OUT(par, i, 5) = lo.z;
        OUT(y, i, 0) = analytic_in_scatter(P, n, wo, g);
    }"""
    r = _run_with_table(ctx, body, {"poly": packed, "x": x}, {"par": 6, "y": 1}, t, source=source)
    x64 = x.astype(np.float64)
    par_ref = np.array([t.params(gi).reshape(-1) for gi in x64[:, 3]])
    # float32: texels are the rows rounded (6e-8 relative); the weight t comes from u = (g - lo) /
    # (hi - lo) (n - 1), whose rounding (~2e-7 relative, u <= n - 1) moves t by up to 5e-5 x (n - 1) / 256
    i0, _ = lerp_index(x64[:, 3], t.g[0], t.g[-1], len(t.g))
    step = np.abs(t.rows[i0 + 1] - t.rows[i0]).reshape(m, 6)
    tol = 1e-6 * np.abs(par_ref) + 5e-5 * (len(t.g) - 1) / 256 * step + 1e-9
    d = np.abs(r["par"] - par_ref)
    k = np.unravel_index(np.argmax(d / tol), d.shape)
    print(f"\n{form}: ltsd_fetch vs LTSDTable.params on {m} g: max diff / tolerance {np.max(d / tol):.2f} "
          f"(g = {x64[k[0], 3]!r}, column {k[1]}, {r['par'][k]!r} vs {par_ref[k]!r}); "
          f"max rel diff {np.max(d / np.maximum(np.abs(par_ref), 1e-3)):.1e}")
    assert np.all(d <= tol)
    ref = np.array([lt_table.analytic_in_scatter(p, xi[:3], xi[3], form=form, peak="one") for p, xi in zip(P, x64)])
    gl = r["y"][:, 0].astype(np.float64)
    well = well_conditioned(P)
    assert np.all(np.isfinite(gl))
    atol = 2e-6
    bad = (np.abs(gl - ref) > RTOL * np.abs(ref) + atol) & well
    big = (np.abs(ref) > THRESHOLD) & well
    rel = np.abs(gl[big] - ref[big]) / np.abs(ref[big])
    ill = np.abs(gl - ref)[~well]
    mid = (np.abs(ref) > 1e-3) & well
    print(f"{form}: analytic_in_scatter vs ltsd_integral(P_world, wo, g), {int(well.sum())} well-conditioned of {m}: "
          f"max rel diff (|value| > {THRESHOLD:g}) {rel.max():.2e}, 99.9th pct {np.percentile(rel, 99.9):.2e}; "
          f"(|value| > 1e-3, {int(mid.sum())} values) {np.max(np.abs(gl[mid] / ref[mid] - 1)):.2e}; "
          f"over {RTOL:g} rel + {atol:g} abs: {int(bad.sum())}; edge-on: max abs diff {ill.max() if ill.size else 0:.1e}")
    assert not bad.any()
    if form == "affine":  # an affine table's integral is never negative on these lights (a >= 0, see below)
        assert np.all(gl[well] >= -atol)


@pytest.mark.parametrize("source", list(SOURCES))
def test_glsl_in_scatter_two_lobe_peak(ctx, tables, source):
    """analytic_in_scatter_peak (ltsd_peak.glsl) vs ltsd_integral(P_world, wo, g, peak="two") on
    >= 10,000 random (polygon, wo, g), half of them in the two-lobe range |g| >= g_on; criterion as
    for analytic_in_scatter above."""
    from ltsd.maths.tables import load_peak

    pk = load_peak()
    rng = np.random.default_rng(47)
    P = polygon_family(seed=48, count=N_GLSL) + degenerate_polygons()
    packed = pack(P)
    P = [unpack_row(r) for r in packed]
    m = len(P)
    wo = _unit(rng, m)
    g = rng.uniform(-0.999, 0.999, m)
    g[::2] = rng.choice([-1, 1], len(g[::2])) * rng.uniform(pk.meta["g_on"], 0.999, len(g[::2]))
    x = np.column_stack([wo, g]).astype(np.float32)
    body = GLSL_READ_POLY + """
    void kernel(uint i) {
        vec3 P[POLY_MAX]; int n = read_poly(i, P);
        vec3 wo = vec3(IN(x, i, 0), IN(x, i, 1), IN(x, i, 2));
        OUT(y, i, 0) = analytic_in_scatter_peak(P, n, wo, IN(x, i, 3));
    }"""
    r = _run_with_table(ctx, body, {"poly": packed, "x": x}, {"y": 1}, tables["affine"], peak=pk, source=source)
    x64 = x.astype(np.float64)
    ref = np.array([lt_table.analytic_in_scatter(p, xi[:3], xi[3], peak="two") for p, xi in zip(P, x64)])
    gl = r["y"][:, 0].astype(np.float64)
    well = well_conditioned(P)
    assert np.all(np.isfinite(gl)) and np.all(gl[well] >= -2e-6)
    bad = (np.abs(gl - ref) > RTOL * np.abs(ref) + 2e-6) & well
    big = (np.abs(ref) > THRESHOLD) & well
    rel = np.abs(gl[big] - ref[big]) / np.abs(ref[big])
    print(f"\nanalytic_in_scatter_peak vs ltsd_integral(..., peak='two'), {int(well.sum())} well-conditioned of {m}: "
          f"max rel diff (|value| > {THRESHOLD:g}) {rel.max():.2e}; over {RTOL:g} rel + 2e-6 abs: {int(bad.sum())}")
    assert not bad.any()


def test_peak_table_refit_reproduces_shipped(tmp_path, tables):
    """The whole two-lobe fit (about 30 s) rerun reproduces the shipped ltsd_hg_peak2.npz."""
    from ltsd.fit_tables.ltsd_peak import save_peak_table
    from ltsd.maths.tables import load_peak

    out = tmp_path / "peak2.npz"
    save_peak_table(out, progress=False)
    q, t = load_peak(out), load_peak()
    for name in ("rows", "lobe2"):
        a, b = getattr(q, name), getattr(t, name)
        d = np.abs(a - b)
        print(f"\npeak refit {name}: max |diff| {d.max():.1e}")
        assert np.all(d <= QUICK_TOL * np.abs(b) + 1e-9)
    assert q.meta["g_on"] == t.meta["g_on"]


# --------------------------------------------------------------------------- the program


@pytest.mark.parametrize("form", FORMS)
def test_quick_fit_reproduces_shipped(tmp_path, tables, form):
    from ltsd.cli import main

    out = tmp_path / f"quick_{form}.npz"
    assert main(["fit-ltsd", "--quick", "--form", form, "-o", str(out), "--no-progress"]) == 0
    q = load_ltsd(form, out)
    t = tables[form]
    assert q.meta["quick"] is True and len(q.g) >= 5
    idx = [int(np.flatnonzero(t.g == gq)[0]) for gq in q.g]  # the quick grid is a subset of the full one
    diff = np.abs(q.rows - t.rows[idx])
    tol = QUICK_TOL * np.abs(t.rows[idx]) + 1e-9
    print(f"\n{form}: quick fit at g = {np.round(q.g, 4).tolist()}: max |diff| {diff.max():.1e}, "
          f"max rel {np.max(diff / np.maximum(np.abs(t.rows[idx]), 1e-300)):.1e}")
    assert np.all(diff <= tol)
    if form == "paper":
        assert q.meta["tail_scale"]["choice"] == t.meta["tail_scale"]["choice"]


def test_cli_rejects_bad_grid(tmp_path):
    from ltsd.cli import main

    assert main(["fit-ltsd", "--samples-g", "8", "-o", str(tmp_path / "x.npz"), "--no-progress"]) == 2
    assert not (tmp_path / "x.npz").exists()


# --------------------------------------------------------------------------- loading errors


def _write(path, g, rows, **meta):
    save_table(path, {"g": g, "params": rows}, {"kind": LTSD_KIND, "form": "affine", **meta})


def test_table_loading_errors(tmp_path, tables):
    t = tables["affine"]
    with pytest.raises(TableError, match="missing.*fit-ltsd"):
        load_ltsd("affine", tmp_path / "none.npz")
    trunc = tmp_path / "trunc.npz"
    trunc.write_bytes(t.path.read_bytes()[:200])
    with pytest.raises(TableError, match="unreadable.*fit-ltsd"):
        load_ltsd("affine", trunc)
    bad_version = tmp_path / "v.npz"
    np.savez(bad_version, g=t.g, params=t.rows, meta=np.array(json.dumps({"format_version": 99, "kind": LTSD_KIND,
                                                                          "form": "affine"})))
    with pytest.raises(TableError, match="expected 'ltsd-hg' v1"):
        load_ltsd("affine", bad_version)
    wrong_form = tmp_path / "f.npz"
    _write(wrong_form, t.g, t.rows)
    with pytest.raises(TableError, match="holds form 'affine', expected 'paper'"):
        load_ltsd("paper", wrong_form)
    shapes = tmp_path / "s.npz"
    _write(shapes, t.g, t.rows[:, :1])
    with pytest.raises(TableError, match="wrong shapes"):
        load_ltsd("affine", shapes)
    nonfinite = tmp_path / "n.npz"
    rows = t.rows.copy()
    rows[3, 1, 2] = np.nan
    _write(nonfinite, t.g, rows)
    with pytest.raises(TableError, match="non-finite"):
        load_ltsd("affine", nonfinite)
    no_grid = tmp_path / "k.npz"
    np.savez(no_grid, params=t.rows, meta=np.array(json.dumps({"format_version": 1, "kind": LTSD_KIND, "form": "affine"})))
    with pytest.raises(TableError, match=r"lacks arrays \['g'\]"):
        load_ltsd("affine", no_grid)


def test_missing_table_dir_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv("LTSD_TABLE_DIR", str(tmp_path))
    with pytest.raises(TableError, match="missing"):
        lt_table.analytic_in_scatter(np.array([[0, 0, 1.0], [1, 0, 1], [0, 1, 1]]), np.array([0, 0, 1.0]), 0.5)
