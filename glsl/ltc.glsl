// ltc.glsl — surface shading of polygonal lights: Lambertian diffuse plus GGX specular with
// Linearly Transformed Cosines (SPEC §5; Heitz, Dupuy, Hill, Neubelt 2016, fitted by this
// project: fit_tables/fit_ltc.py). numpy twin: app/maths/ltc.py (same function names).
//
// Frame and conventions. ltc_evaluate / ltc_diffuse take the polygon RELATIVE TO THE SHADING
// POINT in the tangent frame: normal = +z, view direction (sin theta_v, 0, cos theta_v).
// ltc_shade takes it in world orientation and builds that frame from N and V (T = V projected
// on the tangent plane, B = N x T). roughness is perceptual (GGX alpha = roughness^2); GGX with
// Smith height-correlated masking-shadowing; Fresnel is Schlick, split into the table's A and B.
//
// Tables (LTCTable.texture_arrays / .uniforms in app/maths/tables.py, uploaded by app/gpu/tables.py):
//   u_ltc_minv  RGBA32F, width n_r (roughness), height n_s (s = sqrt(1 - cos theta_v)):
//               (a, b, c, d) of M^-1 = [[a, 0, b], [0, 1, 0], [c, 0, d]]
//   u_ltc_amp   RG32F, same grid: (A, B), A = integral_H f_r cos (F = 1) = directional albedo,
//               B = integral_H f_r cos (1 - v.h)^5
//   u_ltc_grid  vec4 (roughness at texel 0, at texel n_r-1, s at texel 0, at texel n_s-1)
// Texels are read with texelFetch and interpolated bilinearly in float (texel-centre, clamped):
// hardware linear filtering uses ~8-bit weights.
//
// Normalisation (what ltc_shade returns, per unit emitted radiance Le; the renderer multiplies
// by Le):  albedo * E(P)  +  (F0 A + (1 - F0) B) * E(M^-1 clip_H(P)) / h
// where E is the normalised clamped-cosine integral ((1/pi) integral max(cos, 0) dw, E = 1 for
// the whole hemisphere) and h = E(M^-1 H) the share of the LTC lobe above the surface's horizon
// H: the lobe is restricted to H and renormalised there, so under a hemisphere of radiance 1 a
// Lambertian surface returns albedo and the specular term its directional albedo
// F0 A + (1 - F0) B. Diffuse and specular are simply added (no energy coupling).
//
// Horizon: the polygon is clipped to the SURFACE's horizon before the transform (a light below
// the surface never leaks onto it) and, after M^-1, to the cosine's horizon. Two clips can add
// two vertices: the second clip is streamed into the edge sum, so POLY_MAX - 1 light vertices
// are always enough. One-sided lights (two_sided = false) give 0 when the point is behind them
// (decided from the unclipped plane, as faces_origin does).

#include "polygon.glsl"
#include "visibility.glsl"

uniform sampler2D u_ltc_minv;
uniform sampler2D u_ltc_amp;
uniform vec4 u_ltc_grid;

// Bilinear table lookup at (cos theta_v, roughness), texel-centre, clamped, in float.
void ltc_fetch(float cos_theta_v, float roughness, out vec4 minv, out vec2 amp) {
    ivec2 size = textureSize(u_ltc_minv, 0);
    float u = clamp((roughness - u_ltc_grid.x) / (u_ltc_grid.y - u_ltc_grid.x), 0.0, 1.0) * float(size.x - 1);
    float s = sqrt(1.0 - clamp(cos_theta_v, 0.0, 1.0));
    float w = clamp((s - u_ltc_grid.z) / (u_ltc_grid.w - u_ltc_grid.z), 0.0, 1.0) * float(size.y - 1);
    int i0 = min(int(floor(u)), size.x - 2);
    int j0 = min(int(floor(w)), size.y - 2);
    float tu = u - float(i0);
    float tw = w - float(j0);
    minv = mix(mix(texelFetch(u_ltc_minv, ivec2(i0, j0), 0), texelFetch(u_ltc_minv, ivec2(i0 + 1, j0), 0), tu),
               mix(texelFetch(u_ltc_minv, ivec2(i0, j0 + 1), 0), texelFetch(u_ltc_minv, ivec2(i0 + 1, j0 + 1), 0), tu), tw);
    vec2 a0 = mix(texelFetch(u_ltc_amp, ivec2(i0, j0), 0).xy, texelFetch(u_ltc_amp, ivec2(i0 + 1, j0), 0).xy, tu);
    vec2 a1 = mix(texelFetch(u_ltc_amp, ivec2(i0, j0 + 1), 0).xy, texelFetch(u_ltc_amp, ivec2(i0 + 1, j0 + 1), 0).xy, tu);
    amp = mix(a0, a1, tw);
}

// M^-1 = [[a, 0, b], [0, 1, 0], [c, 0, d]] from (a, b, c, d); GLSL matrices are column-major.
mat3 ltc_minv_matrix(vec4 p) {
    return mat3(p.x, 0.0, p.z, 0.0, 1.0, 0.0, p.y, 0.0, p.w);
}

// h = E(M^-1 H) = (1 + n_z) / 2, n = sign(det M^-1) (-c, 0, a) / |(-c, 0, a)|.
float ltc_horizon_share(vec4 p) {
    float det = p.x * p.w - p.y * p.z;
    return 0.5 * (1.0 + (det >= 0.0 ? 1.0 : -1.0) * p.x / length(vec2(p.x, p.z)));
}

