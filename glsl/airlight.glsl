// airlight.glsl — single-scattered air-light along a camera ray, Algorithm 1 (airLight and
// analyticInScatter) of the paper's supplement, unshadowed:
//   A = sigma_s * quadrature_N [ T(0,t) * sum_lights Le T(A) integral_A p(wo, wi) dwi ]
// with the LTSD closed form for the phase integral.
// numpy twin: app/maths/airlight.py (airlight, quadrature_nodes).
//
// Quadrature (LTSD_NODES): 0 = the paper's trapezoid over N equal intervals (N + 1 evaluations);
// else N nodes per light (the integrand is a sum over lights) by node_rules.glsl: 1 = equiangular
// (density ~ 1/distance^2 to the light's centre), 2 = "mis" (uniform + equiangular), 3 = "gauss"
// (Gauss-Legendre in the equiangular angle, on the part of the ray the light shines on).
// Light transmittance T(A) (LTSD_LIGHT_T; light_transmittance.glsl): 0 = to the centroid (the
// paper); 1 = along the light's mean direction; 2 = the fan rule, a phase-weighted 3n-point
// quadrature of the exact transmittance over the light.
//
// Phase integral (LTSD_PEAK): 0 = the shipped one-lobe LTSD table; 1 = the two-lobe peak table
// (a second LTC lobe on the peak hemisphere for |g| >= g_on, ltsd_peak.glsl).
// The switches are compile-time constants (Renderer.ltsd_defines): llvmpipe executes untaken
// branches on uniforms too (SPEC §9).
//
// Frame: world space in, local frame z = wo = -d inside. wo is constant along the ray, so the
// frame and the table lookup (g) are hoisted out of the loop, and a light polygon relative to
// x(t) = o + t d is its polygon relative to o shifted by +t along local z.

#include "ltsd_table.glsl"
#include "ltsd_peak.glsl"
#include "medium.glsl"
#include "light_transmittance.glsl"
#include "node_rules.glsl"
#include "shadows.glsl"

#ifndef LTSD_NODES
#define LTSD_NODES 3    // 0 uniform trapezoid (paper), 1 equiangular, 2 uniform + equiangular (MIS), 3 gauss
#endif
#ifndef LTSD_PEAK
#define LTSD_PEAK 1     // 0 the shipped one-lobe table, 1 the two-lobe peak table (ltsd_peak.glsl)
#endif

// The in-scatter of light l at x(t) = o + t d, T(0,t) T(A) integral_A p (T(A) = 1 unless with_TA):
// P0 = the light relative to o in the frame F, nL its normal there, h0 its plane's signed distance
// from o. With SHADOWS, the integral is over the part of the light that x sees past the k
// occluders that node_occluders (shadows.glsl) stored (k = 0: all of it, k = -1: none); T(A)
// stays the whole light's. The occluders are found by the caller, only where shadows are wanted:
// each call of a GLSL function is inlined, and the gauss rule's share estimates (k = 0) then
// carry none of that code.
vec3 in_scatter_node(int l, int n, vec3 o, vec3 d, vec2 iv, float t, vec3 P0[POLY_MAX], vec3 nL, float h0, mat3 F,
                     vec3 upper, vec3 lower, vec3 upper2, vec3 lower2, float gc, bool with_TA, int k) {
    vec3 x = o + t * d;
    if (!light_reaches(l, x)) return vec3(0.0);
    // the light relative to x(t): shifted by +t along local z (wo = -d)
    vec3 P[POLY_MAX];
    float lP[POLY_MAX];
    for (int k = 0; k < POLY_MAX; ++k) { P[k] = P0[k] + vec3(0.0, 0.0, t); lP[k] = length(P[k]); }
    float h = h0 - t * dot(u_light_normal[l].xyz, d);
    float sgn = h > 0.0 ? 1.0 : -1.0;
    vec3 L = vec3(0.0);
    // a plain block, not ONLY_IF(k >= 0): as a loop it made the unshadowed frame 0.73-0.89x as
    // fast and the shadowed one 0.88x (default), though nodes in an umbra now evaluate it too
    {
        vec3 m = polygon_closest_point(P, n, nL, h);
        float lm = length(m);
        vec2 S, E, E2;
        float Om[POLY_MAX];
        split_measures(P, lP, n, m, lm, sgn, vec2(upper.x, lower.x), vec2(upper2.x, lower2.x), S, E, E2, Om);
#if SHADOWS
        ONLY_IF(k > 0) visible_split_measures(P, n, m, lm, sgn, vec2(upper.x, lower.x), vec2(upper2.x, lower2.x), k, S, E, E2);
#endif
        float f = ltsd_combine(S, E, E2, upper, lower, upper2, lower2);
        vec3 TA = vec3(1.0);
        if (with_TA) {
#if LTSD_LIGHT_T == 2
            // the fan rule shares the fan triangles of the solid angle (same apex m)
            TA = fan_rule_T(l, x, P, lP, n, m, lm, Om, F, vec3(0.0, 0.0, -1.0), gc, WEIGHT_PHASE, true);
#else
            TA = light_transmittance_T(l, x, P, n, F, d, gc, WEIGHT_PHASE);
#endif
        }
        L = f * transmittance_ray(iv, t) * TA;
    }
    return k >= 0 ? L : vec3(0.0);  // k < 0: an occluder hides the whole light
}

