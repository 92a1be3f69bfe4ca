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

// A bounding sphere (centre, radius) of object i (not a plane).
vec4 object_bound(int i) {
    int type = object_type(i);
    vec4 p0 = u_obj[i * 5 + 1], p1 = u_obj[i * 5 + 2], p2 = u_obj[i * 5 + 3], p3 = u_obj[i * 5 + 4];
    if (type == OBJ_SPHERE) return p0;
    if (type == OBJ_RECT) return vec4(p0.xyz, sqrt(dot(p1.xyz, p1.xyz) + dot(p2.xyz, p2.xyz)));
    return vec4(p0.xyz, sqrt(dot(p1.xyz, p1.xyz) + dot(p2.xyz, p2.xyz) + dot(p3.xyz, p3.xyz)));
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
        vec4 b = object_bound(i);
        bool ok = object_type(i) == OBJ_PLANE ? plane_may_shadow(pl.xyz, pl.w, V, n, p0, p1)
                                              : may_shadow(b.xyz, b.w, V, n, nl, wl, cl, p0, p1);
        if (ok && i != self_obj && count < SHADOW_CANDIDATES) { cand[count] = i; count++; }
    }
    for (int j = 0; j < MAX_LIGHTS; ++j) {
        if (j >= num_lights()) break;
        bool ok = j != l && may_shadow(u_light_centroid[j].xyz, u_light_info[j].x, V, n, nl, wl, cl, p0, p1);
        if (ok && count < SHADOW_CANDIDATES) { cand[count] = MAX_OBJECTS + j; count++; }
    }
    return count;
}

// The cone of candidate id seen from x, for light l; none where it cannot shadow x (outside the
// hull of x and the light, or a box or sphere wholly beyond the light's plane).
Occluder scene_occluder(int id, int l, vec3 x) {
    vec3 V[POLY_MAX];
    int n = light_polygon(l, vec3(0.0), V);
    vec3 nl = u_light_normal[l].xyz, cl = u_light_centroid[l].xyz;
    float wl = u_light_normal[l].w;
    float side = dot(nl, x) - wl > 0.0 ? 1.0 : -1.0;
    vec3 W[OCC_VERTS];
    if (id >= MAX_OBJECTS) {
        int j = id - MAX_OBJECTS;
        if (!may_shadow(u_light_centroid[j].xyz, u_light_info[j].x, V, n, nl, wl, cl, x, x)) return no_occluder();
        for (int k = 0; k < OCC_VERTS; ++k) W[k] = u_light_v[j * LIGHT_VERTS + k].xyz;
        return polygon_occluder(x, W, light_vertex_count(j), nl, wl);
    }
    int type = object_type(id);
    vec4 p0 = u_obj[id * 5 + 1], p1 = u_obj[id * 5 + 2], p2 = u_obj[id * 5 + 3], p3 = u_obj[id * 5 + 4];
    if (type == OBJ_PLANE) return plane_occluder(x, p0.xyz, p0.w, V, n);
    vec4 b = object_bound(id);
    if (!may_shadow(b.xyz, b.w, V, n, nl, wl, cl, x, x)) return no_occluder();
    float hc = side * (dot(nl, p0.xyz) - wl);
    // (no ?: between structures: GLSL ES 3.00 forbids it)
    if (type == OBJ_SPHERE) {
        if (hc + p0.w < 0.0) return no_occluder();
        return sphere_occluder(x, p0.xyz, p0.w);
    }
    if (type == OBJ_BOX) {
        if (hc + abs(dot(nl, p1.xyz)) + abs(dot(nl, p2.xyz)) + abs(dot(nl, p3.xyz)) < 0.0) return no_occluder();
        return box_occluder(x, p0.xyz, p1.xyz, p2.xyz, p3.xyz);
    }
    for (int k = 0; k < OCC_VERTS; ++k) W[k] = p0.xyz - p1.xyz + p2.xyz;
    W[0] = p0.xyz - p1.xyz - p2.xyz; W[1] = p0.xyz + p1.xyz - p2.xyz; W[2] = p0.xyz + p1.xyz + p2.xyz;
    return polygon_occluder(x, W, 4, nl, wl);
}

// The occluders of light l at x, in the frame F, among the candidates cand[0..count): those with a
// cone there, compacted into the slots 0..returned count (visibility.glsl's store_occluder).
int scene_occluders(int l, vec3 x, mat3 F, int cand[SHADOW_CANDIDATES], int count) {
    int m = 0;
    for (int s = 0; s < count; ++s) {
        Occluder o = scene_occluder(cand[s], l, x);
        if (o.any) { store_occluder(m, o, F); m++; }
    }
    return m;
}
