// ltsd_table.glsl — LTSD table lookup and the analytic in-scatter of Algorithm 1
// (analyticInScatter, without the transmittance factor); numpy twins: LTSDTable.params in
// app/maths/tables.py and analytic_in_scatter(P_world, wo, g) in app/maths/ltsd_table.py.
//
// Table texture: width n (a uniform g grid over [u_ltsd_grid.x, u_ltsd_grid.y]), height 2
// (row 0 upper hemisphere z > 0, row 1 mirrored lower), texels (alpha, a, b) of the affine
// form a S + b E(M^-1 A) — paper-form tables store their affine equivalents. Interpolation is
// texel-centre linear, done here from two texelFetch reads at full float precision.
//
// Frame: the polygon is given relative to the medium point in WORLD orientation; wo is the
// unit direction toward the camera. The local frame puts wo on +z (SPEC §2).

#include "ltsd.glsl"

uniform sampler2D u_ltsd_table;
uniform vec2 u_ltsd_grid;  // (g at texel 0, g at texel n-1)

// Row `row` of a table texture whose width samples a uniform g grid over [grid.x, grid.y], at g:
// texel-centre linear interpolation from two texelFetch reads (g clamped to the grid).
vec3 table_row(sampler2D tex, vec2 grid, float g, int row) {
    int n = textureSize(tex, 0).x;
    float u = clamp((g - grid.x) / (grid.y - grid.x), 0.0, 1.0) * float(n - 1);
    int i0 = min(int(floor(u)), n - 2);
    return mix(texelFetch(tex, ivec2(i0, row), 0).xyz, texelFetch(tex, ivec2(i0 + 1, row), 0).xyz, u - float(i0));
}

void ltsd_fetch(float g, out vec3 upper, out vec3 lower) {
    upper = table_row(u_ltsd_table, u_ltsd_grid, g, 0);
    lower = table_row(u_ltsd_table, u_ltsd_grid, g, 1);
}

// integral over the light of p(wo, wi) dwi, by the fitted LTSDs (both hemispheres).
float analytic_in_scatter(vec3 P_world[POLY_MAX], int n, vec3 wo, float g) {
    mat3 F = local_frame(wo);
    vec3 P[POLY_MAX];
    for (int i = 0; i < POLY_MAX; ++i) P[i] = to_local(P_world[i], F);
    vec3 upper, lower;
    ltsd_fetch(g, upper, lower);
    return ltsd_integral(P, n, upper, lower);
}