// Node s of N of light l on the ray: (t, weight) by the rule LTSD_NODES (the setups of the
// rules that need one: eq, gp); node s of quadrature_nodes in the twin.
vec2 quadrature_node(int s, int N, int l, vec3 o, vec3 d, vec2 iv, vec3 c, float dt, vec4 eq, GaussPieces gp) {
#if LTSD_NODES == 0
    return vec2(iv.x + float(s) * dt, ((s == 0 || s == N) ? 0.5 : 1.0) * dt);  // trapezoid weights (Eq. 15)
#elif LTSD_NODES == 1
    return equiangular_node(eq, s, N);
#elif LTSD_NODES == 2
    return mis_node(o, d, iv, c, u_light_info[l].x, s, N);
#else
    return gauss_pieces_node(gp, s);
#endif
}

// Light l's share of the air-light, Le sum_nodes w T(0,t) T(A) integral_A p; n = its vertex count
// (a compile-time constant at each call of airlight: AIRLIGHT_LIGHTS).
vec3 airlight_light(int l, int n, vec3 o, vec3 d, vec2 iv, int N, mat3 F, vec3 upper, vec3 lower,
                    vec3 upper2, vec3 lower2, float gc) {
    float dt = (iv.y - iv.x) / float(N);
            // per light, hoisted out of the node loop (SPEC §9): the polygon relative to o in the
            // frame, its plane (unit normal, signed distance h(t) = h0 + t nL.z), the node rule's constants
            vec3 P0[POLY_MAX];
            light_polygon(l, o, P0);
            vec3 c = u_light_centroid[l].xyz;
            // the part of the ray that the light shines on (the gauss rule's segment, the shadows' culling)
            vec2 lit = lit_segment(o, d, iv, u_light_normal[l], light_two_sided(l));
            vec4 eq = vec4(0.0);
            GaussPieces gp;  // set by the gauss rule only
    #if LTSD_NODES == 1
            eq = equiangular_setup(o, d, iv, c, u_light_info[l].x);
    #elif LTSD_NODES == 3
            if (lit.y <= lit.x) return vec3(0.0);  // the light shines on none of the ray
            // (the polygon relative to o in world space, before it goes into the frame)
            gp = gauss_setup(o, d, lit, c, u_light_info[l].x, P0, n, u_light_normal[l], light_two_sided(l), N);
    #endif
            for (int k = 0; k < POLY_MAX; ++k) P0[k] = to_local(P0[k], F);
            vec3 nL = to_local(u_light_normal[l].xyz, F);
            float h0 = u_light_normal[l].w - dot(u_light_normal[l].xyz, o);
            int cand[SHADOW_CANDIDATES];
            vec2 span[SHADOW_CANDIDATES];
            int n_occ = 0;
    #if SHADOWS
            // the occluders that can shadow some node: those meeting the hull of the light and the
            // part of the ray it lights (SPEC §10)
            n_occ = lit.y > lit.x ? shadow_candidates(l, o + lit.x * d, o + lit.y * d, -1, cand) : 0;
            // the part of the ray that each can shadow: a node skips the others
            vec2 sp = shadow_spans(l, o, d, lit, cand, n_occ, span);
    #else
            for (int s = 0; s < SHADOW_CANDIDATES; ++s) { cand[s] = -1; span[s] = vec2(0.0); }
    #endif
    #if LTSD_NODES == 3 && SHADOWS && GAUSS_CUTS > 0
            // cut the pieces where the ray leaves the part that the candidates can shadow (the far
            // end of their spans' hull), when that part starts before the lit segment does: a ray
            // out through a window leaves the wall's shadow there, steeply (shafts' air-light at
            // N = 16: 3.38 % -> 0.89 %). Not where the ray enters it: the piece beyond would hold
            // the shadow with the few nodes its unshadowed estimate earns (default: 0.32 % -> 0.33 %).
            if (sp.x <= lit.x && sp.y > lit.x && sp.y < lit.y && gp.pieces < N) cut_piece(gp, sp.y);
    #endif
    #if LTSD_NODES == 3
            if (gp.pieces > 1) {
                // each piece's share of the nodes: its integral by its own one-node rule (the
                // in-scatter without T(A) and without shadows at the piece's midpoint in its variable)
                float wt[GAUSS_PIECES];
                for (int j = 0; j < GAUSS_PIECES; ++j) {
                    wt[j] = 0.0;
                    if (j >= gp.pieces) continue;
                    vec2 tw = gauss_piece_map(gp, j, vec2(0.5, 1.0));
                    vec3 fm = in_scatter_node(l, n, o, d, iv, tw.x, P0, nL, h0, F, upper, lower, upper2, lower2, gc, false, 0);
                    wt[j] = pow(max(tw.y * (fm.r + fm.g + fm.b), 0.0), GAUSS_SHARE_POW);
                }
                gauss_share(gp, wt, N);
            }
    #endif
            vec3 sum = vec3(0.0);
            int count = LTSD_NODES == 0 ? N + 1 : N;
            // With SHADOWS, the nodes s_first..s_last hold every node that some candidate's span
            // holds: they get a loop of their own, with the occluders, and the others one without.
            // A block runs on all the lanes of a SIMD group, masked, wanted or not, and a loop for
            // the most trips that any lane makes (llvmpipe: ltsd.studies.branch_costs; a diverging
            // GPU warp alike): in one loop, every node of every pixel paid for the occluder code.
            int s_first = count, s_last = -1, skip = 0;
    #if SHADOWS
            int near[SHADOW_CANDIDATES];
            for (int s = 0; s <= N; ++s) {
                if (s >= count) break;
                if (candidates_at(quadrature_node(s, N, l, o, d, iv, c, dt, eq, gp).x, cand, span, n_occ, near) > 0) {
                    s_first = min(s_first, s);
                    s_last = s;
                }
            }
            skip = max(s_last - s_first + 1, 0);
    #endif
            for (int j = 0; j <= N; ++j) {
                if (j >= count - skip) break;
                vec2 tw = quadrature_node(j < s_first ? j : j + skip, N, l, o, d, iv, c, dt, eq, gp);
                sum += tw.y * in_scatter_node(l, n, o, d, iv, tw.x, P0, nL, h0, F, upper, lower, upper2, lower2, gc, true, 0);
            }
    #if SHADOWS
            if (skip > 0) {
                for (int s = s_first; s <= s_last; ++s) {
                    vec2 tw = quadrature_node(s, N, l, o, d, iv, c, dt, eq, gp);
                    int k = node_occluders(l, n, o, d, tw.x, F, cand, span, n_occ);
                    sum += tw.y * in_scatter_node(l, n, o, d, iv, tw.x, P0, nL, h0, F, upper, lower, upper2, lower2, gc, true, k);
                }
            }
    #endif
    return u_light_radiance[l].rgb * sum;
}

