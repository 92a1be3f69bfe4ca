"""Independent checks of the air-light node rules and the fan-rule T(A) (issue 16): against
scipy's adaptive quadrature and a brute-force average over the light, not against the code
under test.

- equiangular_node: exact (to rounding) for 1 / (D^2 + (t - tc)^2), the density it is built
  from, at any N; uniform, equiangular, mis and gauss converge to scipy.integrate.quad on
  HG-weighted in-scatter profiles along a ray (second order: N x 4 -> error / ~16; gauss
  faster); gauss against scipy on the exact in-scatter of a ray passing just under a large
  light (ltsd.reference.deterministic.inscatter), where the light switches on and off sharply;
  the Gauss-Legendre tables of node_rules.glsl against numpy's leggauss; the GLSL rule against
  its numpy twin through a compute shader.
- light_transmittance_fan: the phase- (or cosine-) weighted average of the exact transmittance
  over the light, computed by brute force on a fine grid of the light's area.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from ltsd.maths import node_rules as nr
from ltsd.maths.airlight import quadrature_nodes
from ltsd.maths.light_transmittance import light_transmittance_T
from ltsd.maths.phase import hg
from ltsd.scene import parse_scene


def scene_with(light_vertices, sigma_t=0.5, g=0.7):
    raw = {"camera": {"position": [0.0, 0.0, 10.0], "look_at": [0.0, 0.0, 0.0]},
           "medium": {"sigma_s": sigma_t * 0.8, "sigma_a": sigma_t * 0.2, "g": g},
           "lights": [{"vertices": [list(map(float, v)) for v in light_vertices], "intensity": 1.0, "two_sided": True}]}
    return parse_scene(raw, "<test>")


def test_equiangular_rule_is_exact_for_its_own_density():
    o, d, c = np.zeros(3), np.array([1.0, 0.0, 0.0]), np.array([3.0, 1.5, 0.0])
    iv = (0.0, 10.0)
    radius = 0.8
    D = np.sqrt(1.5 ** 2 + 0.25 * radius ** 2)
    ref = quad(lambda t: 1.0 / (D * D + (t - 3.0) ** 2), *iv, epsabs=0, epsrel=1e-13, points=[3.0])[0]
    for N in (1, 2, 5, 16):
        eq = nr.equiangular_setup(o, d, iv, c, radius)
        got = sum(w / (D * D + (t - 3.0) ** 2) for t, w in (nr.equiangular_node(eq, k, N) for k in range(N)))
        assert abs(got / ref - 1) < 1e-12, (N, got, ref)


def in_scatter_profile(o, d, c, g):
    """t -> p_HG(angle between d and the direction to c) / |x(t) - c|^2: a point light's in-scatter."""
    def f(t):
        x = o + t * d
        wi = c - x
        r2 = wi @ wi
        mu = np.dot(-wi / np.sqrt(r2), -d)  # SPEC §2: mu = dot(-wi, wo), wo = -d
        return hg(mu, g) / r2
    return f


@pytest.mark.parametrize("rule", ["uniform", "equiangular", "mis", "gauss"])
@pytest.mark.parametrize("g", [0.0, 0.6, 0.9, -0.6])
def test_node_rules_converge_to_adaptive_quadrature(rule, g):
    """A square light of side 0.4 centred 1.2 from the ray: each rule's sum converges to scipy's
    quad of the point-light profile through the centre (the rules place nodes from the centroid
    and radius only; the integrand here is the 1-D profile they are meant for)."""
    scene = scene_with([[2.8, 1.0, -0.2], [3.2, 1.0, -0.2], [3.2, 1.0, 0.2], [2.8, 1.0, 0.2]], g=g)
    light = scene.lights[0]
    o, d = np.zeros(3), np.array([1.0, 0.0, 0.0])
    c = light.centroid
    f = in_scatter_profile(o, d, c, g)
    iv = (0.0, 12.0)
    ref = quad(f, *iv, epsabs=0, epsrel=1e-12, limit=500, points=[float(c[0])])[0]
    errs = []
    for N in (16, 64, 256):
        got = sum(w * f(t) for t, w in quadrature_nodes(o, d, iv, light, N, rule))
        errs.append(abs(got / ref - 1))
    print(f"\n{rule}, g = {g}: relative error N = 16 / 64 / 256: " + " / ".join(f"{e:.1e}" for e in errs))
    assert errs[2] < 2e-3
    assert errs[2] < errs[0] / 20 or errs[2] < 1e-9  # second order (N x 16: / 256 expected), or exact already


