// light_transmittance.glsl — T(A), the one transmittance per light that multiplies the analytic
// in-scatter (airlight.glsl) and the LTC surface term (surface.glsl); numpy twin:
// app/maths/light_transmittance.py (light_transmittance_T and its helpers, same names).
//
// LTSD_LIGHT_T, a compile-time constant (Renderer.ltsd_defines), selects the rule (issue 10):
//   0 "centroid":       exp(-sigma_t |x - centroid|), the paper's;
//   1 "mean-direction": distance to the light's plane along the light's mean direction seen
//                       from x (normalized vector form factor), clamped to the centroid distance;
//   2 "fan-rule":       a weighted quadrature of the exact transmittance over the light,
//                       T(A) = sum_k w_k T(x, y_k) / sum_k w_k: the light seen from x is cut into
//                       the spherical triangles (apex, v_i, v_i+1), apex = the point of the light
//                       closest to x (where its solid angle concentrates), and each triangle gets
//                       the degree-2 rule of 3 points at barycentrics (2/3, 1/6, 1/6) taken on
//                       the unit vectors (directions 4a + b + c, ...), weights Omega_i / 3; each
//                       weight is multiplied by the directional weight the light's share is
//                       integrated against: HG p(dot(wi, d)) in the medium, max(cos, 0) about
//                       the normal on a surface. 3n points for an n-gon; no vector form factor,
//                       so nothing ill-conditioned near the light's plane. Where T varies much
//                       over the light (sigma_t x its diameter > FAN_FINE_MIN: a large light in
//                       dense fog), each triangle is cut into 4 at its arcs' midpoints (12n
//                       points; ~13x smaller error): LTSD_FAN_FINE, the bit mask of those lights.
// World space throughout. x: the shading point; dir: the camera ray direction d (medium) or the
// surface normal (surface); weighting 0 = phase(g), 1 = cosine.

#include "medium.glsl"
#include "phase.glsl"
#include "ltsd.glsl"

#ifndef LTSD_LIGHT_T
#define LTSD_LIGHT_T 2  // 0 centroid (paper), 1 mean direction, 2 fan rule
#endif
#ifndef LTSD_FAN_FINE
#define LTSD_FAN_FINE 0 // bit l: light l's fan rule cuts each triangle into 4
#endif

const int LT_CENTROID = 0;
const int LT_MEAN_DIRECTION = 1;
const int LT_FAN_RULE = 2;
const int WEIGHT_PHASE = 0;
const int WEIGHT_COSINE = 1;

// Length inside the medium of the segment from x (world) along the unit direction u (world) to
// light l's plane, `len` away. The medium is unbounded, or the box (medium_length).
// x_inside: x is a node of a camera ray's medium interval, so inside the box: the segment can
// only leave it (min(len, exit distance), medium_length's result without the entry test).
float length_toward_plane(vec3 x, vec3 u, float len, bool x_inside) {
    if (!medium_bounded()) return len;
    if (!x_inside) return medium_length(x, x + len * u);
    vec3 bound = mix(u_box_min.xyz, u_box_max.xyz, greaterThan(u, vec3(0.0)));
    vec3 t = vec3(u.x != 0.0 ? (bound.x - x.x) / u.x : 1e30, u.y != 0.0 ? (bound.y - x.y) / u.y : 1e30,
                  u.z != 0.0 ? (bound.z - x.z) / u.z : 1e30);
    return clamp(min(t.x, min(t.y, t.z)), 0.0, len);
}

// Directional weight of the fan rule for direction u / lu: HG p(dot(wi, d)) without its constant
// factor (1 - g^2) / 4pi, which cancels in the ratio, or max(cos, 0) about the normal.
float fan_weight(vec3 u, float lu, vec3 dir, float g, int weighting) {
    float c = dot(u, dir) / lu;
    if (weighting != WEIGHT_PHASE) return max(c, 0.0);
    float ag = abs(g);  // 1 + g^2 - 2 g mu without cancellation at the peak, as hg()
    float q = (1.0 - ag) * (1.0 - ag) + 2.0 * ag * (1.0 - (g < 0.0 ? -c : c));
    return 1.0 / (q * sqrt(q));
}

// The 3-point rule on the spherical triangle with unit corners a, b, c (ia, ib, ic: each corner's
// dot(n, e) / h, so that the distance to the light's plane along u = 4a + b + c is
// |u| / (4 ia + ib + ic)) and solid angle om, added to num and den.
void fan_triangle(vec3 a, vec3 b, vec3 c, float ia, float ib, float ic, float om, vec3 x, mat3 F, vec3 dir,
                  float g, int weighting, bool x_inside, inout vec3 num, inout float den) {
    vec3 U[3] = vec3[3](4.0 * a + b + c, a + 4.0 * b + c, a + b + 4.0 * c);
    float inv_cos[3] = float[3](4.0 * ia + ib + ic, ia + 4.0 * ib + ic, ia + ib + 4.0 * ic);
    for (int k = 0; k < 3; ++k) {
        float lu = length(U[k]);
        float w = om * fan_weight(U[k], lu, dir, g, weighting);
        float len = length_toward_plane(x, F * (U[k] / lu), lu / inv_cos[k], x_inside);
        num += w * extinction(len);
        den += w;
    }
}

