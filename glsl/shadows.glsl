// shadows.glsl — the occluders of a light in the scene (SPEC §10): per pixel and light, the objects
// and other lights that can shadow some point of the ray's lit segment (or one surface point); per
// point, their cones (visibility.glsl); per ray, the part of it that each can shadow
// (candidate_span, shadow_spans: a node skips the candidates whose part does not hold it,
// candidates_at, node_occluders, and the gauss rule cuts its pieces at the end of their hull).
// Reads scene.glsl's block; numpy twin: app/maths/shadows.py.
//
// Candidate ids: 0 .. objects - 1 the objects, MAX_OBJECTS + j light j (a light is opaque from
// both sides, as in the MC). SHADOW_CANDIDATES (Renderer.ltsd_defines) is the most that any light
// of the scene can have, so no candidate is ever dropped.

#include "scene.glsl"
#include "visibility.glsl"

#ifndef SHADOWS
#define SHADOWS 0  // 1: analytic shadows (the visible part of each light), 0: unshadowed (Algorithm 1)
#endif
#ifndef OCCLUDER_KINDS
#define OCCLUDER_KINDS 31  // bit t: the scene has objects of type t (scene.glsl's OBJ_*); bit 4: other lights
#endif
const int OCC_LIGHT = 4;  // the kind of a light as an occluder (after the object types)
bool occluder_kind(int t) { return ((OCCLUDER_KINDS >> t) & 1) != 0; }

// Object i (not a plane) as c + E u + r w, |u_k| <= 1, |w| <= 1 (visibility.glsl's may_shadow):
// a box by its half-extent vectors, a rectangle by its two, a sphere by its radius.
void object_extent(int i, out vec3 c, out float r, out mat3 E) {
    int type = object_type(i);
    vec4 p0 = u_obj[i * 5 + 1], p1 = u_obj[i * 5 + 2], p2 = u_obj[i * 5 + 3], p3 = u_obj[i * 5 + 4];
    c = p0.xyz;
    r = type == OBJ_SPHERE ? p0.w : 0.0;
    E = type == OBJ_SPHERE ? mat3(0.0) : mat3(p1.xyz, p2.xyz, type == OBJ_BOX ? p3.xyz : vec3(0.0));
}

// Can candidate id shadow light l at all? Not a box, sphere or rectangle wholly behind a one-sided
// light, nor another light behind it or in its plane. The scene check counts the others: the
// most of any light is SHADOW_CANDIDATES (scene.checks.check_analytic_shadows, by the twin).
bool may_occlude(int l, int id) {
    vec3 nl = u_light_normal[l].xyz;
    float wl = u_light_normal[l].w;
    bool two = light_two_sided(l);
    if (id >= MAX_OBJECTS) {
        int j = id - MAX_OBJECTS;
        float dmax = -1e30, amax = 0.0;
        for (int k = 0; k < LIGHT_VERTS; ++k) {
            if (k >= light_vertex_count(j)) break;
            float d = dot(nl, u_light_v[j * LIGHT_VERTS + k].xyz) - wl;
            dmax = max(dmax, d);
            amax = max(amax, abs(d));
        }
        return j != l && (two || dmax > 0.0) && amax > 1e-5 * (1.0 + abs(wl));
    }
    int type = object_type(id);
    vec4 p0 = u_obj[id * 5 + 1], p1 = u_obj[id * 5 + 2], p2 = u_obj[id * 5 + 3], p3 = u_obj[id * 5 + 4];
    float reach = type == OBJ_SPHERE ? p0.w : abs(dot(nl, p1.xyz)) + abs(dot(nl, p2.xyz))
                                              + (type == OBJ_BOX ? abs(dot(nl, p3.xyz)) : 0.0);
    return type == OBJ_PLANE || two || dot(nl, p0.xyz) - wl + reach > 0.0;
}

// The candidates that may shadow light l from some point of the segment p0 p1 (p0 = p1: a surface
// point on object self_obj, which cannot shadow itself: it is convex or flat, and the light is
// clipped to its horizon). Returns their count.
int shadow_candidates(int l, vec3 p0, vec3 p1, int self_obj, out int cand[SHADOW_CANDIDATES]) {
    for (int s = 0; s < SHADOW_CANDIDATES; ++s) cand[s] = -1;
    vec3 V[POLY_MAX];
    int n = light_polygon(l, vec3(0.0), V);
    vec3 nl = u_light_normal[l].xyz, cl = u_light_centroid[l].xyz;
    float wl = u_light_normal[l].w;
    int count = 0;
    for (int i = 0; i < MAX_OBJECTS; ++i) {
        if (i >= num_objects()) break;
        vec4 pl = u_obj[i * 5 + 1];
        vec3 c;
        float r;
        mat3 E;
        object_extent(i, c, r, E);
        bool ok = may_occlude(l, i) && (object_type(i) == OBJ_PLANE ? plane_may_shadow(pl.xyz, pl.w, V, n, p0, p1)
                                                                    : may_shadow(c, r, E, V, n, nl, wl, cl, p0, p1));
        if (ok && i != self_obj && count < SHADOW_CANDIDATES) { cand[count] = i; count++; }
    }
    for (int j = 0; j < MAX_LIGHTS; ++j) {
        if (j >= num_lights()) break;
        bool ok = may_occlude(l, MAX_OBJECTS + j)
                  && may_shadow(u_light_centroid[j].xyz, u_light_info[j].x, mat3(0.0), V, n, nl, wl, cl, p0, p1);
        if (ok && count < SHADOW_CANDIDATES) { cand[count] = MAX_OBJECTS + j; count++; }
    }
    return count;
}