def test_gauss_tables_are_numpys_leggauss():
    """GAUSS_X / GAUSS_W in node_rules.glsl (the text the shader compiles) are leggauss's rules."""
    import re

    from ltsd.gpu.shaders import read_glsl

    text = read_glsl("node_rules.glsl")
    for name in ("GAUSS_X", "GAUSS_W"):
        body = re.search(name + r"\[136\] = float\[\]\(([^)]*)\)", text).group(1)
        got = np.array([float(v) for v in body.replace("\n", " ").split(",")])
        want = np.concatenate([np.polynomial.legendre.leggauss(q)[0 if name == "GAUSS_X" else 1] for q in range(1, 17)])
        assert np.abs(got - want).max() < 1e-9


def grazing_case():
    """A 3 x 3 one-sided light facing down at y = 2; a ray from above its plane, crossing it 1.5
    in front of the light and passing 0.06 under it: the in-scatter switches on where the ray
    crosses the plane and jumps up and down where it passes under the light's edges."""
    scene = parse_scene({"camera": {"position": [0.0, 0.0, 10.0], "look_at": [0.0, 0.0, 0.0]},
                         "medium": {"sigma_s": 0.3, "sigma_a": 0.05, "g": 0.5},
                         "lights": [{"rect": {"center": [0.0, 2.0, 0.0], "size": [3.0, 3.0], "normal": [0.0, -1.0, 0.0]}}]},
                        "<grazing>")
    o = np.array([0.2, 2.03, 4.0])
    d = np.array([0.0, -0.09, -1.0])
    return scene, scene.lights[0], o, d / np.linalg.norm(d), (0.0, 12.0)


def test_gauss_rule_resolves_a_light_switching_on_under_a_grazing_ray():
    from ltsd.reference.deterministic import Orders, inscatter

    scene, light, o, d, iv = grazing_case()
    sig = scene.medium.sigma_t[0]

    def f(t):
        t = np.atleast_1d(np.asarray(t, np.float64))
        return inscatter(scene, light, o + t[:, None] * d, d, Orders())[0][:, 0] * np.exp(-sig * t)

    f1 = lambda t: float(f(t)[0])  # noqa: E731
    # the switches: plane crossing and the two edges the ray passes under
    breaks = sorted([(2.03 - 2.0) / 0.09 * np.linalg.norm([0, 0.09, 1.0])] +
                    [(4.0 - z) * np.linalg.norm([0, 0.09, 1.0]) for z in (1.5, -1.5)])
    ref = quad(f1, *iv, epsabs=0, epsrel=1e-10, limit=400, points=breaks)[0]
    errs = {}
    for rule in ("equiangular", "gauss"):
        errs[rule] = [abs(sum(w * f1(t) for t, w in quadrature_nodes(o, d, iv, light, N, rule)) / ref - 1) for N in (8, 16, 32)]
        print(f"\n{rule}: relative error N = 8 / 16 / 32: " + " / ".join(f"{e:.2e}" for e in errs[rule]))
    assert errs["gauss"][1] < 0.02 and errs["gauss"][2] < 0.005
    assert all(g < e for g, e in zip(errs["gauss"], errs["equiangular"]))


