"""The visible part of a light (ltsd.maths.visibility, glsl/visibility.glsl; SPEC §10).

Independent check: the closed forms over the visible region against dense sampling of the light
with ray tests written here (slab, sphere, polygon and plane intersections), for the solid angle,
its upper-hemisphere share, the clamped-cosine form factor and the linearly transformed cosine
(the LTSD and LTC lobes), behind one box, one sphere, two overlapping occluders, an occluder that
cuts the light in two, a rectangle, a plane and another light. Then the GLSL twin on the same
inputs through a compute shader.
"""

import numpy as np
import pytest

from ltsd.gpu.compute import run_kernel
from ltsd.maths import visibility as vz
from ltsd.maths.polygon import local_frame, polygon_closest_point, polygon_normal
from polygon_cases import GLSL_READ_POLY, pack

# ---------------------------------------------------------------------------- the scene pieces

LIGHT = np.array([[-0.5, 2.0, 0.5], [0.5, 2.0, 0.5], [0.5, 2.0, -0.5], [-0.5, 2.0, -0.5]])  # faces -y
LIGHT_N = np.array([0.0, -1.0, 0.0])
LIGHT_W = float(LIGHT_N @ LIGHT[0])


def _rot_y(a):
    return np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])


BOX = ("box", np.array([0.1, 1.2, 0.0]), np.diag([0.3, 0.1, 0.2]))
BOX_TILTED = ("box", np.array([-0.15, 1.5, 0.1]), (_rot_y(0.5) @ np.diag([0.25, 0.05, 0.3])).T)
BAR = ("box", np.array([0.0, 1.0, -0.2]), np.diag([0.9, 0.02, 0.05]))  # cuts the light in two
SPHERE = ("sphere", np.array([-0.2, 1.0, 0.1]), 0.25)
RECT = ("rect", np.array([0.2, 1.6, 0.2]), np.array([0.3, 0.0, 0.1]), np.array([0.0, 0.2, 0.25]))
PLANE = ("plane", np.array([0.8, 0.0, 0.6]), 0.3)  # a wall through the light
OTHER_LIGHT = ("light", np.array([[0.0, 1.7, 0.6], [0.7, 1.7, 0.6], [0.7, 1.7, -0.1]]))


def rect_vertices(c, u, v):
    return np.array([c - u - v, c + u - v, c + u + v, c - u + v])


def occluder(spec, x):
    kind = spec[0]
    if kind == "box":
        return vz.box_occluder(x, spec[1], spec[2])
    if kind == "sphere":
        return vz.sphere_occluder(x, spec[1], spec[2])
    if kind == "rect":
        return vz.polygon_occluder(x, rect_vertices(*spec[1:]), LIGHT_N, LIGHT_W)
    if kind == "light":
        return vz.polygon_occluder(x, spec[1], LIGHT_N, LIGHT_W)
    return vz.plane_occluder(x, spec[1], spec[2], LIGHT)


# ---------------------------------------------------------------------------- brute force

def _blocked(spec, x, w, r):
    """Does the ray x + s w, 0 < s < r, meet the occluder? (vectorised over w, r)"""
    kind = spec[0]
    if kind == "box":
        c, axes = spec[1], spec[2]
        tn, tf = np.full(len(w), -np.inf), np.full(len(w), np.inf)
        for a in axes:
            e = a / (a @ a)
            oi, di = (x - c) @ e, w @ e
            with np.errstate(divide="ignore", invalid="ignore"):
                t0, t1 = (-1 - oi) / di, (1 - oi) / di
            tn, tf = np.maximum(tn, np.minimum(t0, t1)), np.minimum(tf, np.maximum(t0, t1))
        return (tn <= tf) & (tf > 0) & (tn < r)
    if kind == "sphere":
        c, rad = spec[1], spec[2]
        oc = x - c
        b = w @ oc
        disc = b * b - (oc @ oc - rad * rad)
        t0 = -b - np.sqrt(np.maximum(disc, 0.0))
        return (disc > 0) & (t0 > 0) & (t0 < r)
    if kind == "plane":
        n, off = spec[1], spec[2]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (off - x @ n) / (w @ n)
        return (t > 0) & (t < r)
    V = rect_vertices(*spec[1:]) if kind == "rect" else spec[1]
    n = np.cross(V[1] - V[0], V[2] - V[0])
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((V[0] - x) @ n) / (w @ n)
    p = x + t[:, None] * w
    inside = np.ones(len(w), bool)
    for i in range(len(V)):
        inside &= np.cross(V[(i + 1) % len(V)] - V[i], p - V[i]) @ n >= 0
    return inside & (t > 0) & (t < r)


