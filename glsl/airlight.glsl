// airlight.glsl — single-scattered air-light along a camera ray, Algorithm 1 (airLight and
// analyticInScatter) of the paper's supplement, unshadowed:
//   A = sigma_s * trapezoid_N [ T(0,t) * sum_lights Le T(A) integral_A p(wo, wi) dwi ]
// over N equal intervals of the ray's extent in the medium (N + 1 evaluations), with the
// LTSD closed form for the phase integral and T(A) = transmittance to the light's centroid.
//
// Frame: world space in, local frame z = wo = -d inside. wo is constant along the ray, so the
// frame and the table lookup (g) are hoisted out of the loop, and a light polygon relative to
// x(t) = o + t d is its polygon relative to o shifted by +t along local z.

#include "ltsd_table.glsl"
#include "medium.glsl"

vec3 airlight(vec3 o, vec3 d, vec2 iv, int N, float g) {
    if (iv.y <= iv.x || N < 1) return vec3(0.0);
    mat3 F = local_frame(-d);
    vec3 upper, lower;
    ltsd_fetch(g, upper, lower);
    float dt = (iv.y - iv.x) / float(N);
    vec3 total = vec3(0.0);
    for (int l = 0; l < MAX_LIGHTS; ++l) {
        if (l >= num_lights()) break;
        vec3 P0[POLY_MAX];
        int n = light_polygon(l, o, P0);
        for (int k = 0; k < POLY_MAX; ++k) P0[k] = to_local(P0[k], F);
        vec3 c = u_light_centroid[l].xyz;
        vec3 sum = vec3(0.0);
        for (int s = 0; s <= N; ++s) {
            float t = iv.x + float(s) * dt;
            vec3 x = o + t * d;
            if (!light_reaches(l, x)) continue;
            vec3 P[POLY_MAX];
            for (int k = 0; k < POLY_MAX; ++k) P[k] = P0[k] + vec3(0.0, 0.0, t);
            float f = ltsd_integral(P, n, upper, lower, FORM_AFFINE);
            float w = (s == 0 || s == N) ? 0.5 : 1.0;  // trapezoid weights (Eq. 15)
            sum += w * f * transmittance_ray(iv, t) * transmittance(x, c);
        }
        total += u_light_radiance[l].rgb * sum;
    }
    return u_sigma_s.rgb * dt * total;
}