def test_cuts_resolve_a_shadow_edge_along_the_ray():
    """A ray that leaves an occluder's shadow: the in-scatter (1 / distance^2 to the light, times
    the light's visible fraction, a ramp from 0.1 to 1 between t = 3 and 5 and 1 after it) has
    kinks at both ends of the ramp. With cuts there (cut_piece, as analytic shadows cut at the
    ends of the candidates' spans), the gauss rule is within 1e-3 of scipy's quad from N = 8 and better than
    without them at N = 8, 16, 32; cutting a smooth integrand costs little (within 1e-4)."""
    o, d = np.zeros(3), np.array([0.0, 0.0, 1.0])
    c, radius, seg = np.array([0.0, 0.6, 7.0]), 0.5, (0.0, 12.0)
    V = c + 0.5 * np.array([[-1, 0, -1], [1, 0, -1], [1, 0, 1], [-1, 0, 1]], float)
    plane = np.r_[0.0, -1.0, 0.0, -0.6]  # facing down, toward the ray
    smooth = lambda t: 1.0 / (0.36 + (t - 7.0) ** 2)  # noqa: E731
    ramp = lambda t: smooth(t) * np.clip(0.1 + 0.9 * (t - 3.0) / 2.0, 0.1, 1.0)  # noqa: E731
    exact = {f: quad(f, *seg, points=[3.0, 5.0, 7.0], epsabs=0, epsrel=1e-12, limit=500)[0] for f in (smooth, ramp)}

    def rule(f, N, cuts):
        r = nr.gauss_setup(o, d, seg, c, radius, V - o, plane, False, N)
        for t in cuts:
            nr.cut_piece(r, t)
        nr.gauss_share(r, [max(w * f(t), 0.0) ** nr.GAUSS_SHARE_POW
                           for t, w in (nr.gauss_piece_map(r, j, 0.5, 1.0) for j in range(len(r["piece"])))], N)
        return abs(sum(w * f(t) for t, w in (nr.gauss_pieces_node(r, k) for k in range(N))) / exact[f] - 1.0)

    for N in (8, 16, 32):
        cut, uncut = rule(ramp, N, [3.0, 5.0]), rule(ramp, N, [])
        print(f"N = {N}: relative error with the cuts {cut:.1e}, without {uncut:.1e}; smooth, cut {rule(smooth, N, [3.0, 5.0]):.1e}")
        assert cut < 1e-3 and cut < uncut
        assert rule(smooth, N, [3.0, 5.0]) < 1e-4


def rim_case_scene(g):
    """Two coplanar one-sided 1 x 1 lights facing down at y = 2 with a 0.1 gap between them."""
    raw = {"camera": {"position": [0.0, 0.0, 3.0], "look_at": [0.0, 1.0, 0.0]},
           "medium": {"sigma_s": 0.3, "sigma_a": 0.02, "g": g},
           "lights": [{"rect": {"center": [s * 0.55, 2.0, 0.0], "size": [1.0, 1.0], "normal": [0.0, -1.0, 0.0]}}
                      for s in (-1, 1)]}
    return parse_scene(raw, "<gap>")


RIM_CASES = [(kind, g, delta) for kind in ("gap", "under") for g in (0.0, 0.6) for delta in (1e-3, 1e-2, 1e-1)]


@pytest.mark.slow
@pytest.mark.parametrize("kind, g, delta", RIM_CASES)
def test_gauss_rule_resolves_rays_past_a_light_rim(kind, g, delta):
    """Rays past a light's rim, both lights' air-light against scipy's adaptive quadrature of the
    exact in-scatter (ltsd.reference.deterministic.inscatter): "gap", a ray from below up through
    the gap, crossing the lights' plane delta from the left light's inner edge (the lit segment
    ends there, next to that light's edge); "under", a ray parallel to the plane, delta below it,
    passing under both lights and the gap (the in-scatter switches on and off over ~ delta under
    each of the four edges). delta: 1e-3 .. 1e-1 of the lights' size. Measured over these cases,
    gauss N = 8 / 16 / 32 at most 2.3e-2 / 9.3e-4 / 1.4e-4 (equiangular 2.7e-1 / 9.3e-2 /
    2.3e-2); the bounds leave some margin, and gauss must beat equiangular at N = 16 and 32."""
    from ltsd.reference.deterministic import Orders, inscatter

    scene = rim_case_scene(g)
    sig = scene.medium.sigma_t[0]
    if kind == "gap":
        o, p = np.array([0.3, 0.6, 1.8]), np.array([-0.05 + delta, 2.0, -0.2])
        d = (p - o) / np.linalg.norm(p - o)
        iv, breaks = (0.0, np.linalg.norm(p - o) + 3.0), [np.linalg.norm(p - o)]
    else:
        o, d = np.array([-2.5, 2.0 - delta, 0.1]), np.array([1.0, 0.0, 0.0])
        iv, breaks = (0.0, 5.0), [1.45, 2.45, 2.55, 3.55]  # where it passes under the four edges
    got, ref = {}, 0.0
    for light in scene.lights:
        def f(t, light=light):
            return float(inscatter(scene, light, (o + t * d)[None], d, Orders())[0][0, 0]) * np.exp(-sig * t)
        ref += quad(f, *iv, epsabs=0, epsrel=1e-9, limit=500, points=breaks)[0]
        for rule in ("equiangular", "gauss"):
            for N in (8, 16, 32):
                got[rule, N] = got.get((rule, N), 0.0) + sum(w * f(t) for t, w in quadrature_nodes(o, d, iv, light, N, rule, f))
    err = {k: abs(v / ref - 1) for k, v in got.items()}
    print(f"\n{kind} g={g} delta={delta}: " + "  ".join(
        f"{rule} " + " / ".join(f"{err[rule, N]:.1e}" for N in (8, 16, 32)) for rule in ("equiangular", "gauss")))
    assert err["gauss", 8] < 3e-2 and err["gauss", 16] < 2.5e-3 and err["gauss", 32] < 2e-4
    assert err["gauss", 16] < err["equiangular", 16] and err["gauss", 32] < err["equiangular", 32]


