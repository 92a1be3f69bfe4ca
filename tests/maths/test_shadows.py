"""glsl/shadows.glsl against its numpy twin ltsd.maths.shadows, through a compute shader with the
scene's own uniform block: per light, the candidates of a segment (the per-pixel cull), and at a
point the occluders whose cones meet the light (the per-node cull and cone_overlap), on shipped
scenes with boxes, spheres, rectangles, planes and several lights. The visible measures that
those occluders feed are tested against sampled lights in tests/maths/test_visibility.py."""

from dataclasses import replace

import numpy as np
import pytest

import ltsd
from ltsd.gpu.compute import run_kernel
from ltsd.gpu.defines import pass_defines
from ltsd.maths import shadows as sh
from ltsd.maths.polygon import polygon_normal
from ltsd.maths.tables import load_peak
from ltsd.reference.quadrature import light_rule, visible
from ltsd.scene.limits import MAX_OBJECTS
from ltsd.scene.model import scenes_dir
from ltsd.scene.pack import pack_scene_block

KERNEL = """
void kernel(uint i) {
    int l = int(IN(q, i, 0));
    vec3 p0 = vec3(IN(q, i, 1), IN(q, i, 2), IN(q, i, 3)), p1 = vec3(IN(q, i, 4), IN(q, i, 5), IN(q, i, 6));
    vec3 x = vec3(IN(q, i, 7), IN(q, i, 8), IN(q, i, 9));
    int cand[SHADOW_CANDIDATES];
    int count = shadow_candidates(l, p0, p1, -1, cand);
    OUT(y, i, 0) = float(count);
    for (int s = 0; s < SHADOW_CANDIDATES; ++s) OUT(y, i, 1 + s) = float(cand[s]);
    int cx[SHADOW_CANDIDATES];
    int nx = shadow_candidates(l, x, x, -1, cx);
    vec3 P[POLY_MAX];
    int n = light_polygon(l, x, P);
    float sgn = dot(polygon_normal(P, n), P[0]) > 0.0 ? 1.0 : -1.0;
    int k = scene_occluders(l, x, mat3(1.0), cx, nx, P, n, sgn);
    OUT(y, i, 1 + SHADOW_CANDIDATES) = float(k);
    for (int s = 0; s < SHADOW_CANDIDATES; ++s) {
        // a stored cone as the sum of its unit edge-plane normals (independent of edge order)
        vec3 acc = vec3(0.0);
        for (int e = 0; e < OCCLUDER_EDGES; ++e) {
            vec3 nk = occ_n[s * OCCLUDER_EDGES + e];
            if (s < k && e < occ_ne[s] && dot(nk, nk) > 0.0) acc += normalize(nk);
        }
        for (int c = 0; c < 3; ++c) OUT(y, i, 2 + SHADOW_CANDIDATES + 3 * s + c) = acc[c];
    }
    // the part of the segment that each candidate and any can shadow (t along the unit direction
    // from p0), and the candidates whose parts hold the segment's middle
    float len = length(p1 - p0);
    vec2 span[SHADOW_CANDIDATES];
    vec2 sp = shadow_spans(l, p0, (p1 - p0) / len, vec2(0.0, len), cand, count, span);
    OUT(y, i, 2 + 4 * SHADOW_CANDIDATES) = sp.x;
    OUT(y, i, 3 + 4 * SHADOW_CANDIDATES) = sp.y;
    for (int s = 0; s < SHADOW_CANDIDATES; ++s) {
        OUT(y, i, 4 + 4 * SHADOW_CANDIDATES + 2 * s) = s < count ? span[s].x : 0.0;
        OUT(y, i, 5 + 4 * SHADOW_CANDIDATES + 2 * s) = s < count ? span[s].y : 0.0;
    }
    int near[SHADOW_CANDIDATES];
    int m = candidates_at(0.5 * len, cand, span, count, near);
    OUT(y, i, 4 + 6 * SHADOW_CANDIDATES) = float(m);
    for (int s = 0; s < SHADOW_CANDIDATES; ++s) OUT(y, i, 5 + 6 * SHADOW_CANDIDATES + s) = float(near[s]);
    // the occluders of the node there (the segment as a ray from p0, in world orientation)
    OUT(y, i, 5 + 7 * SHADOW_CANDIDATES) = float(node_occluders(l, n, p0, (p1 - p0) / len, 0.5 * len, mat3(1.0), cand, span, count));
}
"""