def sampled(x, specs, F, n=1000):
    """Directions (frame F) and solid-angle weights of an n x n midpoint grid over the light, and
    their visibility."""
    u = (np.arange(n) + 0.5) / n
    U, V = np.meshgrid(u, u)
    Y = (LIGHT[0] + U[..., None] * (LIGHT[1] - LIGHT[0]) + V[..., None] * (LIGHT[3] - LIGHT[0])).reshape(-1, 3)
    dA = np.linalg.norm(np.cross(LIGHT[1] - LIGHT[0], LIGHT[3] - LIGHT[0])) / n**2
    D = Y - x
    r = np.linalg.norm(D, axis=1)
    w = D / r[:, None]
    vis = np.ones(len(w), bool)
    for s in specs:
        vis &= ~_blocked(s, x, w, r)
    return w @ F.T, np.abs(w @ LIGHT_N) / r**2 * dA * vis


def transformed_cosine(Mi, w):
    """The density of the linearly transformed clamped cosine D(w) = D_o(M^-1 w / |M^-1 w|) |det M^-1| / |M^-1 w|^3."""
    y = w @ Mi.T
    ly = np.linalg.norm(y, axis=1)
    return np.maximum(y[:, 2] / ly, 0.0) / np.pi * abs(np.linalg.det(Mi)) / ly**3


def closed_forms(x, specs, F, alpha, Mi):
    P = (LIGHT - x) @ F.T
    occs = [occluder(s, x).rotated(F) for s in specs]
    N = polygon_normal(P)
    nhat = N / np.linalg.norm(N)
    h = float(nhat @ P[0])
    m = polygon_closest_point(P, len(P), nhat, h)
    sgn = 1.0 if h > 0 else -1.0
    S, E, _ = vz.visible_split_measures(P, m, sgn, (alpha, alpha), (alpha, alpha), occs)
    return S, E, vz.visible_form_factor(P, sgn, occs), vz.visible_form_factor(P, sgn, occs, Mi)


POINTS = [np.array([0.0, 0.0, 0.0]), np.array([0.3, 0.5, 0.4])]
WOS = [np.array([0.0, 1.0, 0.0]), np.array([0.9, 0.2, 0.1])]  # looking up; across (the horizon cuts the light)
CASES = {"box": [BOX], "sphere": [SPHERE], "two overlapping boxes": [BOX, BOX_TILTED],
         "box and sphere": [BOX, SPHERE], "bar cutting the light in two": [BAR],
         "bar, box, tilted box": [BAR, BOX, BOX_TILTED], "rectangle": [RECT], "plane": [PLANE],
         "another light": [OTHER_LIGHT], "plane, box, rectangle": [PLANE, BOX, RECT]}