def piece_structure(o, d, seg, c, radius, V, plane, two, N):
    """The gauss rule's decisions on these inputs: the pieces' count, variables, gradings and node
    counts, and their ends (rounded to 1e-3 of the segment)."""
    r = nr.gauss_setup(o, d, seg, c, radius, V - o, plane, two, N)
    L = seg[1] - seg[0]
    return (tuple(r["count"]), tuple(r["in_t"]), tuple((np.sign(p[2]), p[3] == 0.0) for p in r["piece"]),
            tuple(np.round(np.array([p[:2] for p in r["piece"]]).ravel() / (L if r["in_t"][0] else 1.0), 3)))


def well_conditioned(o, d, seg, c, radius, V, plane, two, N, rng, trials=4, eps=3e-5):
    """The gauss rule's decisions are not within float32 rounding of flipping (a flip changes the
    pieces, so nodes move by far more than rounding): the same decisions when the inputs move by
    eps relative; and a segment not tiny against the equiangular scale |tc| + D (t = tc + D
    tan(theta) cancels)."""
    L = seg[1] - seg[0]
    tc, D = nr.equiangular_setup(o, d, seg, c, radius)[:2]
    if L < 1e-2 * (abs(tc) + D):
        return False
    base = piece_structure(o, d, seg, c, radius, V, plane, two, N)
    scale = 1.0 + np.abs(o).max() + np.abs(V).max()
    for _ in range(trials):
        jig = lambda x: x + eps * scale * rng.uniform(-1, 1, np.shape(x))  # noqa: E731
        dd = jig(d)
        if piece_structure(jig(o), dd / np.linalg.norm(dd), seg, c, radius, jig(V), plane, two, N)[:3] != base[:3]:
            return False
    return True


def random_polygon(rng, c, nl, k):
    """A convex polygon of k vertices about c in the plane of unit normal nl, counter-clockwise
    about nl: a regular k-gon stretched by (a, b)."""
    u = np.cross(nl, rng.normal(size=3))
    u /= np.linalg.norm(u)
    v = np.cross(nl, u)
    a, b = rng.uniform(0.2, 2, 2)
    ang = rng.uniform(0, 2 * np.pi) + 2 * np.pi * np.arange(k) / k
    return np.array([c + a * np.cos(t) * u + b * np.sin(t) * v for t in ang])