// The part [ta, tb] of the ray segment seg on the far side of the plane m.x = off from light l
// (V[0..n): its vertices) when the whole light is on its near side, m.v >= off: a point beyond
// the plane's near side sees the light without crossing the plane, so an occluder behind it
// cannot shadow that point. span is narrowed to that part (unchanged if the plane does not
// separate the light from the occluder).
void clip_to_separating_plane(vec3 m, float off, vec3 V[POLY_MAX], int n, vec3 o, vec3 d, inout vec2 span) {
    float lo = 1e30;
    for (int k = 0; k < POLY_MAX; ++k) if (k < n) lo = min(lo, dot(m, V[k]) - off);
    if (lo < -1e-5 * (1.0 + abs(off))) return;  // the light is not all on the near side
    float a = dot(m, o) - off, b = dot(m, d);   // m.x(t) - off = a + t b <= 0 on the far side
    if (b > 0.0) span.y = min(span.y, -a / b);
    else if (b < 0.0) span.x = max(span.x, -a / b);
    else if (a > 0.0) span = vec2(span.y, span.x);
}

// The corners of candidate id (a box, a rectangle, a light): Y[0..returned).
int occluder_corners(int id, out vec3 Y[8]) {
    for (int k = 0; k < 8; ++k) Y[k] = vec3(0.0);
    if (id >= MAX_OBJECTS) {
        int j = id - MAX_OBJECTS;
        for (int k = 0; k < LIGHT_VERTS; ++k) Y[k] = u_light_v[j * LIGHT_VERTS + k].xyz;
        return light_vertex_count(j);
    }
    int type = object_type(id);
    vec4 p0 = u_obj[id * 5 + 1], p1 = u_obj[id * 5 + 2], p2 = u_obj[id * 5 + 3], p3 = u_obj[id * 5 + 4];
    mat3 E = mat3(p1.xyz, p2.xyz, type == OBJ_BOX ? p3.xyz : vec3(0.0));
    for (int k = 0; k < 8; ++k)
        Y[k] = p0.xyz + E * vec3((k & 1) != 0 ? 1.0 : -1.0, (k & 2) != 0 ? 1.0 : -1.0, (k & 4) != 0 ? 1.0 : -1.0);
    return type == OBJ_RECT ? 4 : 8;  // a rectangle's corners are the first 4 (the third axis is 0)
}