@pytest.mark.parametrize("name", list(CASES))
def test_visible_measures_against_sampled_light(name):
    """Visible solid angle (upper part and whole), clamped-cosine form factor (the surface's diffuse
    term and the LTSD lobes' E in the frame z = wo, alpha = 0.6) and an LTC lobe behind the
    occluders, against the sampled light. Bound: 1.5e-3 of the unshadowed value (the 1000^2 grid's
    error at shadow edges: measured <= 9e-4), 3e-3 with a sphere (its cone is a 12-gon)."""
    specs = CASES[name]
    tol = 3e-3 if any(s[0] == "sphere" for s in specs) else 1.5e-3
    Mi = np.array([[1.7, 0.0, -0.4], [0.0, 1.7, 0.0], [0.3, 0.0, 1.0]])
    alpha = 0.6
    Ms = np.diag([1.0 / alpha, 1.0 / alpha, 1.0])
    worst = 0.0
    shadowed_any = False
    for x in POINTS:
        for wo in WOS:
            F = local_frame(wo / np.linalg.norm(wo))
            w, dw = sampled(x, specs, F)
            _, dw0 = sampled(x, [], F)
            up = w[:, 2] >= 0
            brute = np.array([(dw * up).sum(), dw.sum(), (dw * transformed_cosine(Ms, w)).sum(),
                              (dw * transformed_cosine(Ms * [1, 1, -1], w)).sum(),
                              (dw * np.maximum(w[:, 2], 0)).sum() / np.pi, (dw * transformed_cosine(Mi, w) * up).sum()])
            scale = np.array([(dw0 * up).sum(), dw0.sum(), (dw0 * transformed_cosine(Ms, w)).sum(),
                              (dw0 * transformed_cosine(Ms * [1, 1, -1], w)).sum(),
                              (dw0 * np.maximum(w[:, 2], 0)).sum() / np.pi, (dw0 * transformed_cosine(Mi, w) * up).sum()])
            S, E, Ed, Es = closed_forms(x, specs, F, alpha, Mi)
            got = np.array([S[0], S[1], E[0], E[1], Ed, Es])
            err = np.abs(got - brute) / np.maximum(scale.max(), 1e-12)
            worst = max(worst, err.max())
            shadowed_any |= bool((scale - brute).max() > 0.05 * scale.max())
            assert err.max() <= tol, f"{name} at x={x}, wo={wo}: closed form {got} vs sampled {brute}"
    assert shadowed_any, f"{name}: the occluders shadow none of the test points (a test that cannot fail)"
    print(f"\n{name}: worst error {worst:.1e} of the unshadowed value")


def test_uncovered_pieces_are_the_complement():
    """The sort-free piece rule against a direct complement of the union of intervals."""
    rng = np.random.default_rng(5)
    for _ in range(2000):
        k = int(rng.integers(0, 5))
        s0 = rng.uniform(-0.2, 1.2, k)
        s1 = s0 + rng.uniform(0.0, 0.6, k)
        s0, s1 = list(s0), list(s1)
        if k and rng.random() < 0.3:  # shared endpoints
            s0[-1], s1[-1] = s1[0], s1[0] + s1[-1] - s0[-1]
        lo, hi = sorted(rng.uniform(0, 1, 2))
        pieces = vz.uncovered_pieces(lo, hi, s0, s1)
        u = np.linspace(lo, hi, 4001)[:-1] + (hi - lo) / 8000
        covered = np.zeros_like(u, bool)
        for a, b in zip(s0, s1):
            covered |= (u >= a) & (u < b)
        inpiece = np.zeros_like(u, int)
        for a, b in pieces:
            inpiece += (u >= a) & (u < b)
        assert np.all(inpiece == ~covered), (lo, hi, s0, s1, pieces)


# ---------------------------------------------------------------------------- GLSL twin

KINDS = {"none": 0, "box": 1, "sphere": 2, "rect": 3, "plane": 4}
OCC_SLOTS = 3