@pytest.mark.parametrize("cuts", [0, 2])
def test_gauss_rule_glsl_matches_its_twin(ctx, cuts):
    """gauss_setup / gauss_pieces_node (node_rules.glsl) against ltsd.maths.node_rules on random
    rays and convex lights of 3 to 8 vertices: one-sided and two-sided, rays far from the light,
    grazing its plane, and passing close to a vertex; with cuts = 2, two more cuts by cut_piece
    (as analytic shadows make: anywhere in the segment, or within a sliver of a piece's end) and
    the nodes shared again by unequal weights."""
    from ltsd.gpu.compute import run_kernel

    rng = np.random.default_rng(3)
    rows, ref, kinds = [], [], set()
    while len(ref) < 4000:
        o = rng.normal(size=3) * 3
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        c = rng.normal(size=3) * 2
        nl = rng.normal(size=3)
        nl /= np.linalg.norm(nl)
        kind = rng.integers(3)
        if kind == 1:  # a ray grazing the light's plane
            o = o - ((o - c) @ nl) * nl + rng.uniform(-0.3, 0.3) * nl
            d = d - (d @ nl) * nl * rng.uniform(0.8, 1.0)
            d /= np.linalg.norm(d)
        nv = int(rng.integers(3, 9))
        V = random_polygon(rng, c, nl, nv)
        if kind == 2:  # a ray passing a vertex at a distance of 1e-3 .. 1e-1 of the light's size
            off = np.cross(d, rng.normal(size=3))
            o = V[0] - 4.0 * d + 10 ** rng.uniform(-3, -1) * np.linalg.norm(V - c, axis=1).max() * off / np.linalg.norm(off)
        plane = np.r_[nl, nl @ V[0]]
        two = bool(rng.integers(2))
        radius = np.linalg.norm(V - c, axis=1).max()
        N = int(rng.choice([1, 3, 4, 8, 16, 32, 40]))
        seg = nr.lit_segment(o, d, np.array([0.0, rng.uniform(1, 20)]), plane, two)
        if seg[1] <= seg[0] or not well_conditioned(o, d, seg, c, radius, V, plane, two, N, rng):
            continue
        r = nr.gauss_setup(o, d, seg, c, radius, V - o, plane, two, N)
        at = [seg[0] + (seg[1] - seg[0]) * rng.uniform(0.0, 1.0, 2)][0]
        if cuts and rng.integers(4) == 0:  # next to a piece's end: no sliver piece is made
            at[0] = seg[0] + (seg[1] - seg[0]) * 10 ** rng.uniform(-6, -2)
        for t in at[:cuts]:
            if len(r["piece"]) < N:
                nr.cut_piece(r, t)
        if cuts:
            nr.gauss_share(r, [j + 1.0 for j in range(len(r["piece"]))], N)
        kinds.add((len(r["piece"]), any(p[3] != 0.0 for p in r["piece"])))
        Vp = np.vstack([V, np.repeat(V[-1:], 8 - nv, 0)])  # padded as the pass pads (degenerate edges)
        for k in range(N):
            rows.append(np.r_[o, d, seg, c, radius, (Vp - o).ravel(), plane, float(two), N, k, nv, at])
            ref.append(nr.gauss_pieces_node(r, k))
    body = """
    void kernel(uint i) {
        vec3 o = vec3(IN(x, i, 0), IN(x, i, 1), IN(x, i, 2)), d = vec3(IN(x, i, 3), IN(x, i, 4), IN(x, i, 5));
        vec3 V[POLY_MAX];
        for (int k = 0; k < POLY_MAX; ++k) V[k] = k < 8 ? vec3(IN(x, i, 12 + 3 * k), IN(x, i, 13 + 3 * k), IN(x, i, 14 + 3 * k)) : vec3(0.0);
        GaussPieces r = gauss_setup(o, d, vec2(IN(x, i, 6), IN(x, i, 7)), vec3(IN(x, i, 8), IN(x, i, 9), IN(x, i, 10)),
                                    IN(x, i, 11), V, int(IN(x, i, 43)), vec4(IN(x, i, 36), IN(x, i, 37), IN(x, i, 38), IN(x, i, 39)),
                                    IN(x, i, 40) > 0.5, int(IN(x, i, 41)));
        for (int c = 0; c < GAUSS_CUTS; ++c)
            if (r.pieces < int(IN(x, i, 41))) cut_piece(r, IN(x, i, 44 + c));
        if (GAUSS_CUTS > 0) {
            float wt[GAUSS_PIECES];
            for (int j = 0; j < GAUSS_PIECES; ++j) wt[j] = float(j + 1);
            gauss_share(r, wt, int(IN(x, i, 41)));
        }
        vec2 tw = gauss_pieces_node(r, int(IN(x, i, 42)));
        OUT(y, i, 0) = tw.x;
        OUT(y, i, 1) = tw.y;
    }"""
    X = np.array(rows, np.float32)
    got = run_kernel(ctx, body, {"x": X}, {"y": 2}, includes=["node_rules.glsl"],
                     defines={"POLY_MAX": 9, "GAUSS_CUTS": cuts})["y"]
    ref = np.array(ref)
    # float32: t and weights to 1e-4 of the segment's length (rounding of o, d and the vertices)
    scale = X[:, 7:8] - X[:, 6:7]
    bad = np.abs(got - ref) > 1e-4 * scale + 1e-4 * np.abs(ref)
    print(f"\n{len(ref)} nodes; piece layouts (pieces, graded) {sorted(kinds)}; "
          f"max |difference| / segment length {np.max(np.abs(got - ref) / scale):.2e}")
    assert ({1, 2, 4} if not cuts else {2, 3, 4, 5, 6}) <= {k for k, _ in kinds} and any(g for _, g in kinds)  # every layout was exercised
    assert not bad.any(), X[bad.any(1)][:3]


