"""Property-based tests of the polygon and air-light maths (hypothesis, derandomized, bounded
example counts).

1. Polygons (GLSL through compute shaders vs the numpy twins): batches of edge-case polygons
   relative to a medium point — vertices exactly on the horizon, an edge on it, the point on
   the light's plane / edge / vertex / inside it, vertices on the z axis, tiny and enormous
   lights — with table parameters at g = +-g_max, beyond it (clamped) and in between, from the
   shipped table and from a synthetic anisotropic one (negative b tails, alpha < 1 peaks).
   Every GLSL value is finite, the measures are non-negative and the phase integral too;
   on well-conditioned polygons (tests/maths/test_glsl_twins.py's criterion) the twins agree.
2. Renders: random scenes and cameras — camera inside / outside / on the face of the medium
   box, axis-aligned views (rays exactly parallel to planes and box slabs), lights behind
   the camera, lights whose plane contains the camera, the camera on a light's vertex, edge or
   face (3 clearances off it: on it the loader refuses the scene), enormous and tiny lights, g = +-g_max and beyond, sigma_t from 0 to 1e3 — rendered by
   the renderer: every pixel finite and >= 0, no exception; the air-light of sampled pixels
   (including the exactly axis-aligned centre ray) agrees with the numpy twin wherever the
   pixel is well-conditioned: moving the light vertices and the ray by float32-rounding-sized
   amounts changes the numpy value by less than a quarter of the tolerance, and at no
   quadrature node is a light's polygon ill-conditioned by the polygon test's criteria (found:
   a node in a two-sided light's plane, 3.5e-5 from its corner: E = 1e-6 of float32 noise
   against 2e-15, 1.3% of the pixel — input perturbations of the float64 twin cannot see it).
   Tolerance: 1e-3 relative (as tests/gpu/test_render.py) plus 1e-4 (test_glsl_twins' RTOL) of the
   same quadrature with each phase integral replaced by the magnitude of the terms it sums
   (|a| S + |b| x the edge-sum magnitude of E(M^-1 A)): a S + b E with b < 0, and E of a light
   near the horizon of the M^-1 frame, cancel, and float32 error scales with what is cancelled
   (found: a pixel 3.5% off at 1.4e-6 where E ~ 1e-7; measured on 40000 edge-case polygons:
   |GLSL - numpy| <= 0.76 x 1e-4 x magnitude wherever the polygon test compares the integral).

The number of examples run and of pixels / polygons compared is printed (pytest -s).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, note, reject, settings
from hypothesis import strategies as st

from ltsd.maths import ltsd as lt

from ltsd.maths import polygon as pg
from ltsd.gpu.compute import run_kernel
from ltsd.gpu.renderer import Renderer
from ltsd.scene import CAMERA_CLEARANCE, NODES, PEAK_LOBES, GClampWarning, SceneError, parse_scene
from ltsd.maths.camera import camera_ray
from ltsd.maths.tables import TABLE_DIR_ENV, load_ltsd
from robust_cases import (POLY_KINDS, SYNTH_G_MAX, airlight_for_ray, airlight_magnitude, make_polygon,
                          nodes_conditioned, perturbed, phase_tables, write_synthetic_tables)
from polygon_cases import COND, GLSL_READ_POLY, RTOL, pack, unpack_row, well_conditioned

POLY_EXAMPLES = 120   # batches of BATCH polygons
BATCH = 48
# The LTSD integral clips at the horizon: the float32 intersection vertices lie off the plane by
# ~eps |q|, which the float64 twin (clipping exactly) does not share. Measured over 20000
# edge-case polygons: relative differences up to 1.8e-4 for plane distance / size in
# [2e-3, 5e-3), at most 6.3e-5 from 5e-3 up. So the integral is compared from 5e-3 up.
COND_CLIP = 5e-3
RENDER_EXAMPLES = 120

# No shrinking: one example is a batch, and shrinking it took > 5 minutes; the assertion
# messages name the offending inputs instead.
SETTINGS = dict(derandomize=True, database=None, deadline=None, print_blob=True,
                phases=[Phase.explicit, Phase.generate],
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much,
                                       HealthCheck.large_base_example])


@pytest.fixture(scope="module")
def synth_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("synthetic_tables")
    write_synthetic_tables(d)
    return d


def _conditioned(P, cond):
    """test_glsl_twins._well_conditioned with another threshold (plane distance / vertex distance)."""
    out = []
    for p in P:
        N = pg.polygon_normal(p)
        nn = np.linalg.norm(N)
        out.append(nn == 0 or abs(np.dot(N / nn, p.mean(0))) > cond * (np.linalg.norm(p, axis=1).max() + 1e-300))
    return np.array(out)


def _table(which, form, synth_dir):
    if which == "synthetic":
        return load_ltsd(form, synth_dir / f"ltsd_hg_{form}.npz")
    return load_ltsd(form)


# --------------------------------------------------------------------------- 1. polygons

def _g_values(g_max):
    return st.one_of(st.sampled_from([g_max, -g_max, 0.0, g_max + 0.005, -(g_max + 0.005)]),
                     st.floats(-g_max, g_max, allow_nan=False))


polygon_params = st.tuples(
    st.sampled_from(POLY_KINDS), st.integers(3, 8),
    st.lists(st.floats(0, 1, exclude_max=True), min_size=6, max_size=6),
    st.lists(st.floats(0, 1, exclude_max=True), min_size=8, max_size=8),
    st.floats(-2, 2), st.floats(-2.5, 1.5), st.integers(0, 7))

KERNEL = GLSL_READ_POLY + """
void kernel(uint i) {
    vec3 P[POLY_MAX]; int n = read_poly(i, P);
    vec3 up = vec3(IN(par, i, 0), IN(par, i, 1), IN(par, i, 2));
    vec3 lo = vec3(IN(par, i, 3), IN(par, i, 4), IN(par, i, 5));
    OUT(y, i, 0) = solid_angle(P, n);
    OUT(y, i, 1) = form_factor(P, n);
    OUT(y, i, 2) = ltsd_integral(P, n, up, lo);
}"""


def test_polygon_twins_on_edge_cases(ctx, synth_dir):
    stats = {"examples": 0, "polygons": 0, "compared": 0, "compared_I": 0, "ill": 0, "worst": 0.0, "worst_rel": 0.0}

    @settings(max_examples=POLY_EXAMPLES, **SETTINGS)
    @given(polys=st.lists(polygon_params, min_size=BATCH, max_size=BATCH),
           which=st.sampled_from(["shipped", "synthetic"]), data=st.data())
    def prop(polys, which, data):
        table = _table(which, "affine", synth_dir)
        g = data.draw(_g_values(table.g_max), label="g")
        rows = table.params(g)
        P = [make_polygon(*p) for p in polys]
        packed = pack(P)
        P = [unpack_row(r) for r in packed]  # float32-rounded, as the shader sees them
        par = np.tile(rows.reshape(1, 6), (len(P), 1)).astype(np.float32)
        r = run_kernel(ctx, KERNEL, {"poly": packed, "par": par}, {"y": 3}, includes=["ltsd.glsl"])["y"].astype(np.float64)
        p64 = par[0].astype(np.float64).reshape(2, 3)
        ref = np.array([[pg.solid_angle(p), pg.form_factor(p), lt.ltsd_integral(p, p64)] for p in P])
        note(f"g={g}, table={which}, rows={rows.tolist()}")
        assert np.all(np.isfinite(r)), [polys[i] for i in np.nonzero(~np.isfinite(r).all(1))[0]]
        assert np.all(np.isfinite(ref))
        # measures: 0 <= S <= 2 pi (a convex planar polygon), 0 <= E <= 1; the phase integral >= 0
        for res in (r, ref):
            assert np.all(res >= 0), [(polys[i], res[i]) for i in np.nonzero((res < 0).any(1))[0]]
            over = (res[:, 0] > np.float32(2 * np.pi)) | (res[:, 1] > 1.0)
            assert not over.any(), [(polys[i], res[i]) for i in np.nonzero(over)[0]]
        # twins agree where float32 can (plane not within COND of the point, measured also after
        # the LTSD's M^-1 scaling, which flattens polygons toward the horizon)
        alpha_min = float(min(p64[0, 0], p64[1, 0]))
        well = well_conditioned(P)
        M_inv = np.array([1 / alpha_min, 1 / alpha_min, 1.0])
        well_clip = _conditioned(P, COND_CLIP) & _conditioned([p * M_inv for p in P], COND_CLIP)
        well = np.column_stack([well, well, well_clip])
        scale = np.array([1.0, 1.0, max(1.0, 2 * np.pi * np.abs(p64[:, 1]).sum() + np.abs(p64[:, 2]).sum())])
        bad = (np.abs(r - ref) > RTOL * np.abs(ref) + 2e-6 * scale) & well
        assert not bad.any(), [(polys[i], r[i], ref[i]) for i in np.nonzero(bad.any(1))[0]]
        used = np.abs(r - ref) / (RTOL * np.abs(ref) + 2e-6 * scale)  # fraction of the tolerance
        stats["worst"] = max(stats["worst"], float(used[well].max()))
        big = (np.abs(ref) > 1e-3) & well
        if big.any():
            stats["worst_rel"] = max(stats["worst_rel"], float((np.abs(r - ref)[big] / np.abs(ref[big])).max()))
        stats["examples"] += 1
        stats["polygons"] += len(P)
        stats["compared"] += int(well.all(1).sum())
        stats["compared_I"] += int(well[:, 2].sum())
        stats["ill"] += int((~well[:, 0]).sum())

    prop()
    print(f"\npolygon properties: {stats['examples']} examples x {BATCH} = {stats['polygons']} edge-case polygons "
          f"({len(POLY_KINDS)} kinds); GLSL/numpy compared: S and E on {stats['polygons'] - stats['ill']} "
          f"well-conditioned ones (plane >= {COND:g} x vertex distance), the LTSD integral on {stats['compared_I']} "
          f"(>= {COND_CLIP:g}, also after M^-1): max rel. diff {stats['worst_rel']:.2e} where |value| > 1e-3, "
          f"largest difference {stats['worst']:.2f} x its tolerance ({RTOL:g} rel. + 2e-6 abs.); "
          f"{stats['ill']} ill-conditioned: finiteness and bounds only")
    # 4 of the 11 kinds put the point in the light's plane (ill-conditioned by construction)
    assert stats["examples"] >= POLY_EXAMPLES and stats["compared"] > stats["polygons"] // 3


# --------------------------------------------------------------------------- 2. renders

SIZES = [(15, 9), (9, 7), (16, 9)]  # odd sizes: the centre ray is exactly the view direction
AXES = [(1, 0, 0), (-1, 0, 0), (0, 0, 1), (0, 0, -1)]


def _vec(lo, hi):
    return st.tuples(*[st.floats(lo, hi, allow_nan=False)] * 3).map(list)


@st.composite
def scenes(draw, g_max):
    scale = 10.0 ** draw(st.floats(-1.5, 2.5))
    W, H = draw(st.sampled_from(SIZES))
    cam_kind = draw(st.sampled_from(["generic", "axis", "in_box", "on_light_vertex", "on_light_edge",
                                     "on_light_face", "on_box_face"]))
    pos = np.array(draw(_vec(-3, 3))) * scale
    # ---- lights
    lights = []
    n_lights = draw(st.integers(1, 3))
    for i in range(n_lights):
        kind = draw(st.sampled_from(["rect", "polygon", "enormous", "tiny", "contains_camera"]))
        centre = np.array(draw(_vec(-3, 3))) * scale
        normal = np.array(draw(_vec(-1, 1)))
        if np.linalg.norm(normal) < 1e-3:
            normal = np.array([0.0, -1.0, 0.0])
        size = 10.0 ** draw(st.floats(-1, 0.5)) * scale
        if kind == "enormous":
            size = 10.0 ** draw(st.floats(2.5, 4.5)) * scale
        elif kind == "tiny":
            size = 1e-3 * scale * draw(st.floats(1, 10))
        elif kind == "contains_camera":  # the light's plane passes through the camera
            normal = draw(st.sampled_from([[0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]]))
            normal = np.array(normal)
            centre = centre - np.dot(centre - pos, normal) * normal
        L = {"intensity": draw(st.sampled_from([1.0, 10.0, 1e4])), "two_sided": draw(st.booleans())}
        if kind == "polygon":
            k = draw(st.integers(3, 8))
            P = make_polygon("generic", k, draw(st.lists(st.floats(0, 1, exclude_max=True), min_size=6, max_size=6)),
                             draw(st.lists(st.floats(0, 1, exclude_max=True), min_size=8, max_size=8)), 0.0, 0.0, 0)
            L["vertices"] = (centre + P * size).tolist()
        else:
            L["rect"] = {"center": centre.tolist(), "size": [size, size * draw(st.floats(0.2, 1.0))], "normal": normal.tolist()}
        lights.append(L)
    # ---- the camera
    from pydantic import ValidationError

    from ltsd.scene.schema import LightTable  # the validated polygon of light 0

    try:
        V0 = LightTable.model_validate(lights[0]).polygon
    except ValidationError:
        reject()
    # A camera ON a light is refused by the loader (ltsd.scene.CAMERA_CLEARANCE); these put it
    # 3 clearances off the light: in its plane just outside a vertex or an edge, or just in
    # front of / behind its face (two-sided lights are seen from both).
    n0 = np.cross(V0[1] - V0[0], V0[2] - V0[0])
    n0 /= np.linalg.norm(n0)
    if cam_kind in ("on_light_vertex", "on_light_edge"):
        j = draw(st.integers(0, len(V0) - 1))
        pos = V0[j].copy() if cam_kind == "on_light_vertex" else 0.5 * (V0[j] + V0[(j + 1) % len(V0)])
        out = pos - V0.mean(axis=0)
        out -= np.dot(out, n0) * n0
        pos = pos + 3 * CAMERA_CLEARANCE * (1 + np.abs(pos).max()) * out / np.linalg.norm(out)
    elif cam_kind == "on_light_face":
        pos = V0.mean(axis=0)
        pos = pos + draw(st.sampled_from([3.0, -3.0])) * CAMERA_CLEARANCE * (1 + np.abs(pos).max()) * n0
    if cam_kind == "axis":
        look = pos + np.array(draw(st.sampled_from(AXES)), float) * scale
    else:
        look = np.array(draw(_vec(-3, 3))) * scale
        if draw(st.booleans()):
            L = lights[draw(st.integers(0, n_lights - 1))]
            look = np.array(L["rect"]["center"]) if "rect" in L else np.mean(L["vertices"], axis=0)
        if np.linalg.norm(look - pos) < 1e-3 * scale:
            look = pos + np.array([0.0, 0.0, -scale])
    fwd = (look - pos) / np.linalg.norm(look - pos)
    first = 1 if cam_kind.startswith("on_light") else 0  # keep the light the camera sits on
    behind = [i for i in range(first, n_lights) if draw(st.booleans())]
    for i in behind:  # centred 2 scene units behind the camera
        L = lights[i]
        shift = -fwd * 2 * scale
        if "rect" in L:
            L["rect"]["center"] = (pos + shift).tolist()
        else:
            V = np.array(L["vertices"])
            L["vertices"] = (V - V.mean(0) + pos + shift).tolist()
    # ---- medium
    sig = st.sampled_from([0.0, 1e-6, 0.01, 0.3, 3.0, 1e3])
    sigma_s = draw(sig) / scale
    sigma_a = draw(sig) / scale
    g = draw(_g_values(g_max))
    medium = {"sigma_s": sigma_s, "sigma_a": sigma_a, "g": g, "max_distance": 20.0 * scale}
    box = draw(st.sampled_from(["none", "around_camera", "away", "face_through_camera", "huge"]))
    if box != "none":
        c = pos if box in ("around_camera", "face_through_camera") else pos + fwd * 4 * scale
        half = np.array(draw(_vec(0.2, 3))) * scale
        if box == "huge":
            half = half * 1e3
        lo, hi = c - half, c + half
        if box == "face_through_camera":
            lo[1] = pos[1]  # the camera sits exactly on the box's bottom face
        medium["box"] = {"min": lo.tolist(), "max": hi.tolist()}
    # ---- objects
    objects = []
    for i in range(draw(st.integers(0, 3))):
        t = draw(st.sampled_from(["floor_at_camera", "plane", "sphere", "box", "rectangle"]))
        if t == "floor_at_camera":  # 3 clearances below the camera: horizontal rays run parallel to it
            below = pos - [0.0, 3 * CAMERA_CLEARANCE * (1 + np.abs(pos).max()), 0.0]
            objects.append({"type": "plane", "normal": [0.0, 1.0, 0.0], "point": below.tolist()})
        elif t == "plane":
            objects.append({"type": "plane", "normal": [0.0, 1.0, 0.0], "point": [0.0, -scale, 0.0]})
        elif t == "sphere":
            objects.append({"type": "sphere", "center": (np.array(draw(_vec(-3, 3))) * scale).tolist(), "radius": scale * draw(st.floats(0.1, 2))})
        elif t == "box":
            objects.append({"type": "box", "center": (np.array(draw(_vec(-3, 3))) * scale).tolist(),
                            "size": (np.array(draw(_vec(0.1, 8))) * scale).tolist(), "rotation": [0.0, draw(st.sampled_from([0.0, 30.0, 90.0])), 0.0]})
        else:
            objects.append({"type": "rectangle", "center": (np.array(draw(_vec(-3, 3))) * scale).tolist(),
                            "size": [scale, scale], "normal": [0.0, 0.0, 1.0]})
    up = [0.0, 1.0, 0.0] if abs(fwd[1]) < 0.99 else [1.0, 0.0, 0.0]
    raw = {"camera": {"position": pos.tolist(), "look_at": look.tolist(), "up": up, "fov": draw(st.sampled_from([1.0, 45.0, 120.0, 179.0]))},
           "medium": medium, "lights": lights, "objects": objects,
           "render": {"width": W, "height": H, "N": draw(st.sampled_from([1, 2, 5, 8])),
                      "form": draw(st.sampled_from(["affine", "paper"])),
                      # the accuracy switches (the mean-direction T(A) is float32-limited near a light's
                      # plane, tests/gpu/test_render.py, and is left out here)
                      "nodes": draw(st.sampled_from(NODES)), "light_T": draw(st.sampled_from(["centroid", "fan-rule"])),
                      "peak": draw(st.sampled_from(PEAK_LOBES))}}
    return raw


def test_render_properties(ctx, synth_dir, monkeypatch):
    renderers = {"shipped": Renderer(ctx), "synthetic": Renderer(ctx)}
    stats = {"examples": 0, "pixels": 0, "compared": 0, "ill": 0, "refused": 0, "clamped": 0, "worst": 0.0, "floored": 0}
    g_max = min(load_ltsd("affine").g_max, SYNTH_G_MAX)

    @settings(max_examples=RENDER_EXAMPLES, **SETTINGS)
    @given(raw=scenes(g_max), which=st.sampled_from(["shipped", "synthetic"]),
           seed=st.integers(0, 2**31 - 1))
    def prop(raw, which, seed):
        note(repr(raw))
        try:
            scene = parse_scene(raw, "<generated>")
        except SceneError as exc:  # only the loader's clean refusals (e.g. a float32-collapsed light)
            stats["refused"] += 1
            note(str(exc))
            reject()
        if which == "synthetic":
            monkeypatch.setenv(TABLE_DIR_ENV, str(synth_dir))
        else:
            monkeypatch.delenv(TABLE_DIR_ENV, raising=False)
        r = renderers[which]
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            full = r.render(scene)  # raises RenderError on a non-finite pixel
            air = r.render(scene.with_overrides(mode="airlight"))
        clamps = [w for w in caught if issubclass(w.category, GClampWarning)]
        assert bool(clamps) == (abs(scene.g) > load_ltsd(scene.form).g_max)
        stats["clamped"] += bool(clamps)
        for img in (full, air):
            assert img.shape == (scene.height, scene.width, 3)
            assert np.all(np.isfinite(img)) and np.all(img >= 0), np.argwhere(~(img >= 0))[:5]
        # air-light twin on the centre pixel (exactly axis-aligned for "axis" cameras) + 4 others
        rng = np.random.default_rng(seed)
        W, H = scene.width, scene.height
        pix = [(W // 2, H // 2)] + [(int(rng.integers(W)), int(rng.integers(H))) for _ in range(4)]
        s_air = scene.with_overrides(mode="airlight")
        p = phase_tables(s_air)
        refs, ok, floors = [], [], []
        for px, py in pix:
            o, d = camera_ray(s_air, W, H, px, py)
            ref = airlight_for_ray(s_air, o, d)
            # float32 cancellation: RTOL of the magnitude of the terms each phase integral sums
            floors.append(RTOL * airlight_magnitude(s_air, o, d, p))
            spread = 0.0
            for _ in range(2):  # float32-rounding-sized perturbations of the lights and the ray
                eps = 1e-6
                sp = perturbed(s_air, rng, eps)
                dp = d + eps * rng.uniform(-1, 1, 3)
                op = o + eps * (np.abs(o).max() + 1e-30) * rng.uniform(-1, 1, 3)
                spread = max(spread, float(np.abs(airlight_for_ray(sp, op, dp / np.linalg.norm(dp)) - ref).max()))
            if not nodes_conditioned(s_air, o, d, p, COND, COND_CLIP):
                spread = np.inf  # a node sees a light edge-on: float32 noise (see the polygon test)
            refs.append(ref)
            ok.append(spread)
        refmax = max(float(np.max(refs)), 0.0)
        for (px, py), ref, spread, floor in zip(pix, refs, ok, floors):
            # + 1e-30: float32 underflows below ~1e-38 (products of tiny transmittances and weights
            # sooner); the float64 twin keeps such values (e.g. 2.6e-99 vs the shader's 0)
            tol = 1e-3 * np.maximum(ref, 1e-3 * refmax) + floor + 1e-30
            stats["pixels"] += 1
            stats["floored"] += bool(np.any(floor > 1e-3 * ref))
            if spread > 0.25 * tol.min():
                stats["ill"] += 1
                continue
            diff = np.abs(air[py, px] - ref)
            assert np.all(diff <= tol), f"pixel {(px, py)}: GLSL {air[py, px]} vs numpy {ref} (spread {spread:.2e})"
            stats["compared"] += 1
            if ref.max() > 0:
                stats["worst"] = max(stats["worst"], float((diff / tol).max()))
        stats["examples"] += 1

    prop()
    print(f"\nrender properties: {stats['examples']} scenes rendered (full + air-light), {stats['refused']} generated "
          f"scenes refused cleanly by the loader, {stats['clamped']} with g beyond g_max (warned); air-light twin "
          f"compared on {stats['compared']} of {stats['pixels']} pixels (largest difference {stats['worst']:.2f} x its "
          f"tolerance: 1e-3 relative + 1e-4 of the cancelled magnitude, which dominated on {stats['floored']} pixels), "
          f"{stats['ill']} ill-conditioned")
    # the generator aims at edge cases: many pixels have a node that sees a light edge-on
    assert stats["examples"] >= RENDER_EXAMPLES // 2 and stats["compared"] > stats["pixels"] // 3
