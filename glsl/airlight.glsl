// airlight.glsl — single-scattered air-light along a camera ray, Algorithm 1 (airLight and
// analyticInScatter) of the paper's supplement, unshadowed:
//   A = sigma_s * quadrature_N [ T(0,t) * sum_lights Le T(A) integral_A p(wo, wi) dwi ]
// with the LTSD closed form for the phase integral.
//
// Quadrature (u_nodes): 0 = the paper's trapezoid over N equal intervals (N + 1 evaluations);
// 1 = N equiangular nodes per light (Kulla & Fajardo 2012 made deterministic: the midpoint
// rule in the angle subtended at the light's centre, whose density ~ 1/distance^2 follows
// the in-scatter's falloff; nodes per light, since the integrand is a sum over lights).
// Light transmittance T(A) (u_light_T): 0 = exp(-sigma_t |x - centroid|) (the paper);
// 1 = exp(-sigma_t r) with r the distance to the light's plane along the light's mean
// direction seen from x (normalized vector form factor: the solid-angle-weighted mean).
//
// Frame: world space in, local frame z = wo = -d inside. wo is constant along the ray, so the
// frame and the table lookup (g) are hoisted out of the loop, and a light polygon relative to
// x(t) = o + t d is its polygon relative to o shifted by +t along local z.

#include "ltsd_table.glsl"
#include "medium.glsl"

uniform int u_nodes;    // 0 uniform trapezoid (paper), 1 equiangular midpoint
uniform int u_light_T;  // 0 centroid distance (paper), 1 mean-direction distance

// T(A) for light l seen from x; P is the light relative to x in a frame F (columns = axes in
// world space; identity for world orientation).
vec3 light_transmittance(int l, vec3 x, vec3 P[POLY_MAX], int n, mat3 F) {
    if (u_light_T == 0) return transmittance(x, u_light_centroid[l].xyz);
    vec3 w = vector_form_factor(P, n);
    float lw = length(w);
    if (lw == 0.0) return transmittance(x, u_light_centroid[l].xyz);
    w = F * (w / lw);  // world-space mean direction (sign: toward the light, see below)
    vec3 nl = u_light_normal[l].xyz;
    float h = u_light_normal[l].w - dot(nl, x);  // signed distance from x to the plane along nl
    float c = dot(nl, w);
    if (c * h < 0.0) { w = -w; c = -c; }         // back face of a two-sided light: flip
    // r = h / c, at most the centroid distance: the mean direction leans toward the light's near
    // side, and near the light's plane (h, c -> 0, the vector form factor ill-conditioned) this
    // falls back to the paper's rule
    float r_c = length(u_light_centroid[l].xyz - x);
    float r = abs(h) < r_c * abs(c) ? h / c : r_c;
    return transmittance(x, x + r * w);
}

// Equiangular node k of N for the light centred at c, on the ray segment iv: (t, weight).
vec2 equiangular_node(vec3 o, vec3 d, vec2 iv, vec3 c, float radius, int k, int N) {
    float tc = dot(c - o, d);
    float D = sqrt(max(dot(c - o, c - o) - tc * tc, 0.0) + 0.25 * radius * radius);
    float a = atan(iv.x - tc, D), b = atan(iv.y - tc, D);
    float th = a + (float(k) + 0.5) * (b - a) / float(N);
    float ct = cos(th);
    return vec2(tc + D * tan(th), (b - a) / float(N) * D / (ct * ct));
}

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
        int count = u_nodes == 1 ? N : N + 1;
        for (int s = 0; s <= N; ++s) {
            if (s >= count) break;
            float t, w;
            if (u_nodes == 1) {
                vec2 tw = equiangular_node(o, d, iv, c, u_light_info[l].x, s, N);
                t = tw.x; w = tw.y;
            } else {
                t = iv.x + float(s) * dt;
                w = ((s == 0 || s == N) ? 0.5 : 1.0) * dt;  // trapezoid weights (Eq. 15)
            }
            vec3 x = o + t * d;
            if (!light_reaches(l, x)) continue;
            vec3 P[POLY_MAX];
            for (int k = 0; k < POLY_MAX; ++k) P[k] = P0[k] + vec3(0.0, 0.0, t);
            float f = ltsd_integral(P, n, upper, lower, FORM_AFFINE);
            sum += w * f * transmittance_ray(iv, t) * light_transmittance(l, x, P, n, F);
        }
        total += u_light_radiance[l].rgb * sum;
    }
    return u_sigma_s.rgb * total;
}