// z component of one edge's term of the vector form factor (same form as polygon.glsl).
float ltc_edge_z(vec3 a, vec3 b) {
    vec3 c = cross(b - a, a);  // = b x a without cancellation
    float s = length(c);
    return s > 0.0 ? c.z * (atan(s, dot(a, b)) / s) : 0.0;
}

// E(clip_{z>=0}(Q)): the Sutherland-Hodgman clip of clip_to_upper, streamed into the edge sum
// (its output may have POLY_MAX + 1 vertices, so it is never stored).
float ltc_clipped_form_factor(vec3 Q[POLY_MAX], int m) {
    float F = 0.0;
    vec3 first = vec3(0.0);
    vec3 prev = vec3(0.0);
    int k = 0;
    for (int i = 0; i < POLY_MAX; ++i) {
        if (i >= m) break;
        vec3 a = Q[i];
        vec3 b = Q[(i + 1 == m) ? 0 : i + 1];
        if (a.z >= 0.0) {
            if (k == 0) first = a; else F += ltc_edge_z(prev, a);
            prev = a; k++;
        }
        if ((a.z > 0.0 && b.z < 0.0) || (a.z < 0.0 && b.z > 0.0)) {
            float t = a.z / (a.z - b.z);
            vec3 q = a + t * (b - a);
            q = vec3(q.xy, 0.0);
            if (k == 0) first = q; else F += ltc_edge_z(prev, q);
            prev = q; k++;
        }
    }
    if (k < 3) return 0.0;
    F += ltc_edge_z(prev, first);
    return abs(F) * INV_2PI;
}

// integral over the light of the LTC D_M restricted to the surface's upper hemisphere:
// E(M^-1 clip_H(P)) clipped again to the cosine's horizon. P in the tangent frame.
float ltc_evaluate(vec3 P[POLY_MAX], int n, vec4 minv, bool two_sided) {
    if (n < 3) return 0.0;
    if (!two_sided && !faces_origin(P, n)) return 0.0;
    vec3 Q[POLY_MAX];
    int m = clip_to_upper(P, n, Q);
    if (m < 3) return 0.0;
    mat3 Mi = ltc_minv_matrix(minv);
    for (int i = 0; i < POLY_MAX; ++i) {
        if (i >= m) break;
        vec3 y = Mi * Q[i];
        float l = length(y);
        Q[i] = l > 0.0 ? y / l : y;  // unit vertices: same cone, no float32 overflow for big M^-1
    }
    return ltc_clipped_form_factor(Q, m);
}

// E(clip_H(P)), the LTC with M = I.
float ltc_diffuse(vec3 P[POLY_MAX], int n, bool two_sided) {
    if (n < 3) return 0.0;
    if (!two_sided && !faces_origin(P, n)) return 0.0;
    return min(ltc_clipped_form_factor(P, n), 1.0);  // form_factor(P, n), the clip streamed
}

// Tangent frame (columns T, B, N) with V in the T-N plane; to_local(v, F) expresses v in it.
mat3 ltc_shading_frame(vec3 N, vec3 V) {
    vec3 T = V - N * dot(N, V);
    float lt = length(T);
    T = lt > 1e-6 ? T / lt : local_frame(N)[0];
    return mat3(T, cross(N, T), N);
}

// Reflected radiance per unit emitted radiance of a light polygon P_world (relative to the
// shading point, world orientation): albedo E(P) + (F0 A + (1 - F0) B) E(M^-1 clip_H(P)) / h.
vec3 ltc_shade(vec3 P_world[POLY_MAX], int n, vec3 N, vec3 V, vec3 albedo, float roughness, vec3 F0, bool two_sided) {
    mat3 F = ltc_shading_frame(N, V);
    vec3 P[POLY_MAX];
    for (int i = 0; i < POLY_MAX; ++i) P[i] = to_local(P_world[i], F);
    float cv = clamp(dot(N, V), 0.0, 1.0);
    vec4 minv;
    vec2 amp;
    ltc_fetch(cv, roughness, minv, amp);
    float E_d = ltc_diffuse(P, n, two_sided);
    float E_s = ltc_evaluate(P, n, minv, two_sided) / ltc_horizon_share(minv);
    return albedo * E_d + (F0 * amp.x + (1.0 - F0) * amp.y) * E_s;
}

// ltc_shade over the part of the light that the point sees behind the occluders in slots 0..count
// (visibility.glsl; relative to the point, world orientation): the same terms, with E(clip_H(P))
// and E(M^-1 clip_H(P)) taken over the visible region's boundary. Twin: ltsd.maths.ltc.ltc_shade_visible.
vec3 ltc_shade_visible(vec3 P_world[POLY_MAX], int n, vec3 N, vec3 V, vec3 albedo, float roughness, vec3 F0, bool two_sided,
                       int count) {
    mat3 F = ltc_shading_frame(N, V);
    vec3 P[POLY_MAX];
    for (int i = 0; i < POLY_MAX; ++i) P[i] = to_local(P_world[i], F);
    if (n < 3 || (!two_sided && !faces_origin(P, n))) return vec3(0.0);
    rotate_occluders(count, F);
    float cv = clamp(dot(N, V), 0.0, 1.0);
    vec4 minv;
    vec2 amp;
    ltc_fetch(cv, roughness, minv, amp);
    float sgn = dot(polygon_normal(P, n), P[0]) > 0.0 ? 1.0 : -1.0;
    vec2 E = visible_form_factors(P, n, sgn, ltc_minv_matrix(minv), count);
    return albedo * E.x + (F0 * amp.x + (1.0 - F0) * amp.y) * (E.y / ltc_horizon_share(minv));
}
