// ltsd_main.frag — the fullscreen pass: renderPixel of Algorithm 1 for every pixel.
// Camera ray (pinhole) -> ray_cast -> air-light (N-point trapezoid of the LTSD in-scatter)
// + camera-side transmittance x (surface shading by LTC, or a light's own Le if the ray hits
// its emitting face). Output: linear RGB radiance (float32 target) and, for the reduced-
// resolution air-light (airlight_upsample.frag), a guide: (end of the ray's medium interval,
// hit kind, hit id). u_pixel_scale s > 1 draws pixel block centres of an s x s coarser grid.
// AIRLIGHT_REFINE (the full-resolution surface pass of a reduced-resolution air-light): where a
// pixel's guide differs from any of its 2 x 2 coarse neighbours' (another surface or light, or a
// depth step), the air-light is computed here at full resolution, added, and flagged (guide w = 2).
// Alpha is 1, or 0 where the loop budget ran out (loop_budget_held): the renderer refuses such
// an image (ltsd.gpu.renderer.LoopBudgetError).

#include "camera.glsl"
#include "airlight.glsl"
#include "surface.glsl"

uniform int u_N;       // quadrature intervals (N + 1 evaluations)
uniform float u_g;     // HG anisotropy (clamped to the table's range by the lookup)
uniform int u_mode;    // 0 full, 1 air-light only, 2 surface only, 3 neither (AIRLIGHT_REFINE only)
uniform float u_pixel_scale;  // 1, or the air-light pass's scale s (render.airlight_scale)
#ifdef AIRLIGHT_REFINE
uniform sampler2D u_air_guide;  // the coarse pass's guide
uniform float u_scale;          // its scale s

bool coarse_guide_agrees(vec2 frag_xy, vec3 G) {
    ivec2 size = textureSize(u_air_guide, 0);
    ivec2 i0 = ivec2(floor(frag_xy / u_scale - 0.5));
    bool same = true;
    for (int k = 0; k < 4; ++k) {
        vec4 g = texelFetch(u_air_guide, clamp(i0 + ivec2(k & 1, k >> 1), ivec2(0), size - 1), 0);
        same = same && g.y == G.y && g.z == G.z && abs(g.x - G.x) <= 0.1 * max(G.x, 1e-6);
    }
    return same;
}
#endif

layout(location = 0) out vec4 frag_color;
layout(location = 1) out vec4 frag_guide;

// Did this invocation's loops run to their ends? Mesa's llvmpipe gives an invocation 65,535 loop
// iterations in all (LP_MAX_TGSI_LOOP_ITERATIONS, shared by every loop) and then ends each loop
// after one more trip, silently: a loop of `trips` >= 2 trips (a uniform: not unrolled) then runs
// one. Called last. A GPU has no such budget: always true there.
bool loop_budget_held(int trips) {
    int ran = 0;
    for (int i = 0; i < trips; ++i) ran++;
    return ran == trips;
}

void main() {
    vec3 o, d;
    camera_ray(gl_FragCoord.xy * u_pixel_scale, o, d);
    Hit h = ray_cast(o, d, 0.0, 1e30);
    float t_end = h.kind == 0 ? u_box_max.w : h.t;
    vec2 iv = medium_interval(o, d, t_end);
    vec3 L = vec3(0.0);
    float refined = 1.0;
#ifdef AIRLIGHT_REFINE
    if (!coarse_guide_agrees(gl_FragCoord.xy, vec3(iv.y, float(h.kind), float(h.id)))) {
        L += airlight(o, d, iv, u_N, u_g);
        refined = 2.0;
    }
#endif
    if (u_mode <= 1) L += airlight(o, d, iv, u_N, u_g);
    if ((u_mode == 0 || u_mode == 2) && h.kind != 0) {
        vec3 x = o + h.t * d;
        vec3 Ls = vec3(0.0);
        if (h.kind == 1) Ls = surface_radiance(x, h.n, -d, h.id);
        else if (light_reaches(h.id, o)) Ls = u_light_radiance[h.id].rgb;  // emitting face seen
        L += transmittance_ray(iv, h.t) * Ls;
    }
    frag_color = vec4(L, loop_budget_held(u_N + 1) ? 1.0 : 0.0);
    frag_guide = vec4(iv.y, float(h.kind), float(h.id), refined);
}
