// light_transmittance.glsl — T(A), the one transmittance per light that multiplies the analytic
// in-scatter (airlight.glsl) and the LTC surface term (surface.glsl); numpy twin:
// ltsd/airlight.py (light_transmittance and its helpers, same names).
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
//                       so nothing ill-conditioned near the light's plane.
// World space throughout. x: the shading point; dir: the camera ray direction d (medium) or the
// surface normal (surface); weighting 0 = phase(g), 1 = cosine.

#include "medium.glsl"
#include "phase.glsl"

#ifndef LTSD_LIGHT_T
#define LTSD_LIGHT_T 2  // 0 centroid (paper), 1 mean direction, 2 fan rule
#endif

const int LT_CENTROID = 0;
const int LT_MEAN_DIRECTION = 1;
const int LT_FAN_RULE = 2;
const int WEIGHT_PHASE = 0;
const int WEIGHT_COSINE = 1;

// The point of light l's polygon closest to x: the foot of the perpendicular if it falls inside,
// else the closest point of the closest edge.
vec3 light_closest_point(int l, vec3 x) {
    int n = light_vertex_count(l);
    vec3 nl = u_light_normal[l].xyz;
    vec3 foot = x + (u_light_normal[l].w - dot(nl, x)) * nl;
    bool inside = true;
    float best = 1e30;
    vec3 q = foot;
    for (int i = 0; i < LIGHT_VERTS; ++i) {
        if (i >= n) break;
        vec3 a = u_light_v[l * LIGHT_VERTS + i].xyz;
        vec3 b = u_light_v[l * LIGHT_VERTS + ((i + 1 == n) ? 0 : i + 1)].xyz;
        vec3 e = b - a;
        if (dot(cross(e, foot - a), nl) < 0.0) inside = false;
        float u = clamp(dot(foot - a, e) / max(dot(e, e), 1e-30), 0.0, 1.0);
        vec3 p = a + u * e;
        float dist = dot(p - foot, p - foot);
        if (dist < best) { best = dist; q = p; }
    }
    return inside ? foot : q;
}

// Signed solid angle of the triangle (a, b, c) seen from the origin (Van Oosterom-Strackee).
float triangle_solid_angle(vec3 a, vec3 b, vec3 c, float la, float lb, float lc) {
    float num = dot(a, cross(b - a, c - a));
    float den = la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la;
    return 2.0 * atan2_safe(num, den);
}

// Length inside the medium of the segment from x to where the ray x + s u (u toward the light,
// |u| = lu) meets light l's plane; hd = signed distance from x to the plane along the normal.
// Unbounded: hd lu / dot(n, u), no medium_length. A ray that misses the plane (rounding, x on
// it) takes the centroid's distance.
float length_toward_plane(int l, vec3 x, vec3 u, float lu, float hd) {
    float s = hd / dot(u_light_normal[l].xyz, u);
    if (!(s > 0.0) || isinf(s)) return medium_length(x, u_light_centroid[l].xyz);
    return medium_bounded() ? medium_length(x, x + s * u) : s * lu;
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

vec3 light_transmittance_fan(int l, vec3 x, vec3 dir, float g, int weighting) {
    int n = light_vertex_count(l);
    vec3 nl = u_light_normal[l].xyz;
    float hd = u_light_normal[l].w - dot(nl, x);  // signed distance to the plane along nl
    float sgn = hd > 0.0 ? 1.0 : -1.0;            // det[a,b,c] = 2 hd area (as solid_angle)
    vec3 m = light_closest_point(l, x) - x;
    float lm = length(m);
    if (lm == 0.0) return transmittance(x, u_light_centroid[l].xyz);
    vec3 M = m / lm;
    vec3 st = sigma_t();
    bool grey = st.x == st.y && st.x == st.z;  // one exp per point instead of three
    vec3 num = vec3(0.0);
    float den = 0.0;
    vec3 a = u_light_v[l * LIGHT_VERTS].xyz - x;
    float la = length(a);
    vec3 A = a / la;
    vec3 a0 = a, A0 = A;
    float la0 = la;
    for (int i = 0; i < LIGHT_VERTS; ++i) {
        if (i >= n) break;
        vec3 b = a0, B = A0;
        float lb = la0;
        if (i + 1 < n) {
            b = u_light_v[l * LIGHT_VERTS + i + 1].xyz - x;
            lb = length(b);
            B = b / lb;
        }
        float om = sgn * triangle_solid_angle(m, a, b, lm, la, lb);
        vec3 U[3] = vec3[3](4.0 * M + A + B, M + 4.0 * A + B, M + A + 4.0 * B);
        for (int k = 0; k < 3; ++k) {
            float lu = length(U[k]);
            float w = om * fan_weight(U[k], lu, dir, g, weighting);
            float len = length_toward_plane(l, x, U[k], lu, hd);
            num += w * (grey ? vec3(exp(-st.x * len)) : exp(-st * len));
            den += w;
        }
        a = b; A = B; la = lb;
    }
    return den > 0.0 ? num / den : transmittance(x, u_light_centroid[l].xyz);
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