// The part of the ray segment seg (the lit one) that candidate id of light l can shadow, or a
// superset: the part in front of the light and beyond all of its separating planes. Those are: a
// box's faces, a sphere's tangent plane facing the light's centre, a flat occluder's own plane, and
// per light edge the plane through it that touches the occluder (its outer penumbra):
// m = -q + tau n with q the edge's inward normal in the light's plane, tau = max over the corners y
// of q.(y - a) / n.(y - a), or a sphere's tangent. t0 >= t1: none of it. V[0..n): the light's
// vertices (world).
vec2 candidate_span(int l, int id, vec3 V[POLY_MAX], int n, vec3 o, vec3 d, vec2 seg) {
    vec3 nl = u_light_normal[l].xyz;
    vec2 span = seg;
    int type = id >= MAX_OBJECTS ? OCC_LIGHT : object_type(id), io = id >= MAX_OBJECTS ? 0 : id;
    vec4 p0 = u_obj[io * 5 + 1], p1 = u_obj[io * 5 + 2], p2 = u_obj[io * 5 + 3], p3 = u_obj[io * 5 + 4];
    if (type == OCC_LIGHT || type == OBJ_PLANE || type == OBJ_RECT) {
        vec4 pl = type == OCC_LIGHT ? u_light_normal[id - MAX_OBJECTS] : p0;
        if (type == OBJ_RECT) { pl.xyz = normalize(cross(p1.xyz, p2.xyz)); pl.w = dot(pl.xyz, p0.xyz); }
        clip_to_separating_plane(pl.xyz, pl.w, V, n, o, d, span);
        clip_to_separating_plane(-pl.xyz, -pl.w, V, n, o, d, span);
    } else if (type == OBJ_SPHERE) {
        vec3 m = normalize(u_light_centroid[l].xyz - p0.xyz);
        clip_to_separating_plane(m, dot(m, p0.xyz) + p0.w, V, n, o, d, span);
    } else {
        vec3 ax[3] = vec3[3](p1.xyz, p2.xyz, p3.xyz);
        for (int i = 0; i < 3; ++i) {
            float e = length(ax[i]);
            vec3 m = ax[i] / e;
            clip_to_separating_plane(m, dot(m, p0.xyz) + e, V, n, o, d, span);
            clip_to_separating_plane(-m, e - dot(m, p0.xyz), V, n, o, d, span);
        }
    }
    if (type != OBJ_PLANE) {
        vec3 Y[8];
        int ny = type == OBJ_SPHERE ? 0 : occluder_corners(id, Y);
        float hmin = 1e30, hmax = -1e30;
        for (int k = 0; k < 8; ++k) if (k < ny) { float h = dot(nl, Y[k] - V[0]); hmin = min(hmin, h); hmax = max(hmax, h); }
        float hc = dot(nl, p0.xyz - V[0]);
        if (type == OBJ_SPHERE) { hmin = hc - p0.w; hmax = hc + p0.w; }
        float side = hmin > 0.0 ? 1.0 : (hmax < 0.0 ? -1.0 : 0.0);  // 0: the occluder straddles the plane
        for (int i = 0; i < POLY_MAX; ++i) {
            if (i >= n || side == 0.0) break;
            vec3 a = V[i], q = cross(nl, V[i + 1 < n ? i + 1 : 0] - a);
            float tau = -1e30;
            for (int k = 0; k < 8; ++k) if (k < ny) tau = max(tau, dot(q, Y[k] - a) / (side * dot(nl, Y[k] - a)));
            if (type == OBJ_SPHERE) {
                // the plane's tangent: A + tau B = r |m|, |m|^2 = tau^2 + Q^2, the larger root
                float A = -dot(q, p0.xyz - a), B = side * hc, r = p0.w, Q2 = dot(q, q);
                tau = (-A * B + r * sqrt(A * A + Q2 * (B * B - r * r))) / (B * B - r * r);
            }
            vec3 m = tau * side * nl - q;  // the far side m.(x - a) >= 0 holds the occluder
            clip_to_separating_plane(-m, -dot(m, a), V, n, o, d, span);
        }
    }
    return span;
}

// The spans of the candidates cand[0..count) of light l on the lit segment seg (candidate_span)
// into span[], and their hull: the part of seg that any of them can shadow (t0 >= t1: none).
// airlight.glsl skips a candidate at the nodes outside its span (candidates_at) and cuts its node
// pieces at the hull's far end: a ray that leaves a wall's shadow there has a kink or a step of
// the in-scatter that the light's own cuts do not see.
vec2 shadow_spans(int l, vec3 o, vec3 d, vec2 seg, int cand[SHADOW_CANDIDATES], int count,
                  out vec2 span[SHADOW_CANDIDATES]) {
    vec3 V[POLY_MAX];
    int n = light_polygon(l, vec3(0.0), V);  // once per pixel and light, for every candidate
    vec2 hull = vec2(seg.y, seg.x);
    for (int s = 0; s < SHADOW_CANDIDATES; ++s) {
        span[s] = vec2(seg.y, seg.x);
        if (s >= count) continue;
        span[s] = candidate_span(l, cand[s], V, n, o, d, seg);
        if (span[s].x < span[s].y) hull = vec2(min(hull.x, span[s].x), max(hull.y, span[s].y));
    }
    return hull;
}

// The candidates cand[0..count) whose spans hold t, compacted into near[0..returned): the only
// ones that can shadow the node x(t), so the only ones whose cones it builds and classifies.
int candidates_at(float t, int cand[SHADOW_CANDIDATES], vec2 span[SHADOW_CANDIDATES], int count,
                  out int near[SHADOW_CANDIDATES]) {
    int m = 0;
    for (int s = 0; s < SHADOW_CANDIDATES; ++s) {
        near[s] = -1;
        if (s < count && t >= span[s].x && t <= span[s].y) { near[m] = cand[s]; m++; }
    }
    return m;
}

