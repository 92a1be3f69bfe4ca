// medium.glsl — the homogeneous medium: its extent along a ray and transmittances.
// numpy twin: app/maths/raycast.py (medium_interval, medium_length, transmittance, transmittance_ray).
// World space. sigma_t = sigma_s + sigma_a (RGB, 1/units). The medium fills the scene or the
// axis-aligned box u_box_min..u_box_max (u_box_min.w = 1). An unbounded medium reaches
// u_box_max.w (max_distance) along camera rays: air-light and camera-side attenuation stop
// there (a ray grazing a floor would otherwise integrate over a near-infinite extent).

#include "scene.glsl"

vec3 sigma_t() { return u_sigma_s.rgb + u_sigma_a.rgb; }
// MEDIUM_BOUNDED / MEDIUM_GREY: compile-time facts of the scene in the LTSD pass
// (Renderer.ltsd_defines; llvmpipe executes untaken branches on uniforms too, SPEC §9).
#ifdef MEDIUM_BOUNDED
bool medium_bounded() { return MEDIUM_BOUNDED == 1; }
#else
bool medium_bounded() { return u_box_min.w > 0.5; }
#endif
// exp(-sigma_t L) with one exp when sigma_t is grey
vec3 extinction(float L) {
#ifdef MEDIUM_GREY
#if MEDIUM_GREY == 1
    return vec3(exp(-sigma_t().x * L));
#else
    return exp(-sigma_t() * L);
#endif
#else
    return exp(-sigma_t() * L);
#endif
}

// The part [t0, t1] of the segment o + t d, t in [0, t_end], inside the medium (t1 <= t0: none).
vec2 medium_interval(vec3 o, vec3 d, float t_end) {
    if (!medium_bounded()) return vec2(0.0, min(t_end, u_box_max.w));  // fog reaches max_distance
    vec3 inv = 1.0 / d;  // IEEE: +-inf for zero components, handled by min/max below
    vec3 ta = (u_box_min.xyz - o) * inv, tb = (u_box_max.xyz - o) * inv;
    vec3 lo = min(ta, tb), hi = max(ta, tb);
    // a ray parallel to a slab: inside it for all t, or never
    for (int i = 0; i < 3; ++i) {
        if (d[i] == 0.0) {
            bool in_slab = o[i] >= u_box_min[i] && o[i] <= u_box_max[i];
            lo[i] = in_slab ? -1e30 : 1e30;
            hi[i] = in_slab ? 1e30 : -1e30;
        }
    }
    float t0 = max(max(lo.x, lo.y), max(lo.z, 0.0));
    float t1 = min(min(hi.x, hi.y), min(hi.z, t_end));
    return vec2(t0, t1);
}

// Length of the straight segment a -> b inside the medium.
float medium_length(vec3 a, vec3 b) {
    float L = length(b - a);
    if (L == 0.0) return 0.0;
    if (!medium_bounded()) return L;
    vec2 iv = medium_interval(a, (b - a) / L, L);
    return max(iv.y - iv.x, 0.0);
}

vec3 transmittance(vec3 a, vec3 b) { return extinction(medium_length(a, b)); }

// Camera-side transmittance to o + t d, given the ray's medium interval.
vec3 transmittance_ray(vec2 iv, float t) { return extinction(max(min(t, iv.y) - iv.x, 0.0)); }