// The fan rule from the fan triangles (m, P[k], P[k+1]) of light l seen from x (world point): P,
// lP, m, lm, Om as split_measures has them, in a frame whose axes (world space) are the columns of
// F; dir in that frame.
vec3 fan_rule_T(int l, vec3 x, vec3 P[POLY_MAX], float lP[POLY_MAX], int n, vec3 m, float lm,
                float Om[POLY_MAX], mat3 F, vec3 dir, float g, int weighting, bool x_inside) {
    if (lm == 0.0) return transmittance(x, u_light_centroid[l].xyz);
    bool fine = ((LTSD_FAN_FINE >> l) & 1) != 0;
    vec3 M = m / lm;
    float im = 1.0 / lm;
    vec3 num = vec3(0.0);
    float den = 0.0;
    for (int i = 0; i < POLY_MAX; ++i) {
        if (i >= n) break;
        int j = (i + 1 == n) ? 0 : i + 1;
        vec3 A = P[i] / lP[i], B = P[j] / lP[j];
        float ia = 1.0 / lP[i], ib = 1.0 / lP[j];
        if (!fine) {
            fan_triangle(M, A, B, im, ia, ib, Om[i], x, F, dir, g, weighting, x_inside, num, den);
            continue;
        }
        if (Om[i] <= 0.0) continue;
        // 4 sub-triangles at the arcs' midpoints (corner coefficients: the sums, normalised)
        vec3 ab = A + B, bm = B + M, ma = M + A;
        float lab = length(ab), lbm = length(bm), lma = length(ma);
        vec3 AB = ab / lab, BM = bm / lbm, MA = ma / lma;
        float iab = (ia + ib) / lab, ibm = (ib + im) / lbm, ima = (im + ia) / lma;
        fan_triangle(M, MA, BM, im, ima, ibm, abs(triangle_solid_angle(M, MA, BM, 1.0, 1.0, 1.0)), x, F, dir, g, weighting, x_inside, num, den);
        fan_triangle(MA, A, AB, ima, ia, iab, abs(triangle_solid_angle(MA, A, AB, 1.0, 1.0, 1.0)), x, F, dir, g, weighting, x_inside, num, den);
        fan_triangle(BM, AB, B, ibm, iab, ib, abs(triangle_solid_angle(BM, AB, B, 1.0, 1.0, 1.0)), x, F, dir, g, weighting, x_inside, num, den);
        fan_triangle(MA, AB, BM, ima, iab, ibm, abs(triangle_solid_angle(MA, AB, BM, 1.0, 1.0, 1.0)), x, F, dir, g, weighting, x_inside, num, den);
    }
    return den > 0.0 ? num / den : transmittance(x, u_light_centroid[l].xyz);
}

// The fan rule for light l seen from the world point x (the surface term's entry point).
vec3 light_transmittance_fan(int l, vec3 x, vec3 dir, float g, int weighting) {
    vec3 P[POLY_MAX];
    int n = light_polygon(l, x, P);
    float lP[POLY_MAX];
    for (int i = 0; i < POLY_MAX; ++i) lP[i] = length(P[i]);
    vec3 nl = u_light_normal[l].xyz;
    float h = u_light_normal[l].w - dot(nl, x);  // signed distance to the plane along nl
    vec3 m = polygon_closest_point(P, n, nl, h);
    float lm = length(m);
    float Om[POLY_MAX];  // the fan triangles, as split_measures computes them
    for (int i = 0; i < POLY_MAX; ++i) {
        int j = (i + 1 == n) ? 0 : i + 1;
        Om[i] = i < n ? max((h > 0.0 ? 1.0 : -1.0) * triangle_solid_angle(m, P[i], P[j], lm, lP[i], lP[j]), 0.0) : 0.0;
    }
    return fan_rule_T(l, x, P, lP, n, m, lm, Om, mat3(1.0), dir, g, weighting, false);
}

// The mean-direction rule; P = light l relative to x in the frame F (columns = axes in world
// space), as the caller already has it.
vec3 light_transmittance_mean(int l, vec3 x, vec3 P[POLY_MAX], int n, mat3 F) {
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

// T(A) of light l seen from x by the selected rule (LTSD_LIGHT_T). P, n, F: the light relative to
// x in frame F (for the mean direction); dir, g, weighting: the fan rule's directional weight.
vec3 light_transmittance_T(int l, vec3 x, vec3 P[POLY_MAX], int n, mat3 F, vec3 dir, float g, int weighting) {
#if LTSD_LIGHT_T == 2
    return light_transmittance_fan(l, x, dir, g, weighting);
#elif LTSD_LIGHT_T == 1
    return light_transmittance_mean(l, x, P, n, F);
#else
    return transmittance(x, u_light_centroid[l].xyz);
#endif
}