def _queries(scene, rng, count):
    """Segments and points in the box around the lights and the camera."""
    pts = np.concatenate([lt.vertices for lt in scene.lights] + [np.asarray(scene.camera.position, float)[None]])
    lo, hi = pts.min(0) - 1.0, pts.max(0) + 1.0
    lo[1] = max(lo[1], 0.02)  # above the floor
    centres = [o.params["center"] for o in scene.objects if o.type != "plane"]
    rows = []
    for q in range(count):
        l = int(rng.integers(len(scene.lights)))
        p0, x = lo + (hi - lo) * rng.random(3), lo + (hi - lo) * rng.random(3)
        if q % 2:  # half of the points behind an object, seen from a point of the light
            c = centres[rng.integers(len(centres))]
            y = scene.lights[l].vertices.mean(0) + 0.5 * rng.normal(size=3)
            x = c + rng.uniform(0.05, 1.5) * (c - y)
        p1 = p0 + rng.normal(size=3) * 1.5
        light = scene.lights[l]
        if not light.two_sided:  # the pass's segments are the part of a ray the light shines on
            w = float(light.normal @ light.vertices[0])
            p0, p1 = [p - 2.0 * min(light.normal @ p - w, 0.0) * light.normal for p in (p0, p1)]
        rows.append(np.concatenate([[l], p0, p1, x]))
    return np.array(rows)


def _width(slots):
    """The kernel's outputs per query: count, candidates, occluder count, cones, hull, spans,
    the middle's count and candidates, the middle's occluder count."""
    return 6 + 7 * slots


def _twin(scene, row, slots):
    l, p0, p1, x = int(row[0]), row[1:4], row[4:7], row[7:10]
    cand = sh.shadow_candidates(scene, l, p0, p1)
    out = np.full(_width(slots), 0.0)
    out[0] = len(cand)
    out[1:1 + slots] = -1
    out[1:1 + len(cand)] = cand
    P = scene.lights[l].vertices - x
    sgn = 1.0 if polygon_normal(P) @ P[0] > 0 else -1.0
    occs = sh.scene_occluders(scene, l, x, np.eye(3), sh.shadow_candidates(scene, l, x, x), P, sgn)
    out[1 + slots] = -1 if occs is None else len(occs)
    for s, o in enumerate(occs or []):
        N = np.cross(o.A, o.B)[o.on]
        N = N[np.linalg.norm(N, axis=1) > 0]
        out[2 + slots + 3 * s: 5 + slots + 3 * s] = (N / np.linalg.norm(N, axis=1, keepdims=True)).sum(0)
    length = np.linalg.norm(p1 - p0)
    spans, hull = sh.shadow_spans(scene, l, p0, (p1 - p0) / length, (0.0, length), cand)
    out[2 + 4 * slots:4 + 4 * slots] = hull
    for s, span in enumerate(spans):
        out[4 + 4 * slots + 2 * s:6 + 4 * slots + 2 * s] = span
    near = sh.candidates_at(0.5 * length, cand, spans)
    out[4 + 6 * slots] = len(near)
    out[5 + 6 * slots:] = -1
    out[5 + 6 * slots:5 + 6 * slots + len(near)] = near
    node = sh.node_occluders(scene, l, p0, (p1 - p0) / length, 0.5 * length, np.eye(3), cand, spans)
    out[5 + 7 * slots] = -1 if node is None else len(node)
    return out


