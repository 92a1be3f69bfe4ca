// surface.glsl — direct lighting of an opaque surface point by every polygonal light
// (analyticSurface of Algorithm 1), times the light transmittance T(A) (u_light_T).
// World space in; the BRDF integral itself is done by ltc.glsl in the tangent frame.
// numpy twin: app/maths/surface.py (surface_radiance).

#include "medium.glsl"
#include "light_transmittance.glsl"
#include "ltc.glsl"
#include "shadows.glsl"

vec3 surface_radiance(vec3 x, vec3 N, vec3 V, int obj) {
    vec4 m0 = u_mat[obj * 2], m1 = u_mat[obj * 2 + 1];
    vec3 L = vec3(0.0);
    for (int l = 0; l < MAX_LIGHTS; ++l) {
        if (l >= num_lights()) break;
        if (!light_reaches(l, x)) continue;
        vec3 P[POLY_MAX];
        int n = light_polygon(l, x, P);
#if SHADOWS
        // the part of the light that x sees (SPEC §10): the objects and lights in the hull of x and
        // the light whose cones meet it; k = -1: one of them hides all of it
        int cand[SHADOW_CANDIDATES];
        int count = shadow_candidates(l, x, x, obj, cand);
        float sgn = dot(polygon_normal(P, n), P[0]) > 0.0 ? 1.0 : -1.0;
        int k = scene_occluders(l, x, mat3(1.0), cand, count, P, n, sgn);
        vec3 f = vec3(0.0);
        ONLY_IF(k == 0) f = ltc_shade(P, n, N, V, m0.rgb, m0.a, m1.rgb, true);
        ONLY_IF(k > 0) f = ltc_shade_visible(P, n, N, V, m0.rgb, m0.a, m1.rgb, true, k);
#else
        vec3 f = ltc_shade(P, n, N, V, m0.rgb, m0.a, m1.rgb, true);
#endif
        // T(A) by the selected rule (light_transmittance.glsl), cosine-weighted about the normal
        L += u_light_radiance[l].rgb * f * light_transmittance_T(l, x, P, n, mat3(1.0), N, 0.0, WEIGHT_COSINE);
    }
    return L;
}
