// surface.glsl — direct lighting of an opaque surface point by every polygonal light
// (analyticSurface of Algorithm 1), times the light transmittance T(A) (u_light_T).
// World space in; the BRDF integral itself is done by ltc.glsl in the tangent frame.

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
        vec3 f;
#if SHADOWS
        // the part of the light that x sees (SPEC §10): the objects and lights in the hull of x and the light
        int cand[SHADOW_CANDIDATES];
        int count = shadow_candidates(l, x, x, obj, cand);
        int k = count > 0 ? scene_occluders(l, x, mat3(1.0), cand, count) : 0;
        if (k > 0) f = ltc_shade_visible(P, n, N, V, m0.rgb, m0.a, m1.rgb, true, k);
        else
#endif
        f = ltc_shade(P, n, N, V, m0.rgb, m0.a, m1.rgb, true);
        // T(A) by the selected rule (light_transmittance.glsl), cosine-weighted about the normal
        L += u_light_radiance[l].rgb * f * light_transmittance_T(l, x, P, n, mat3(1.0), N, 0.0, WEIGHT_COSINE);
    }
    return L;
}