@pytest.mark.parametrize("name", ["shafts", "default", "coloured_lights", "shadow_overlap", "shadow_plate"])
def test_shadows_twin(ctx, name):
    scene = ltsd.load_scene(name).with_overrides(shadows="analytic")
    defines = pass_defines(scene, load_peak())
    slots = defines["SHADOW_CANDIDATES"]
    rows = _queries(scene, np.random.default_rng(11), 500).astype(np.float32)
    out = run_kernel(ctx, KERNEL, inputs={"q": rows}, outputs={"y": _width(slots)}, includes=["shadows.glsl"],
                     defines=defines, blocks={"SceneBlock": pack_scene_block(scene)})["y"]
    ref = np.array([_twin(scene, r.astype(np.float64), slots) for r in rows])
    cand_differ = np.any(out[:, :1 + slots] != ref[:, :1 + slots], axis=1)
    k_out, k_ref = out[:, 1 + slots], ref[:, 1 + slots]
    cones = np.abs(out[:, 2 + slots:2 + 4 * slots] - ref[:, 2 + slots:2 + 4 * slots]).max(axis=1)
    length = np.linalg.norm(rows[:, 4:7] - rows[:, 1:4], axis=1)
    # the hull and each candidate's span, as (t0, t1) pairs, clipped to the segment
    span_out = out[:, 2 + 4 * slots:4 + 6 * slots].reshape(len(rows), -1, 2)
    span_ref = ref[:, 2 + 4 * slots:4 + 6 * slots].reshape(len(rows), -1, 2)
    real = np.arange(1 + slots)[None, :] <= ref[:, :1]  # the hull and the candidates there are
    some = (span_ref[..., 0] < span_ref[..., 1]) & real
    span_err = (np.abs(np.clip(span_out, 0.0, length[:, None, None]) - np.clip(span_ref, 0.0, length[:, None, None])).max(2)
                * real / length[:, None]).max(1)
    near_differ = np.any(out[:, 4 + 6 * slots:5 + 7 * slots] != ref[:, 4 + 6 * slots:5 + 7 * slots], axis=1)
    k_node_out, k_node_ref = out[:, 5 + 7 * slots], ref[:, 5 + 7 * slots]
    print(f"\n{name}: candidates differ on {cand_differ.sum()} of {len(rows)}, occluder counts on "
          f"{np.sum(k_out != k_ref)}; per-pixel candidates {ref[:, 0].mean():.2f}, at the points: covered "
          f"{np.mean(k_ref < 0):.0%}, cut by some cone {np.mean(k_ref > 0):.0%}; worst cone difference "
          f"{cones[k_out == k_ref].max():.1e}; shadow spans (hulls): {some[:, 0].sum()} not empty, "
          f"{np.sum(some[:, 0] & (span_ref[:, 0, 1] - span_ref[:, 0, 0] < 0.99 * length))} narrower than the segment; "
          f"candidates' spans: {some[:, 1:].sum()} not empty; worst difference {span_err.max():.1e} of its length; "
          f"candidates at the middle differ on {near_differ.sum()}, {np.mean(ref[:, 4 + 6 * slots]):.2f} on average; "
          f"its occluders: covered {np.mean(k_node_ref < 0):.0%}, cut {np.mean(k_node_ref > 0):.0%}, counts differ on "
          f"{np.sum(k_node_out != k_node_ref)}")
    assert not cand_differ.any() and np.array_equal(k_out, k_ref)
    assert cones[k_out == k_ref].max() < 1e-4
    assert np.array_equal(some, (span_out[..., 0] < span_out[..., 1]) & real) and span_err.max() < 1e-4
    assert not near_differ.any() and np.array_equal(k_node_out, k_node_ref)
    # the queries meet occluders: segments with candidates, points covered and points cut by a cone
    assert np.sum(ref[:, 0] > 0) >= 50 and np.sum(k_ref < 0) >= 5 and np.sum(k_ref > 0) >= 5


def _alone(scene, l, cid):
    """The scene with candidate cid of light l as its only occluder (light l kept, as the target)."""
    if cid >= MAX_OBJECTS:
        return replace(scene, objects=(), lights=(scene.lights[l], scene.lights[cid - MAX_OBJECTS]))
    return replace(scene, objects=(scene.objects[cid],), lights=(scene.lights[l],))


@pytest.mark.parametrize("name", ["shafts", "default", "coloured_lights", "shadow_float", "shadow_overlap", "shadow_plate",
                                  *(f"shadow_stress/{p.stem}" for p in sorted((scenes_dir() / "shadow_stress").glob("*.toml")))])
def test_candidate_span_holds_every_point_it_shadows(name):
    """candidate_span is where a segment's candidate can shadow, or more: every point of the
    segment outside it sees as much of the light with that candidate as without it (shadow rays
    from the point to ~300 points of the light and its rim, ltsd.reference.quadrature.visible, in
    the scene with that candidate as the only occluder and with none: the light itself stops a
    few grazing rays to an octagon whose vertices are rounded off its plane). Not vacuous: many points fall outside spans narrower
    than the segment, and points inside spans are shadowed. On the shipped scenes and the stress
    scenes (an occluder touching its light, a gap between two, lights of 3 and 8 vertices)."""
    scene = ltsd.load_scene(scenes_dir() / f"{name}.toml").with_overrides(shadows="analytic")
    rows = _queries(scene, np.random.default_rng(5), 150)
    outside = inside = shadowed_inside = 0
    for row in rows:
        l, p0, p1 = int(row[0]), row[1:4], row[4:7]
        light = scene.lights[l]
        length = float(np.linalg.norm(p1 - p0))
        d = (p1 - p0) / length
        Y = np.concatenate([light_rule(light, 4)[0], light.centroid + 0.999 * (light.vertices - light.centroid)])
        bare = replace(scene, objects=(), lights=(light,))
        for cid in sh.shadow_candidates(scene, l, p0, p1):
            alone = _alone(scene, l, cid)
            span = sh.candidate_span(scene, l, cid, light.vertices, p0, d, (0.0, length))
            for t in np.linspace(0.0, length, 16):
                x = p0 + t * d
                if not light.two_sided and light.normal @ x - light.normal @ light.vertices[0] <= 1e-6:
                    continue  # behind a one-sided light: not part of a lit segment
                shadowed = visible(bare, x, Y) & ~visible(alone, x, Y)
                if span[0] <= t <= span[1]:
                    inside += 1
                    shadowed_inside += int(shadowed.any())
                else:
                    outside += 1
                    assert not shadowed.any(), (name, row, cid, t, span)
    print(f"\n{name}: {outside} (point, candidate) pairs outside the candidate's span (none shadowed by it), "
          f"{inside} inside, {shadowed_inside} of them shadowed")
    assert outside >= 100 and shadowed_inside >= 50