// The cone of candidate id seen from x, for light l, and how it meets the light P[0..n) (relative
// to x in world orientation; sgn = the sign of its plane's distance; visibility.glsl's
// cone_overlap); none (VIS_APART) where it cannot shadow x: outside the hull of x and the light,
// or a box or sphere wholly beyond the light's plane. Each kind is built and classified in its
// own ONLY_IF block (so the classification's loops run to that kind's edge count), and kinds
// absent from the scene (OCCLUDER_KINDS) are not compiled.
Occluder scene_occluder(int id, int l, vec3 x, vec3 P[POLY_MAX], int n, float sgn, out int overlap) {
    vec3 V[POLY_MAX];
    light_polygon(l, vec3(0.0), V);
    vec3 nl = u_light_normal[l].xyz, cl = u_light_centroid[l].xyz;
    float wl = u_light_normal[l].w;
    float side = dot(nl, x) - wl > 0.0 ? 1.0 : -1.0;
    bool is_light = id >= MAX_OBJECTS;
    int i = is_light ? 0 : id, j = is_light ? id - MAX_OBJECTS : 0;
    int type = is_light ? OCC_LIGHT : object_type(i);
    vec4 p0 = u_obj[i * 5 + 1], p1 = u_obj[i * 5 + 2], p2 = u_obj[i * 5 + 3], p3 = u_obj[i * 5 + 4];
    vec3 c = u_light_centroid[j].xyz;
    float r = u_light_info[j].x;
    mat3 E = mat3(0.0);
    if (!is_light) object_extent(i, c, r, E);
    bool ok = type == OBJ_PLANE || may_shadow(c, r, E, V, n, nl, wl, cl, x, x);
    float hc = side * (dot(nl, p0.xyz) - wl);
    float reach = abs(dot(nl, p1.xyz)) + abs(dot(nl, p2.xyz)) + abs(dot(nl, p3.xyz));
    Occluder o = no_occluder();
    overlap = VIS_APART;
    ONLY_IF(occluder_kind(OBJ_PLANE) && type == OBJ_PLANE) {
        o = plane_occluder(x, p0.xyz, p0.w, V, n);
        overlap = cone_overlap(o, P, n, sgn);
    }
    ONLY_IF(occluder_kind(OBJ_SPHERE) && ok && type == OBJ_SPHERE && hc + p0.w >= 0.0) {
        o = sphere_occluder(x, p0.xyz, p0.w);
        overlap = cone_overlap(o, P, n, sgn);
    }
    ONLY_IF(occluder_kind(OBJ_BOX) && ok && type == OBJ_BOX && hc + reach >= 0.0) {
        o = box_occluder(x, p0.xyz, p1.xyz, p2.xyz, p3.xyz);
        overlap = cone_overlap(o, P, n, sgn);
    }
    ONLY_IF((occluder_kind(OBJ_RECT) || occluder_kind(OCC_LIGHT)) && ok && (type == OBJ_RECT || is_light)) {
        vec3 W[OCC_VERTS];
        for (int k = 0; k < OCC_VERTS; ++k) W[k] = is_light ? u_light_v[j * LIGHT_VERTS + k].xyz : p0.xyz - p1.xyz + p2.xyz;
        if (!is_light) { W[0] = p0.xyz - p1.xyz - p2.xyz; W[1] = p0.xyz + p1.xyz - p2.xyz; W[2] = p0.xyz + p1.xyz + p2.xyz; }
        o = polygon_occluder(x, W, is_light ? light_vertex_count(j) : 4, nl, wl);
        overlap = cone_overlap(o, P, n, sgn);
    }
    return o;
}

// The occluders of light l at x, in the frame F, among the candidates cand[0..count): those whose
// cone meets the light, compacted into the slots 0..returned count (store_occluder); -1 if one of
// them covers the whole light. P, n, sgn as in scene_occluder.
int scene_occluders(int l, vec3 x, mat3 F, int cand[SHADOW_CANDIDATES], int count, vec3 P[POLY_MAX], int n, float sgn) {
    int m = 0;
    for (int s = 0; s < count; ++s) {
        int overlap;
        Occluder o = scene_occluder(cand[s], l, x, P, n, sgn, overlap);
        if (overlap == VIS_COVERS) return -1;
        ONLY_IF(overlap == VIS_PARTIAL) { store_occluder(m, o, F); m++; }
    }
    return m;
}

// The occluders of light l (n vertices) at the air-light node x(t) = o + t d, stored for the
// boundary walk: among the ray's candidates cand[0..count), those whose spans hold t
// (candidates_at) and whose cones meet the light (scene_occluders; F the ray's frame). Returns
// their count; -1: one of them hides all of the light.
int node_occluders(int l, int n, vec3 o, vec3 d, float t, mat3 F, int cand[SHADOW_CANDIDATES],
                   vec2 span[SHADOW_CANDIDATES], int count) {
    vec3 x = o + t * d;
    float sgn = dot(u_light_normal[l].xyz, x) - u_light_normal[l].w < 0.0 ? 1.0 : -1.0;
    int near[SHADOW_CANDIDATES];
    int n_near = candidates_at(t, cand, span, count, near);
    vec3 P[POLY_MAX];
    light_polygon(l, x, P);
    return scene_occluders(l, x, F, near, n_near, P, n, sgn);
}
