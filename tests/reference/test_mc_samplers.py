"""The Monte Carlo reference's building blocks in GLSL, through compute shaders:
- brdf.glsl against its numpy twin app/maths/brdf.py (same float32 inputs);
- every direction sampler against its own pdf: the pdf integrates to 1 over the sphere (dense
  midpoint quadrature) and E[1/pdf(w)] over the sampler's draws equals the measure of its support
  (4 pi, or 2 pi for the hemisphere samplers) — together, sampler and pdf describe the same
  distribution (a mismatch would bias the MIS estimator);
- the HG hemisphere share against a numerical integral of HG.
"""

import numpy as np
import pytest

from ltsd.maths import brdf as nb
from ltsd.gpu.compute import run_kernel
from ltsd.maths.phase import hg

N = 20_000


@pytest.fixture(scope="module")
def ctx():
    """The shared renderer's context: a second standalone context created after it would become
    current and silently break the renderer's later draws (moderngl does not switch contexts)."""
    from ltsd.gpu.renderer import default_renderer

    return default_renderer().ctx


def _unit(rng, n, upper=False):
    w = rng.normal(size=(n, 3))
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    if upper:
        w[:, 2] = np.abs(w[:, 2])
    return w


def test_brdf_cos_matches_numpy_twin(ctx):
    rng = np.random.default_rng(3)
    v, l = _unit(rng, N, True), _unit(rng, N)
    rough = rng.uniform(0.02, 1.0, N)
    x = np.column_stack([v, l, rough]).astype(np.float32)
    albedo, f0 = np.array([0.6, 0.4, 0.2]), np.array([0.04, 0.5, 0.9])
    body = """void kernel(uint i) {
        vec3 v = vec3(IN(x, i, 0), IN(x, i, 1), IN(x, i, 2)), l = vec3(IN(x, i, 3), IN(x, i, 4), IN(x, i, 5));
        vec3 f = brdf_cos(v, l, vec3(0.6, 0.4, 0.2), IN(x, i, 6), vec3(0.04, 0.5, 0.9));
        float a = ggx_alpha(IN(x, i, 6));
        OUT(f, i, 0) = f.r; OUT(f, i, 1) = f.g; OUT(f, i, 2) = f.b; OUT(p, i, 0) = pdf_ggx_vndf(v, l, a);
    }"""
    r = run_kernel(ctx, body, {"x": x}, {"f": 3, "p": 1}, includes=["brdf.glsl"])
    x64 = x.astype(np.float64)
    vv, ll = x64[:, :3] / np.linalg.norm(x64[:, :3], axis=1, keepdims=True), x64[:, 3:6] / np.linalg.norm(x64[:, 3:6], axis=1, keepdims=True)
    ref = np.stack([nb.brdf_cos(vv[i], ll[i], albedo, x64[i, 6], f0) for i in range(N)])
    pref = np.array([nb.pdf_ggx_vndf(vv[i], ll[i], float(nb.ggx_alpha(x64[i, 6]))) for i in range(N)])
    for name, got, want in (("brdf_cos", r["f"], ref), ("pdf_ggx_vndf", r["p"][:, 0], pref)):
        big = np.abs(want) > 1e-4
        rel = np.abs(got[big] - want[big]) / np.abs(want[big])
        print(f"\n{name}: max rel diff {rel.max():.2e} (99.9th pct {np.percentile(rel, 99.9):.2e}) over {big.sum()} values")
        assert np.percentile(rel, 99.9) < 1e-3 and rel.max() < 2e-2
        assert np.all(np.abs(got[~big] - want[~big]) < 1e-4)