KERNEL = GLSL_READ_POLY + """
Occluder read_occluder(uint i, int s, vec3 x, vec3 PW[POLY_MAX], int n, vec3 nl, float wl) {
    int kind = int(IN(occ, i, 13 * s));
    vec3 p0 = vec3(IN(occ, i, 13 * s + 1), IN(occ, i, 13 * s + 2), IN(occ, i, 13 * s + 3));
    vec3 p1 = vec3(IN(occ, i, 13 * s + 4), IN(occ, i, 13 * s + 5), IN(occ, i, 13 * s + 6));
    vec3 p2 = vec3(IN(occ, i, 13 * s + 7), IN(occ, i, 13 * s + 8), IN(occ, i, 13 * s + 9));
    vec3 p3 = vec3(IN(occ, i, 13 * s + 10), IN(occ, i, 13 * s + 11), IN(occ, i, 13 * s + 12));
    if (kind == 1) return box_occluder(x, p0, p1, p2, p3);
    if (kind == 2) return sphere_occluder(x, p0, p1.x);
    if (kind == 3) {
        vec3 V[OCC_VERTS];
        for (int k = 0; k < OCC_VERTS; ++k) V[k] = p0 - p1 + p2;
        V[0] = p0 - p1 - p2; V[1] = p0 + p1 - p2; V[2] = p0 + p1 + p2; V[3] = p0 - p1 + p2;
        return polygon_occluder(x, V, 4, nl, wl);
    }
    if (kind == 4) return plane_occluder(x, p0, p1.x, PW, n);
    return no_occluder();
}

void kernel(uint i) {
    vec3 x = vec3(IN(pt, i, 0), IN(pt, i, 1), IN(pt, i, 2));
    vec3 wo = vec3(IN(pt, i, 3), IN(pt, i, 4), IN(pt, i, 5));
    vec2 alpha = vec2(IN(pt, i, 6), IN(pt, i, 7)), beta = vec2(IN(pt, i, 8), IN(pt, i, 9));
    mat3 Mi = mat3(IN(pt, i, 10), 0.0, IN(pt, i, 12), 0.0, 1.0, 0.0, IN(pt, i, 11), 0.0, IN(pt, i, 13));
    vec3 PW[POLY_MAX];
    int n = read_poly(i, PW);
    vec3 nl = normalize(polygon_normal(PW, n));
    float wl = dot(nl, PW[0]);
    mat3 F = local_frame(wo);
    vec3 P[POLY_MAX], Pw[POLY_MAX];
    for (int k = 0; k < POLY_MAX; ++k) { Pw[k] = PW[k] - x; P[k] = to_local(Pw[k], F); }
    vec3 N = polygon_normal(P, n);
    vec3 nhat = normalize(N);
    float h = dot(nhat, P[0]);
    vec3 m = polygon_closest_point(P, n, nhat, h);
    float sgn = h > 0.0 ? 1.0 : -1.0;
    for (int s = 0; s < OCC_SLOTS; ++s) {
        Occluder o = read_occluder(i, s, x, PW, n, nl, wl);
        OUT(y, i, 8 + s) = float(cone_overlap(o, Pw, n, sgn));
        store_occluder(s, o, F);
    }
    int count = OCC_SLOTS;
    vec2 S, E, E2;
    visible_split_measures(P, n, m, length(m), sgn, alpha, beta, count, S, E, E2);
    vec2 ff = visible_form_factors(P, n, sgn, Mi, count);
    OUT(y, i, 0) = S.x; OUT(y, i, 1) = S.y; OUT(y, i, 2) = E.x; OUT(y, i, 3) = E.y;
    OUT(y, i, 4) = E2.x; OUT(y, i, 5) = E2.y; OUT(y, i, 6) = ff.x; OUT(y, i, 7) = ff.y;
}
"""


