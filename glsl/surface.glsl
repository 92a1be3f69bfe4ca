// surface.glsl — direct lighting of an opaque surface point by every polygonal light
// (analyticSurface of Algorithm 1), times the analytic light transmittance T(A).
// World space in; the BRDF integral itself is done by ltc.glsl in the tangent frame.

#include "medium.glsl"

// Diffuse-only stand-in until ltc.glsl (GGX LTC tables) lands: albedo * E(P), tangent frame.
vec3 ltc_shade(vec3 P_world[POLY_MAX], int n, vec3 N, vec3 V, vec3 albedo, float roughness, vec3 F0, bool two_sided) {
    mat3 F = local_frame(N);
    vec3 P[POLY_MAX];
    for (int i = 0; i < POLY_MAX; ++i) P[i] = to_local(P_world[i], F);
    return albedo * form_factor(P, n);
}

vec3 surface_radiance(vec3 x, vec3 N, vec3 V, int obj) {
    vec4 m0 = u_mat[obj * 2], m1 = u_mat[obj * 2 + 1];
    vec3 L = vec3(0.0);
    for (int l = 0; l < MAX_LIGHTS; ++l) {
        if (l >= num_lights()) break;
        if (!light_reaches(l, x)) continue;
        vec3 P[POLY_MAX];
        int n = light_polygon(l, x, P);
        vec3 f = ltc_shade(P, n, N, V, m0.rgb, m0.a, m1.rgb, true);
        L += u_light_radiance[l].rgb * f * transmittance(x, u_light_centroid[l].xyz);
    }
    return L;
}