# (id, GLSL sampler call with u = vec3, GLSL pdf call of w, support measure)
SAMPLERS = [
    ("hg g=0.9", "sample_hg_local(0.9, u.xy)", "hg(-w.z, 0.9)", 4 * np.pi),
    ("hg g=-0.6", "sample_hg_local(-0.6, u.xy)", "hg(-w.z, -0.6)", 4 * np.pi),
    ("hg g=0", "sample_hg_local(0.0, u.xy)", "hg(-w.z, 0.0)", 4 * np.pi),
    ("ltsd g=0.7", "sample_ltsd_local(0.7, vec3(0.8, 0, 0), vec3(0.3, 0, 0), u)",
     "pdf_ltsd_local(0.7, vec3(0.8, 0, 0), vec3(0.3, 0, 0), w)", 4 * np.pi),
    ("ltsd g=-0.4", "sample_ltsd_local(-0.4, vec3(0.5, 0, 0), vec3(1.7, 0, 0), u)",
     "pdf_ltsd_local(-0.4, vec3(0.5, 0, 0), vec3(1.7, 0, 0), w)", 4 * np.pi),
    ("cosine through M", "push_through(sample_cosine(u.xy), 0.3)", "ltc_eval(w, 0.3)", 2 * np.pi),
    ("inverse cosine through M", "push_through(sample_inverse_cosine(u.xy), 2.0)", "inverse_cosine_lobe(w, 2.0)", 2 * np.pi),
]


@pytest.mark.parametrize("case", SAMPLERS, ids=[c[0] for c in SAMPLERS])
def test_direction_sampler_matches_its_pdf(ctx, case):
    _, sample, pdf, support = case
    rng = np.random.default_rng(5)
    u = rng.random((N, 3)).astype(np.float32)
    body = f"""void kernel(uint i) {{
        vec3 u = vec3(IN(u, i, 0), IN(u, i, 1), IN(u, i, 2));
        vec3 w = {sample};
        OUT(w, i, 0) = w.x; OUT(w, i, 1) = w.y; OUT(w, i, 2) = w.z; OUT(p, i, 0) = {pdf};
    }}"""
    r = run_kernel(ctx, body, {"u": u}, {"w": 3, "p": 1}, includes=["mc_phase.glsl"])
    w, p = r["w"].astype(np.float64), r["p"][:, 0].astype(np.float64)
    assert np.allclose(np.linalg.norm(w, axis=1), 1, atol=1e-5) and np.all(p > 0)
    inv = 1.0 / p
    est, se = inv.mean(), inv.std(ddof=1) / np.sqrt(N)
    # the pdf on a dense midpoint grid over the sphere, cos theta = sin(pi tau / 2) (nodes cluster at
    # the poles, where the HG and LTC peaks are)
    n = 500
    tau = -1 + (np.arange(2 * n) + 0.5) / n
    ph = (np.arange(n) + 0.5) / n * 2 * np.pi
    T, P = np.meshgrid(tau, ph, indexing="ij")
    C = np.sin(0.5 * np.pi * T)
    s = np.sqrt(1 - C * C)
    grid = np.column_stack([(s * np.cos(P)).ravel(), (s * np.sin(P)).ravel(), C.ravel()]).astype(np.float32)
    g = run_kernel(ctx, f"void kernel(uint i) {{ vec3 w = vec3(IN(w, i, 0), IN(w, i, 1), IN(w, i, 2)); OUT(p, i, 0) = {pdf}; }}",
                   {"w": grid}, {"p": 1}, includes=["mc_phase.glsl"])
    jac = (0.5 * np.pi * np.cos(0.5 * np.pi * T)).ravel()
    total = np.sum(g["p"][:, 0].astype(np.float64) * jac) * (1.0 / n) * (2 * np.pi / n)
    print(f"\n{case[0]}: integral of pdf {total:.5f}; E[1/pdf] = {est:.4f} +- {se:.4f} (support {support:.4f})")
    assert abs(total - 1) < 2e-3
    assert abs(est - support) <= 4 * se + 1e-5 * support


def test_hg_forward_share(ctx):
    gs = np.array([0.0, 1e-4, 0.3, 0.7, 0.9, 0.99], np.float32)
    r = run_kernel(ctx, "void kernel(uint i) { OUT(s, i, 0) = hg_forward_share(IN(g, i, 0)); }",
                   {"g": gs}, {"s": 1}, includes=["mc_phase.glsl"])
    mu, wts = np.polynomial.legendre.leggauss(400)
    for g, got in zip(gs.astype(np.float64), r["s"][:, 0]):
        x = 0.5 * (mu + 1)  # mu in (0, 1): the forward hemisphere
        want = 2 * np.pi * 0.5 * np.sum(wts * hg(x, g))
        assert abs(got - want) < 2e-4, (g, got, want)