def _random_case(rng):
    """A random light (3-8 vertices) a few units from x, with up to three occluders between."""
    k = int(rng.integers(3, 9))
    c = rng.normal(size=3) * 0.3 + np.array([0.0, 2.0, 0.0])
    nrm = rng.normal(size=3) * 0.3 + np.array([0.0, -1.0, 0.0])
    nrm /= np.linalg.norm(nrm)
    t = np.cross(nrm, [1.0, 0.0, 0.0])
    t /= np.linalg.norm(t)
    b = np.cross(nrm, t)
    ang = np.sort(np.linspace(0, 2 * np.pi, k, endpoint=False) + rng.uniform(0, 0.6 * 2 * np.pi / k, k))
    size = rng.uniform(0.3, 1.2)
    PW = c + size * (np.outer(np.cos(ang), b) + np.outer(np.sin(ang), t))  # counter-clockwise about -nrm... either way
    x = rng.normal(size=3) * 0.5
    occ = np.zeros(13 * OCC_SLOTS)
    for s in range(OCC_SLOTS):
        kind = rng.choice(list(KINDS))
        f = rng.uniform(0.2, 0.85)
        centre = x + f * (c - x) + rng.normal(size=3) * 0.15
        row = np.zeros(13)
        row[0] = KINDS[kind]
        if kind == "box":
            R = np.linalg.qr(rng.normal(size=(3, 3)))[0]
            axes = (R * rng.uniform(0.02, 0.3, 3)).T
            row[1:4], row[4:13] = centre, axes.reshape(-1)
        elif kind == "sphere":
            r = rng.uniform(0.03, 0.25)
            row[1:4], row[4] = centre, r
        elif kind == "rect":
            u, v = rng.normal(size=3) * 0.2, rng.normal(size=3) * 0.2
            row[1:4], row[4:7], row[7:10] = centre, u, v
        elif kind == "plane":
            pn = rng.normal(size=3)
            pn /= np.linalg.norm(pn)
            off = float(pn @ (c + rng.normal(size=3) * size * 0.6))
            if (pn @ x - off) * (pn @ c - off) < 0 and rng.random() < 0.7:
                pn, off = -pn, -off  # mostly x on the light's side of it
            row[1:4], row[4] = pn, off
        occ[13 * s:13 * s + 13] = row
    wo = rng.normal(size=3)
    wo /= np.linalg.norm(wo)
    pt = np.concatenate([x, wo, rng.uniform(0.1, 1.0, 4), [rng.uniform(0.5, 2.0), rng.uniform(-0.5, 0.5),
                                                           rng.uniform(-0.5, 0.5), rng.uniform(0.5, 2.0)]])
    return PW, occ, pt


def _specs_of(occ):
    """The occluders of a packed row (as the kernel reads them)."""
    specs = []
    for s in range(OCC_SLOTS):
        row = occ[13 * s:13 * s + 13]
        kind = int(row[0])
        if kind == KINDS["box"]:
            specs.append(("box", row[1:4], row[4:13].reshape(3, 3)))
        elif kind == KINDS["sphere"]:
            specs.append(("sphere", row[1:4], row[4]))
        elif kind == KINDS["rect"]:
            specs.append(("rect", row[1:4], row[4:7], row[7:10]))
        elif kind == KINDS["plane"]:
            specs.append(("plane", row[1:4], row[4]))
        else:
            specs.append(None)
    return specs


def _twin(PW, pt, specs):
    x, wo = pt[:3], pt[3:6]
    nl = polygon_normal(PW)
    nl /= np.linalg.norm(nl)
    wl = float(nl @ PW[0])
    F = local_frame(wo)
    occs = [spec_occluder(s, x, PW, nl, wl) for s in specs]
    P = (PW - x) @ F.T
    N = polygon_normal(P)
    nhat = N / np.linalg.norm(N)
    h = float(nhat @ P[0])
    m = polygon_closest_point(P, len(P), nhat, h)
    sgn = 1.0 if h > 0 else -1.0
    overlap = [vz.cone_overlap(o, PW - x, sgn) for o in occs]
    occs = [o.rotated(F) for o in occs]
    S, E, E2 = vz.visible_split_measures(P, m, sgn, pt[6:8], pt[8:10], occs)
    a, b, c, d = pt[10:14]
    Mi = np.array([[a, 0.0, b], [0.0, 1.0, 0.0], [c, 0.0, d]])
    return np.array([*S, *E, *E2, vz.visible_form_factor(P, sgn, occs), vz.visible_form_factor(P, sgn, occs, Mi), *overlap])


