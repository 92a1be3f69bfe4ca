// ltsd_main.frag — the fullscreen pass: renderPixel of Algorithm 1 for every pixel.
// Camera ray (pinhole) -> ray_cast -> air-light (N-point trapezoid of the LTSD in-scatter)
// + camera-side transmittance x (surface shading by LTC, or a light's own Le if the ray hits
// its emitting face). Output: linear RGB radiance (float32 target).

#include "camera.glsl"
#include "airlight.glsl"
#include "surface.glsl"

uniform int u_N;       // quadrature intervals (N + 1 evaluations)
uniform float u_g;     // HG anisotropy (clamped to the table's range by the lookup)
uniform int u_mode;    // 0 full, 1 air-light only, 2 surface only

out vec4 frag_color;

void main() {
    vec3 o, d;
    camera_ray(gl_FragCoord.xy, o, d);
    Hit h = ray_cast(o, d, 0.0, 1e30);
    float t_end = h.kind == 0 ? u_box_max.w : h.t;
    vec2 iv = medium_interval(o, d, t_end);
    vec3 L = vec3(0.0);
    if (u_mode != 2) L += airlight(o, d, iv, u_N, u_g);
    if (u_mode != 1 && h.kind != 0) {
        vec3 x = o + h.t * d;
        vec3 Ls = vec3(0.0);
        if (h.kind == 1) Ls = surface_radiance(x, h.n, -d, h.id);
        else if (light_reaches(h.id, o)) Ls = u_light_radiance[h.id].rgb;  // emitting face seen
        L += transmittance_ray(iv, h.t) * Ls;
    }
    frag_color = vec4(L, 1.0);
}
