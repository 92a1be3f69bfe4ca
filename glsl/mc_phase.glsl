// mc_phase.glsl — direction sampling at a medium point for the Monte Carlo reference (the third
// MIS technique of SPEC §6): Henyey-Greenstein itself, or the fitted LTSD's lobes — the
// supplement's cosine and inverse-cosine samplers pushed through M = diag(alpha, alpha, 1).
//
// Frame: local, z = wo (toward the camera); the scattering cosine is mu = -wi.z (SPEC §2), so
// for g >= 0 the peak hemisphere is z < 0. F = local_frame(wo) maps local to world (F * w).

#include "ltsd_table.glsl"

const int DIR_NONE = 0;
const int DIR_HG = 1;
const int DIR_LTSD = 2;

// Share of HG's energy in the forward hemisphere (mu > 0) for |g| = ag:
// (1 + g)/(2g) - (1 - g^2)/(2 g sqrt(1 + g^2)).
float hg_forward_share(float ag) {
    if (ag < 1e-3) return 0.5 + 0.375 * ag;  // series: 1/2 + 3g/8 + O(g^3)
    return (1.0 + ag) / (2.0 * ag) - (1.0 - ag * ag) / (2.0 * ag * sqrt(1.0 + ag * ag));
}

// HG sample in the local frame (z = wo): mu = cos(-wi, wo) by CDF inversion, wi.z = -mu.
vec3 sample_hg_local(float g, vec2 u) {
    float mu;
    if (abs(g) < 1e-3) mu = 1.0 - 2.0 * u.y;
    else {
        float sq = (1.0 - g * g) / (1.0 - g + 2.0 * g * u.y);
        mu = clamp((1.0 + g * g - sq * sq) / (2.0 * g), -1.0, 1.0);
    }
    return spherical_dir(2.0 * PI * u.x, -mu);
}

// Density of the inverse-cosine lobe pushed through diag(alpha, alpha, 1), w in z >= 0.
float inverse_cosine_lobe(vec3 w, float alpha) {
    if (w.z < 0.0) return 0.0;
    vec3 u = vec3(w.xy / alpha, w.z);
    float l = length(u);
    return (1.0 - w.z / l) / (PI * alpha * alpha * l * l * l);
}

vec3 push_through(vec3 w, float alpha) { return normalize(vec3(alpha * w.xy, w.z)); }

// The LTSD mixture: peak lobe (cosine through M_peak) in the peak hemisphere with the HG share
// of that hemisphere, tail lobe (inverse cosine through M_tail) in the other. Rows as fetched
// by ltsd_fetch: (alpha, a, b) for the upper and the mirrored lower hemisphere.
float ltsd_lobe_alpha(float a) { return clamp(a, 1e-3, 1e3); }

vec3 sample_ltsd_local(float g, vec3 upper, vec3 lower, vec3 u) {
    bool peak_low = g >= 0.0;
    float share = hg_forward_share(abs(g));
    float a_peak = ltsd_lobe_alpha(peak_low ? lower.x : upper.x);
    float a_tail = ltsd_lobe_alpha(peak_low ? upper.x : lower.x);
    vec3 w;
    bool in_peak = u.z < share;
    if (in_peak) w = push_through(sample_cosine(u.xy), a_peak);
    else w = push_through(sample_inverse_cosine(u.xy), a_tail);
    // w is in z >= 0; the peak lives in z < 0 when g >= 0, the tail then in z > 0
    bool lower_half = in_peak == peak_low;
    return lower_half ? vec3(w.xy, -w.z) : w;
}

float pdf_ltsd_local(float g, vec3 upper, vec3 lower, vec3 w) {
    bool peak_low = g >= 0.0;
    float share = hg_forward_share(abs(g));
    float a_peak = ltsd_lobe_alpha(peak_low ? lower.x : upper.x);
    float a_tail = ltsd_lobe_alpha(peak_low ? upper.x : lower.x);
    bool is_low = w.z < 0.0;
    vec3 wu = vec3(w.xy, abs(w.z));
    if (is_low == peak_low) return share * ltc_eval(wu, a_peak);
    return (1.0 - share) * inverse_cosine_lobe(wu, a_tail);
}

vec3 sample_direction(int sampler, float g, mat3 F, vec3 upper, vec3 lower, vec3 u) {
    vec3 w = sampler == DIR_HG ? sample_hg_local(g, u.xy) : sample_ltsd_local(g, upper, lower, u);
    return F * w;
}

float pdf_direction(int sampler, float g, mat3 F, vec3 upper, vec3 lower, vec3 w_world) {
    vec3 w = to_local(w_world, F);
    if (sampler == DIR_HG) return hg(-w.z, g);
    return pdf_ltsd_local(g, upper, lower, w);
}