def spec_occluder(s, x, PW, nl, wl):
    """The occluder of one spec of _specs_of seen from x (world orientation, relative to x)."""
    if s is None:
        return vz.Occluder(np.zeros((vz.OCCLUDER_EDGES, 3)), np.zeros((vz.OCCLUDER_EDGES, 3)), np.zeros(vz.OCCLUDER_EDGES, bool))
    if s[0] == "box":
        return vz.box_occluder(x, s[1], s[2])
    if s[0] == "sphere":
        return vz.sphere_occluder(x, s[1], s[2])
    if s[0] == "rect":
        return vz.polygon_occluder(x, rect_vertices(*s[1:]), nl, wl)
    return vz.plane_occluder(x, s[1], s[2], PW)


def test_visibility_twin(ctx):
    """GLSL visible_split_measures and visible_form_factors against the numpy twin, on 600 random
    lights of 3-8 vertices with up to three boxes, spheres, rectangles and planes, on float32
    inputs. Bound: 5e-5 of each measure's largest value (measured 7e-6: float32 rounding)."""
    rng = np.random.default_rng(23)
    cases = [_random_case(rng) for _ in range(600)]
    PW32 = [np.asarray(c[0], np.float32).astype(np.float64) for c in cases]
    occ32 = np.array([c[1] for c in cases], np.float32)
    pt32 = np.array([c[2] for c in cases], np.float32)
    out = run_kernel(ctx, KERNEL, inputs={"poly": pack(PW32), "occ": occ32, "pt": pt32}, outputs={"y": 8 + OCC_SLOTS},
                     includes=["visibility.glsl"], defines={"OCC_SLOTS": OCC_SLOTS})["y"]
    ref = np.array([_twin(PW32[i], pt32[i].astype(np.float64), _specs_of(occ32[i].astype(np.float64)))
                    for i in range(len(cases))])
    assert np.all(np.isfinite(out))
    cls_out, cls_ref = out[:, 8:], ref[:, 8:]
    out, ref = out[:, :8], ref[:, :8]
    scale = np.maximum(np.abs(ref).max(axis=0), 1e-6)
    err = np.abs(out - ref) / scale
    print(f"\nvisibility twin: max error / scale per output {np.array2string(err.max(0), precision=1)}")
    kinds = np.bincount(cls_ref.astype(int).ravel(), minlength=3)
    differ = int(np.sum(cls_out != cls_ref))
    print(f"cone_overlap: {differ} of {cls_ref.size} classes differ; apart / partial / covers {kinds}")
    assert differ == 0 and kinds.min() >= 30
    bare = np.array([_twin(PW32[i], pt32[i].astype(np.float64), [None] * OCC_SLOTS)[:8] for i in range(len(cases))])
    shadowed = np.mean(ref[:, 1] < 0.99 * bare[:, 1])
    print(f"cases with at least 1% of the light's solid angle hidden: {shadowed:.0%}")
    assert shadowed > 0.3, "too few cases are shadowed for the test to mean anything"
    assert err.max() <= 5e-5, f"worst case {np.unravel_index(err.argmax(), err.shape)}"


def _light_points(PW, rng, count):
    """Uniform random points of the convex polygon PW (a fan of triangles from PW[0])."""
    tri = np.array([np.linalg.norm(np.cross(PW[k] - PW[0], PW[k + 1] - PW[0])) for k in range(1, len(PW) - 1)])
    k = rng.choice(len(tri), count, p=tri / tri.sum()) + 1
    u, v = rng.random(count), rng.random(count)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    return PW[0] + u[:, None] * (PW[k] - PW[0]) + v[:, None] * (PW[k + 1] - PW[0])


