// scene.glsl — scene data (one std140 uniform block) and ray casting against the analytic
// primitives and the lights; mirrored by app/scene/pack.py (packing) and app/maths/raycast.py.
//
// World space, right-handed, +y up (SPEC §2). Lights are convex polygons, vertices
// counter-clockwise seen from the emitting side. Objects (u_obj, 5 vec4 per object):
//   head = (type, 0, 0, 0), type 0 plane, 1 rectangle, 2 box, 3 sphere
//   plane:     p0 = (unit normal, offset)  with dot(normal, x) = offset
//   rectangle: p0 = centre, p1 = half-extent vector u, p2 = half-extent vector v
//   box:       p0 = centre, p1..p3 = half-extent vectors of its three orthogonal axes
//   sphere:    p0 = (centre, radius)
// Surfaces are two-sided: the returned normal faces the incoming ray.

#include "polygon.glsl"

#ifndef MAX_LIGHTS
#define MAX_LIGHTS 8
#endif
#ifndef MAX_OBJECTS
#define MAX_OBJECTS 32
#endif
#define LIGHT_VERTS 8

const int OBJ_PLANE = 0;
const int OBJ_RECT = 1;
const int OBJ_BOX = 2;
const int OBJ_SPHERE = 3;

layout(std140) uniform SceneBlock {
    vec4 u_light_v[MAX_LIGHTS * LIGHT_VERTS];  // vertices (xyz), padded by repeating the last one
    vec4 u_light_radiance[MAX_LIGHTS];         // rgb radiance, w = vertex count (unpadded)
    vec4 u_light_centroid[MAX_LIGHTS];         // xyz centroid, w = 1 if two-sided
    vec4 u_light_normal[MAX_LIGHTS];           // unit normal (emitting side), w = dot(normal, v0)
    vec4 u_light_info[MAX_LIGHTS];             // x = radius (largest centroid-vertex distance)
    vec4 u_obj[MAX_OBJECTS * 5];
    vec4 u_mat[MAX_OBJECTS * 2];               // (albedo, roughness), (F0, 0)
    vec4 u_sigma_s;                            // rgb
    vec4 u_sigma_a;                            // rgb
    vec4 u_box_min;                            // xyz, w = 1 if the medium is bounded by the box
    vec4 u_box_max;                            // xyz, w = max distance of rays leaving the scene
    vec4 u_counts;                             // (lights, objects, 0, 0)
};

// LIGHT_COUNT, OBJECT_TYPES (the LTSD pass, Renderer.ltsd_defines): the scene's light count and
// object types as compile-time constants, so the loops over them have constant trip counts and
// each object is intersected by its own primitive only (llvmpipe executes untaken branches).
#ifdef LIGHT_COUNT
int num_lights() { return LIGHT_COUNT; }
#else
int num_lights() { return int(u_counts.x); }
#endif
#ifdef OBJECT_TYPES
const int OBJECT_TYPE[] = int[](OBJECT_TYPES);  // one entry more than the objects (never 0 long)
int num_objects() { return OBJECT_TYPE.length() - 1; }
int object_type(int i) { return OBJECT_TYPE[i]; }
#else
int num_objects() { return int(u_counts.y); }
int object_type(int i) { return int(u_obj[i * 5].x); }
#endif
// LIGHT_NV (the LTSD pass): every light as LIGHT_NV vertices, the shorter ones padded in the block
// by repeating their last vertex (degenerate edges add exactly 0), so loops over vertices have
// compile-time trip counts and indices (SPEC §9).
#ifdef LIGHT_NV
int light_vertex_count(int l) { return LIGHT_NV; }
#else
int light_vertex_count(int l) { return int(u_light_radiance[l].w); }
#endif
bool light_two_sided(int l) { return u_light_centroid[l].w > 0.5; }

// Light polygon relative to the point x (world orientation), padded to POLY_MAX.
int light_polygon(int l, vec3 x, out vec3 P[POLY_MAX]) {
    int n = light_vertex_count(l);
    for (int k = 0; k < POLY_MAX; ++k) P[k] = vec3(0.0);
    for (int k = 0; k < LIGHT_VERTS; ++k) if (k < n) P[k] = u_light_v[l * LIGHT_VERTS + k].xyz - x;
    return n;
}

// Does light l send light toward x? (One-sided lights emit on the side their normal points to.)
// Points within float32 rounding of the light's plane (e.g. the last quadrature node of a ray
// that hits the light) count as behind it, so both twins agree on them.
bool light_reaches(int l, vec3 x) {
    float w = u_light_normal[l].w;
    return light_two_sided(l) || dot(u_light_normal[l].xyz, x) - w > 1e-5 * (1.0 + abs(w));
}

struct Hit {
    float t;
    vec3 n;     // unit, facing the ray
    int kind;   // 0 none, 1 object, 2 light
    int id;
};

bool hit_plane(vec3 n, float off, vec3 o, vec3 d, out float t) {
    float dn = dot(n, d);
    t = dn != 0.0 ? (off - dot(n, o)) / dn : -1.0;
    return t > 0.0;
}

