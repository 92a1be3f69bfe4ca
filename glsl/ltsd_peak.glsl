// ltsd_peak.glsl — the two-lobe peak table (issue 10, item 3): the LTSD closed form with a second
// LTC lobe on the hemisphere holding the HG forward peak; numpy twin: app/maths/ltsd_peak.py
// (PeakTable.params, ltsd_integral_peak_local).
//
// Per hemisphere: integral_{A_h} p ~ a_h S(A_h) + b_h E(M_h^-1 A_h) + c_h E(N_h^-1 A_h), with
// M_h = diag(alpha_h, alpha_h, 1), N_h = diag(beta_h, beta_h, 1); c_h = 0 on the tail side and
// for |g| < g_on (the table then holds the shipped one-lobe rows). Texture u_ltsd_peak: width n
// (the g grid over [u_ltsd_peak_grid.x, .y]), height 4: rows 0-1 (alpha, a, b) upper/lower,
// rows 2-3 (beta, c, 0) upper/lower; texel-centre linear interpolation from texelFetch reads.
// The second lobes' form factors are walked with the first (split_measures); in the LTSD pass
// the compile-time LTSD_LOBE2 (Renderer.ltsd_defines) keeps only the hemisphere whose c_h is
// non-zero at the frame's g (none below g_on).

#include "ltsd_table.glsl"

uniform sampler2D u_ltsd_peak;
uniform vec2 u_ltsd_peak_grid;

void ltsd_peak_fetch(float g, out vec3 upper, out vec3 lower, out vec3 upper2, out vec3 lower2) {
    upper = table_row(u_ltsd_peak, u_ltsd_peak_grid, g, 0);
    lower = table_row(u_ltsd_peak, u_ltsd_peak_grid, g, 1);
    upper2 = table_row(u_ltsd_peak, u_ltsd_peak_grid, g, 2);
    lower2 = table_row(u_ltsd_peak, u_ltsd_peak_grid, g, 3);
}

// As ltsd_integral (affine rows), plus the second lobes (beta, c) of upper2 / lower2.
float ltsd_integral_peak(vec3 P[POLY_MAX], int n, vec3 upper, vec3 lower, vec3 upper2, vec3 lower2) {
    vec2 S, E, E2;
    split_measures(P, n, vec2(upper.x, lower.x), vec2(upper2.x, lower2.x), S, E, E2);
    return ltsd_combine(S, E, E2, upper, lower, upper2, lower2);
}

// analytic_in_scatter (ltsd_table.glsl) with the two-lobe peak table; numpy twin:
// analytic_in_scatter(P_world, wo, g, peak="two") in app/maths/ltsd_table.py. World-oriented polygon, wo -> +z.
float analytic_in_scatter_peak(vec3 P_world[POLY_MAX], int n, vec3 wo, float g) {
    mat3 F = local_frame(wo);
    vec3 P[POLY_MAX];
    for (int i = 0; i < POLY_MAX; ++i) P[i] = to_local(P_world[i], F);
    vec3 upper, lower, upper2, lower2;
    ltsd_peak_fetch(g, upper, lower, upper2, lower2);
    return ltsd_integral_peak(P, n, upper, lower, upper2, lower2);
}