def test_cone_overlap_against_sampled_light():
    """cone_overlap, the pass's shortcut, against the light sampled with ray tests written here:
    an occluder called apart blocks no light point, one that covers blocks them all (boxes,
    rectangles, planes; 4000 points per light). A sphere's cone is its 12-gon, so there it is
    held to the boundary sums instead: apart leaves the visible solid angle as it is, covers makes
    it 0. And the shortcut must be worth having: most occluders that block nothing are found
    apart, most that block everything are found to cover."""
    rng = np.random.default_rng(5)
    found = {"apart": [0, 0], "covers": [0, 0]}  # [classified so, sampled so]
    for _ in range(400):
        PW, occ, pt = _random_case(rng)
        x = pt[:3]
        nl = polygon_normal(PW)
        nl /= np.linalg.norm(nl)
        wl = float(nl @ PW[0])
        P = PW - x
        sgn = 1.0 if float(nl @ P[0]) > 0 else -1.0
        Y = _light_points(PW, rng, 4000)
        D = Y - x
        r = np.linalg.norm(D, axis=1)
        w = D / r[:, None]
        for spec in _specs_of(occ):
            if spec is None:
                continue
            o = spec_occluder(spec, x, PW, nl, wl)
            if not o.on.any():  # x inside a box or sphere (never a pass's point), or a rectangle edge-on
                continue
            cls = vz.cone_overlap(o, P, sgn)
            if spec[0] == "sphere":
                m = polygon_closest_point(P, len(P), nl, float(nl @ P[0]))
                S = vz.visible_split_measures(P, m, sgn, (1.0, 1.0), (1.0, 1.0), [o])[0][1]
                S0 = vz.visible_split_measures(P, m, sgn, (1.0, 1.0), (1.0, 1.0), [])[0][1]
                assert cls != vz.VIS_APART or abs(S - S0) <= 1e-9 * S0, (S, S0)
                assert cls != vz.VIS_COVERS or S <= 1e-9 * S0, (S, S0)
                continue
            frac = float(_blocked(spec, x, w, r).mean())  # (rays end at the light: a rectangle's part beyond is clipped)
            assert cls != vz.VIS_APART or frac == 0.0, (spec[0], frac)
            assert cls != vz.VIS_COVERS or frac == 1.0, (spec[0], frac)
            found["apart"][0] += cls == vz.VIS_APART
            found["apart"][1] += frac == 0.0
            found["covers"][0] += cls == vz.VIS_COVERS
            found["covers"][1] += frac == 1.0
    print(f"\ncone_overlap found (classified, sampled): {found}")
    assert found["apart"][0] >= 0.8 * found["apart"][1] and found["covers"][0] >= 0.8 * found["covers"][1]
    assert found["apart"][1] >= 20 and found["covers"][1] >= 20  # (measured: 26 and 39 cases)


# ---------------------------------------------------------------------------- culling

CULL_KERNEL = GLSL_READ_POLY + """
void kernel(uint i) {
    vec3 V[POLY_MAX];
    int n = read_poly(i, V);
    vec3 nl = normalize(polygon_normal(V, n));
    float wl = dot(nl, V[0]);
    vec3 cl = vec3(0.0);
    for (int k = 0; k < POLY_MAX; ++k) if (k < n) cl += V[k] / float(n);
    vec3 c = vec3(IN(q, i, 0), IN(q, i, 1), IN(q, i, 2));
    vec3 p0 = vec3(IN(q, i, 4), IN(q, i, 5), IN(q, i, 6)), p1 = vec3(IN(q, i, 7), IN(q, i, 8), IN(q, i, 9));
    mat3 E;
    for (int k = 0; k < 9; ++k) E[k / 3][k % 3] = IN(q, i, 10 + k);
    OUT(y, i, 0) = may_shadow(c, IN(q, i, 3), mat3(0.0), V, n, nl, wl, cl, p0, p1) ? 1.0 : 0.0;
    OUT(y, i, 1) = plane_may_shadow(normalize(c), IN(q, i, 3), V, n, p0, p1) ? 1.0 : 0.0;
    OUT(y, i, 2) = may_shadow(c, 0.0, E, V, n, nl, wl, cl, p0, p1) ? 1.0 : 0.0;
}
"""