// Slab test in the box's frame; a ray starting inside hits the far side (rooms are boxes).
bool hit_box(vec3 c, vec3 a0, vec3 a1, vec3 a2, vec3 o, vec3 d, out float t, out vec3 n) {
    vec3 axes[3] = vec3[3](a0, a1, a2);
    float tn = -1e30, tf = 1e30;
    vec3 nn = vec3(0.0), nf = vec3(0.0);
    for (int i = 0; i < 3; ++i) {
        vec3 e = axes[i] / dot(axes[i], axes[i]);
        float oi = dot(o - c, e), di = dot(d, e);
        if (di == 0.0) { if (abs(oi) > 1.0) return false; continue; }
        float t0 = (-1.0 - oi) / di, t1 = (1.0 - oi) / di;
        vec3 ax = normalize(axes[i]);
        vec3 n0 = -ax * sign(di);  // outward normal of the face entered first
        if (t0 > t1) { float s = t0; t0 = t1; t1 = s; }
        if (t0 > tn) { tn = t0; nn = n0; }
        if (t1 < tf) { tf = t1; nf = -n0; }
    }
    if (tn > tf || tf <= 0.0) return false;
    if (tn > 0.0) { t = tn; n = nn; } else { t = tf; n = -nf; }
    return true;
}

bool hit_sphere(vec3 c, float r, vec3 o, vec3 d, out float t, out vec3 n) {
    vec3 oc = o - c;
    float b = dot(oc, d);
    float q = dot(oc, oc) - r * r;
    float disc = b * b - q;
    if (disc < 0.0) return false;
    float s = sqrt(disc);
    // stable roots: q = t0 t1
    float t0 = (b > 0.0) ? -b - s : q / (-b + s);
    float t1 = (b > 0.0) ? q / (-b - s) : -b + s;
    if (t0 > t1) { float tmp = t0; t0 = t1; t1 = tmp; }
    t = t0 > 0.0 ? t0 : t1;
    if (t <= 0.0) return false;
    n = (o + t * d - c) / r;
    if (dot(n, d) > 0.0) n = -n;
    return true;
}

bool hit_object(int i, vec3 o, vec3 d, out float t, out vec3 n) {
    int type = object_type(i);
    vec4 p0 = u_obj[i * 5 + 1], p1 = u_obj[i * 5 + 2], p2 = u_obj[i * 5 + 3], p3 = u_obj[i * 5 + 4];
    n = vec3(0.0, 1.0, 0.0);
    t = -1.0;
    if (type == OBJ_PLANE) {
        if (!hit_plane(p0.xyz, p0.w, o, d, t)) return false;
        n = p0.xyz;
    } else if (type == OBJ_RECT) {
        vec3 nr = normalize(cross(p1.xyz, p2.xyz));
        if (!hit_plane(nr, dot(nr, p0.xyz), o, d, t)) return false;
        vec3 q = o + t * d - p0.xyz;
        if (abs(dot(q, p1.xyz)) > dot(p1.xyz, p1.xyz) || abs(dot(q, p2.xyz)) > dot(p2.xyz, p2.xyz)) return false;
        n = nr;
    } else if (type == OBJ_BOX) {
        return hit_box(p0.xyz, p1.xyz, p2.xyz, p3.xyz, o, d, t, n);
    } else {
        return hit_sphere(p0.xyz, p0.w, o, d, t, n);
    }
    if (dot(n, d) > 0.0) n = -n;
    return true;
}

bool hit_light(int l, vec3 o, vec3 d, out float t) {
    vec3 nl = u_light_normal[l].xyz;
    if (!hit_plane(nl, u_light_normal[l].w, o, d, t)) return false;
    vec3 x = o + t * d;
    int n = light_vertex_count(l);
    for (int k = 0; k < LIGHT_VERTS; ++k) {
        if (k >= n) break;
        vec3 a = u_light_v[l * LIGHT_VERTS + k].xyz;
        vec3 b = u_light_v[l * LIGHT_VERTS + ((k + 1 == n) ? 0 : k + 1)].xyz;
        if (dot(cross(b - a, x - a), nl) < 0.0) return false;
    }
    return true;
}

// Nearest hit along o + t d, t in (t_min, t_max).
Hit ray_cast(vec3 o, vec3 d, float t_min, float t_max) {
    Hit h;
    h.t = t_max; h.n = vec3(0.0); h.kind = 0; h.id = -1;
    for (int i = 0; i < MAX_OBJECTS; ++i) {
        if (i >= num_objects()) break;
        float t; vec3 n;
        if (hit_object(i, o, d, t, n) && t > t_min && t < h.t) { h.t = t; h.n = n; h.kind = 1; h.id = i; }
    }
    for (int l = 0; l < MAX_LIGHTS; ++l) {
        if (l >= num_lights()) break;
        float t;
        if (hit_light(l, o, d, t) && t > t_min && t < h.t) { h.t = t; h.n = u_light_normal[l].xyz; h.kind = 2; h.id = l; }
    }
    return h;
}