def test_gauss_share_glsl_matches_its_twin(ctx):
    """gauss_share (node_rules.glsl): one node per piece and the rest by the weights, as its twin."""
    from ltsd.gpu.compute import run_kernel

    rng = np.random.default_rng(5)
    rows, ref = [], []
    for _ in range(2000):
        P, N = int(rng.integers(1, 5)), int(rng.integers(4, 41))
        w = (rng.uniform(0, 1, 4) ** 3 * (rng.random(4) < 0.9)).astype(np.float32).astype(np.float64)
        q = (N - P) * np.cumsum(w[:P]) / max(w[:P].sum(), 1e-30) + 0.5
        if np.any(np.abs(q - np.round(q)) < 1e-4):  # a float32 rounding away from another count
            continue
        r = {"piece": [None] * P}
        nr.gauss_share(r, list(w), N)
        assert sum(r["count"]) == N and min(r["count"]) >= 1
        rows.append(np.r_[P, N, w])
        ref.append(r["count"] + [0] * (4 - P))
    body = """
    void kernel(uint i) {
        GaussPieces r;
        r.pieces = int(IN(x, i, 0));
        float wt[4] = float[](IN(x, i, 2), IN(x, i, 3), IN(x, i, 4), IN(x, i, 5));
        for (int j = 0; j < 4; ++j) r.count[j] = 0;
        gauss_share(r, wt, int(IN(x, i, 1)));
        for (int j = 0; j < 4; ++j) OUT(y, i, j) = float(r.count[j]);
    }"""
    got = run_kernel(ctx, body, {"x": np.array(rows, np.float32)}, {"y": 4}, includes=["node_rules.glsl"],
                     defines={"POLY_MAX": 5})["y"]
    assert np.array_equal(got, np.array(ref, np.float32))


def test_mis_weights_integrate_a_constant():
    """The balance heuristic's weights sum to about the interval length (constant integrand)."""
    o, d, c = np.zeros(3), np.array([1.0, 0.0, 0.0]), np.array([4.0, 2.0, 0.0])
    iv = (0.0, 10.0)
    for N in (64, 256):
        s = sum(w for _, w in (nr.mis_node(o, d, iv, c, 0.5, k, N) for k in range(N)))
        assert abs(s / 10.0 - 1) < 5e-2


def brute_force_T(scene, light, x, direction, g, weighting, n=600):
    """sum T(x, y) w(y) / sum w(y) over a fine grid of the light's area, w = the directional
    weight (HG about `direction`, or max(cos, 0)) x the solid angle of the area element."""
    V = light.vertices
    nl = light.normal
    acc = wsum = 0.0
    u = (np.arange(n) + 0.5) / n
    for i in range(1, len(V) - 1):  # fan triangles (V0, Vi, Vi+1), uniform grid in barycentrics
        a, b, c = V[0], V[i], V[i + 1]
        s, t = np.meshgrid(u, u, indexing="ij")
        keep = s + t <= 1.0
        s, t = s[keep], t[keep]
        y = a + s[:, None] * (b - a) + t[:, None] * (c - a)
        area = 0.5 * np.linalg.norm(np.cross(b - a, c - a)) / len(s)
        wi = y - x
        r = np.linalg.norm(wi, axis=1)
        wi = wi / r[:, None]
        dw = area * np.abs(wi @ nl) / r ** 2
        if weighting == "phase":
            w = hg(np.dot(-wi, -direction), g) * dw
        else:
            w = np.maximum(wi @ direction, 0.0) * dw
        acc += np.sum(w * np.exp(-scene.medium.sigma_t[0] * r))
        wsum += np.sum(w)
    return acc / wsum