vec3 airlight(vec3 o, vec3 d, vec2 iv, int N, float g) {
    if (iv.y <= iv.x || N < 1) return vec3(0.0);
    mat3 F = local_frame(-d);
    vec3 upper, lower, upper2 = vec3(1.0, 0.0, 0.0), lower2 = vec3(1.0, 0.0, 0.0);
#if LTSD_PEAK == 1
    ltsd_peak_fetch(g, upper, lower, upper2, lower2);
    vec2 grid = u_ltsd_peak_grid;
#else
    ltsd_fetch(g, upper, lower);
    vec2 grid = u_ltsd_grid;
#endif
    // the fan rule's phase weight uses g as the table lookups do: clamped to the table's range
    float gc = clamp(g, grid.x, grid.y);
    vec3 total = vec3(0.0);
#ifdef AIRLIGHT_LIGHTS
    // one call per light, each with its own vertex count (Renderer.ltsd_defines), so a triangle
    // does not pay for a hexagon's edges
#define AIRLIGHT_LIGHT(l, nv) total += airlight_light(l, nv, o, d, iv, N, F, upper, lower, upper2, lower2, gc);
    AIRLIGHT_LIGHTS
#else
    for (int l = 0; l < MAX_LIGHTS; ++l) {
        if (l >= num_lights()) break;
        total += airlight_light(l, light_vertex_count(l), o, d, iv, N, F, upper, lower, upper2, lower2, gc);
    }
#endif
    return u_sigma_s.rgb * total;
}
