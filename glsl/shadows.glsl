// shadows.glsl — the occluders of a light in the scene (SPEC §10): per pixel and light, the objects
// and other lights that can shadow some point of the ray's lit segment (or one surface point); per
// point, their cones (visibility.glsl). Reads scene.glsl's block; numpy twin: app/maths/shadows.py.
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