@pytest.mark.parametrize("case", ["near_big", "far_small", "grazing", "cosine"])
def test_fan_rule_matches_brute_force_average(case):
    quad_v = {"near_big": [[-2, 1, -2], [2, 1, -2], [2, 1, 2], [-2, 1, 2]],
              "far_small": [[5.8, 3, -0.2], [6.2, 3, -0.2], [6.2, 3, 0.2], [5.8, 3, 0.2]],
              "grazing": [[-1, 0.1, -3], [1, 0.1, -3], [1, 0.1, 3], [-1, 0.1, 3]],
              "cosine": [[-1.5, 2, -1.5], [1.5, 2, -1.5], [1.5, 2, 1.5], [-1.5, 2, 1.5]]}[case]
    scene = scene_with(quad_v, sigma_t=0.6, g=0.6)
    light = scene.lights[0]
    x = np.array([0.3, 0.0, 0.2])
    direction = np.array([0.0, 1.0, 0.0]) if case == "cosine" else np.array([0.6, 0.0, -0.8])
    weighting = "cosine" if case == "cosine" else "phase"
    fan = light_transmittance_T(scene, light, x, direction, 0.6, weighting, rule="fan-rule")[0]
    ref = brute_force_T(scene, light, x, direction, 0.6, weighting)
    centroid = light_transmittance_T(scene, light, x, rule="centroid")[0]
    print(f"\n{case}: fan rule {fan:.5f}, brute force {ref:.5f} ({fan / ref - 1:+.2%}); centroid {centroid:.5f} ({centroid / ref - 1:+.2%})")
    # measured: -0.25 %, +0.01 %, +1.2 %, -0.01 % (sigma_t x diameter > FAN_FINE_MIN but for
    # far_small: the fine rule, 12 points per fan triangle; with 3 they were -0.16 %, +3.7 %,
    # -0.19 %). Grazing (the point 0.1 below a 2 x 6 light, the ray nearly in its plane): the HG
    # weight varies fast across the big triangles.
    tol = {"grazing": 0.02}.get(case, 0.005)
    assert abs(fan / ref - 1) < tol
    assert abs(fan - ref) <= abs(centroid - ref) + 1e-4  # and no worse than the paper's rule


def glsl_default(name: str, macro: str) -> float:
    """The value of `#define MACRO value` under `#ifndef MACRO` in glsl/NAME."""
    import re

    from ltsd.gpu.shaders import read_glsl

    m = re.search(rf"#ifndef {macro}\s*\n#define {macro}\s+([-+.\w]+)", read_glsl(name))
    assert m, f"{name} has no #ifndef default for {macro}"
    return float(m.group(1))


def test_glsl_defaults_equal_pythons():
    """The shader's #ifndef defaults are the Python defaults (a shader built without the
    renderer's defines, as export-tables or an engine would, computes what `ltsd render` does)."""
    from ltsd.scene.limits import ACCURACY_DEFAULTS, NODES

    assert glsl_default("airlight.glsl", "LTSD_NODES") == NODES.index(ACCURACY_DEFAULTS["nodes"])
    assert glsl_default("node_rules.glsl", "GAUSS_SHARE_POW") == nr.GAUSS_SHARE_POW
    assert glsl_default("node_rules.glsl", "GAUSS_CUTS") == nr.GAUSS_CUTS
    from ltsd.maths import visibility as vz
    from ltsd.scene.limits import LIGHT_TRANSMITTANCE, MAX_LIGHT_VERTS, MAX_LIGHTS, MAX_OBJECTS, PEAK_LOBES

    assert glsl_default("airlight.glsl", "LTSD_PEAK") == PEAK_LOBES.index(ACCURACY_DEFAULTS["peak"])
    assert glsl_default("light_transmittance.glsl", "LTSD_LIGHT_T") == LIGHT_TRANSMITTANCE.index(ACCURACY_DEFAULTS["light_T"])
    assert glsl_default("scene.glsl", "MAX_LIGHTS") == MAX_LIGHTS and glsl_default("scene.glsl", "MAX_OBJECTS") == MAX_OBJECTS
    assert glsl_default("polygon.glsl", "POLY_MAX") == MAX_LIGHT_VERTS + 1
    assert glsl_default("shadows.glsl", "SHADOWS") == 0  # render.shadows defaults to "none"
    for macro in ("OCCLUDER_EDGES", "SPHERE_SIDES", "SHADOW_CANDIDATES"):
        assert glsl_default("visibility.glsl", macro) == getattr(vz, macro), macro