def _cull_cases(rng, count):
    polys, rows = [], []
    for _ in range(count):
        PW, _, _ = _random_case(rng)
        p0 = rng.normal(size=3) * 0.6
        p1 = p0 if rng.random() < 0.3 else p0 + rng.normal(size=3) * 0.8  # a surface point, or a segment
        c = rng.normal(size=3) * 1.2 + np.array([0.0, 1.0, 0.0])
        E = np.linalg.qr(rng.normal(size=(3, 3)))[0] * rng.uniform(0.02, 0.5, 3)  # a box's half-extent vectors (rows)
        rows.append(np.concatenate([c, [rng.uniform(0.02, 0.6)], p0, p1, E.reshape(-1)]))
        polys.append(PW)
    return polys, np.array(rows)


def test_culling_is_conservative_and_twin(ctx):
    """may_shadow never drops a sphere or a box that meets the hull of the light and the segment
    (checked against 4000 random points of each hull), drops most of those that miss it, and its
    GLSL twin and plane_may_shadow's agree with numpy on 3000 cases."""
    rng = np.random.default_rng(31)
    polys, q = _cull_cases(rng, 3000)
    P32 = [np.asarray(p, np.float32).astype(np.float64) for p in polys]
    q32 = q.astype(np.float32).astype(np.float64)
    out = run_kernel(ctx, CULL_KERNEL, inputs={"poly": pack(P32), "q": q32.astype(np.float32)}, outputs={"y": 3},
                     includes=["visibility.glsl"])["y"]
    counts = {kind: {"kept": 0, "missed": 0, "dropped": 0} for kind in ("sphere", "box")}
    for i, (PW, row) in enumerate(zip(P32, q32)):
        c, r, p0, p1, E = row[:3], row[3], row[4:7], row[7:10], row[10:19].reshape(3, 3)
        nl = polygon_normal(PW)
        nl /= np.linalg.norm(nl)
        wl, cl = float(nl @ PW[0]), PW.mean(axis=0)
        ok = {"sphere": vz.may_shadow(c, r, np.zeros((3, 3)), PW, nl, wl, cl, p0, p1),
              "box": vz.may_shadow(c, 0.0, E, PW, nl, wl, cl, p0, p1)}
        assert bool(out[i, 0]) == ok["sphere"] and bool(out[i, 2]) == ok["box"], f"case {i}: GLSL {out[i]} numpy {ok}"
        assert bool(out[i, 1]) == vz.plane_may_shadow(c / np.linalg.norm(c), r, PW, p0, p1), f"plane case {i}"
        # the hull's points: random convex combinations of its vertices
        pts = np.vstack([PW, p0, p1])
        X = rng.dirichlet(np.full(len(pts), 0.3), 4000) @ pts
        meets = {"sphere": np.min(np.linalg.norm(X - c, axis=1)) <= r,
                 "box": np.any(np.all(np.abs((X - c) @ np.linalg.inv(E)) <= 1.0, axis=1))}
        for kind in counts:
            assert ok[kind] or not meets[kind], f"case {i}: a {kind} meeting the hull was dropped"
            counts[kind]["kept"] += ok[kind]
            counts[kind]["missed"] += not meets[kind]
            counts[kind]["dropped"] += not meets[kind] and not ok[kind]
    print(f"\nculling (of {len(q)}): {counts}")
    for kind, c in counts.items():
        assert c["dropped"] >= 0.5 * c["missed"], kind
