// mc_main.frag — the Monte Carlo reference (SPEC §6): the same single-scattering quantity as
// ltsd_main.frag, estimated per pixel with u_spp samples, additively accumulated (blending
// ONE, ONE) into an RGBA32F target as (sum of radiance, sample count). Same camera, ray
// casting, scene block and medium functions as the LTSD pass.
//
// Air-light, per light, in the (t, wi) measure (t along the camera ray, wi a solid angle at
// x(t)), up to three techniques combined by the balance heuristic:
//   1 equiangular: y ~ area on the light, t ~ equiangular toward y (Kulla & Fajardo 2012);
//   2 transmittance: t ~ truncated exponential (mean sigma_t), y ~ light (area or solid angle);
//   4 direction: t as in 2, wi ~ HG or the LTSD lobes (mc_phase.glsl), ray to the light.
// Integrand sigma_s T(0,t) p(mu) Le T(x, y) [V(x, y)], mu = dot(wi, d) (SPEC §2), with exact
// T(x, y) or, with u_centroid_T, Algorithm 1's T(A) = T(x, centroid).
// Surfaces: light sampling (area or solid angle) + BRDF sampling (brdf.glsl), balance heuristic.

#include "camera.glsl"
#include "medium.glsl"
#include "mc_phase.glsl"
#include "brdf.glsl"
#include "mc_rng.glsl"
#include "mc_light.glsl"

uniform int u_seed;            // per pass; distinct seeds give independent streams
uniform int u_spp;             // samples per pixel in this pass
uniform int u_mode;            // 0 full, 1 air-light only, 2 surface only
uniform float u_g;             // HG anisotropy
uniform int u_shadows;         // 1: shadow rays (V), 0: unshadowed (what LTSD approximates)
uniform int u_centroid_T;      // 1: T(A) = T(x, light centroid) instead of the exact T(x, y)
uniform int u_light_strategy;  // LIGHT_AREA or LIGHT_SOLID_ANGLE
uniform int u_techniques;      // air-light technique bits: 1 equiangular, 2 transmittance, 4 direction
uniform int u_dir_sampler;     // DIR_HG or DIR_LTSD for technique 4
uniform int u_surf_techniques; // surface technique bits: 1 light sampling, 2 BRDF sampling
uniform int u_jitter;          // 1: pixel-area (box filter) averaging, 0: pixel centres
uniform int u_diffuse_only;    // 1: surfaces are albedo/pi only (for cross-checks with other renderers)

out vec4 frag_color;

const float RAY_EPS = 1e-4;

bool mc_visible(vec3 x, vec3 y) {
    if (u_shadows == 0) return true;
    vec3 r = y - x;
    float L = length(r);
    Hit h = ray_cast(x, r / L, RAY_EPS, L - RAY_EPS);
    return h.kind == 0;
}

vec3 light_transmittance(int l, vec3 x, vec3 y) {
    return transmittance(x, u_centroid_T != 0 ? u_light_centroid[l].xyz : y);
}

// ---------------------------------------------------------------- distance sampling
// Truncated exponential on [iv.x, iv.y] with coefficient sig (uniform when sig L is tiny).
float sample_exponential(vec2 iv, float sig, float u) {
    float L = iv.y - iv.x;
    if (sig * L < 1e-4) return iv.x + u * L;
    float t = iv.x - log(1.0 - u * (1.0 - exp(-sig * L))) / sig;
    return clamp(t, iv.x, iv.y);
}

float pdf_exponential(vec2 iv, float sig, float t) {
    float L = iv.y - iv.x;
    if (sig * L < 1e-4) return 1.0 / L;
    return sig * exp(-sig * (t - iv.x)) / (1.0 - exp(-sig * L));
}

// Equiangular toward y: t = Delta + D tan(theta), theta uniform in [theta_a, theta_b].
void equiangular_setup(vec3 o, vec3 d, vec2 iv, vec3 y, out float delta, out float D, out float ta, out float tb) {
    delta = dot(y - o, d);
    D = max(length(y - o - delta * d), 1e-6);
    ta = atan(iv.x - delta, D);
    tb = atan(iv.y - delta, D);
}

float sample_equiangular(vec3 o, vec3 d, vec2 iv, vec3 y, float u) {
    float delta, D, ta, tb;
    equiangular_setup(o, d, iv, y, delta, D, ta, tb);
    return clamp(delta + D * tan(mix(ta, tb, u)), iv.x, iv.y);
}

float pdf_equiangular(vec3 o, vec3 d, vec2 iv, vec3 y, float t) {
    float delta, D, ta, tb;
    equiangular_setup(o, d, iv, y, delta, D, ta, tb);
    if (tb <= ta) return 0.0;
    float q = t - delta;
    return D / ((tb - ta) * (D * D + q * q));
}

// ---------------------------------------------------------------- air-light
struct AirCtx {
    vec3 o, d;
    vec2 iv;
    float sig;
    mat3 F;
    vec3 upper, lower;
    bool eq, ex, dir;
};

// sigma_s T(0,t) p Le T(x,y) V for the light point y seen from x(t) (without Le).
vec3 air_integrand(AirCtx c, int l, float t, vec3 x, vec3 y) {
    if (!light_reaches(l, x)) return vec3(0.0);
    vec3 wi = normalize(y - x);
    if (!mc_visible(x, y)) return vec3(0.0);
    return u_sigma_s.rgb * transmittance_ray(c.iv, t) * hg(dot(wi, c.d), u_g) * light_transmittance(l, x, y);
}

// Sum over the enabled techniques of their densities in the (t, wi) measure.
float air_pdf_sum(AirCtx c, int l, float t, vec3 x, vec3 y) {
    float p = 0.0;
    if (c.eq) p += pdf_light_area(l, x, y) * pdf_equiangular(c.o, c.d, c.iv, y, t);
    float pe = pdf_exponential(c.iv, c.sig, t);
    if (c.ex) p += pe * pdf_light(l, x, y, u_light_strategy);
    if (c.dir) p += pe * pdf_direction(u_dir_sampler, u_g, c.F, c.upper, c.lower, normalize(y - x));
    return p;
}

vec3 airlight_mc(vec3 o, vec3 d, vec2 iv) {
    if (iv.y <= iv.x) return vec3(0.0);
    AirCtx c;
    c.o = o; c.d = d; c.iv = iv;
    c.sig = dot(sigma_t(), vec3(1.0 / 3.0));
    c.F = local_frame(-d);
    ltsd_fetch(u_g, c.upper, c.lower);
    c.eq = (u_techniques & 1) != 0;
    c.ex = (u_techniques & 2) != 0;
    c.dir = (u_techniques & 4) != 0 && u_dir_sampler != DIR_NONE;
    vec3 total = vec3(0.0);
    for (int l = 0; l < MAX_LIGHTS; ++l) {
        if (l >= num_lights()) break;
        vec3 sum = vec3(0.0);
        if (c.eq) {
            vec3 y = sample_light_area(l, rand2());
            float t = sample_equiangular(o, d, iv, y, rand1());
            vec3 x = o + t * d;
            float p = air_pdf_sum(c, l, t, x, y);
            if (p > 0.0) sum += air_integrand(c, l, t, x, y) / p;
        }
        if (c.ex || c.dir) {
            float t = sample_exponential(iv, c.sig, rand1());
            vec3 x = o + t * d;
            if (c.ex) {
                bool ok;
                vec3 y = sample_light(l, x, u_light_strategy, rand2(), ok);
                float p = ok ? air_pdf_sum(c, l, t, x, y) : 0.0;
                if (p > 0.0) sum += air_integrand(c, l, t, x, y) / p;
            }
            if (c.dir) {
                vec3 w = sample_direction(u_dir_sampler, u_g, c.F, c.upper, c.lower, vec3(rand2(), rand1()));
                float s;
                if (hit_light(l, x, w, s) && s > RAY_EPS) {
                    vec3 y = x + s * w;
                    float p = air_pdf_sum(c, l, t, x, y);
                    if (p > 0.0) sum += air_integrand(c, l, t, x, y) / p;
                }
            }
        }
        total += u_light_radiance[l].rgb * sum;
    }
    return total;
}

// ---------------------------------------------------------------- surfaces
vec3 surface_mc(vec3 x, vec3 N, vec3 V, int obj) {
    vec4 m0 = u_mat[obj * 2], m1 = u_mat[obj * 2 + 1];
    vec3 albedo = m0.rgb, f0 = m1.rgb;
    float rough = m0.a;
    bool diffuse = u_diffuse_only != 0;
    if (diffuse) f0 = vec3(0.0);  // BRDF sampling then picks the cosine lobe 90% of the time
    mat3 Fs = local_frame(N);
    vec3 v = to_local(V, Fs);
    bool use_l = (u_surf_techniques & 1) != 0, use_b = (u_surf_techniques & 2) != 0;
    vec3 total = vec3(0.0);
    for (int l = 0; l < MAX_LIGHTS; ++l) {
        if (l >= num_lights()) break;
        if (!light_reaches(l, x)) continue;
        vec3 sum = vec3(0.0);
        if (use_l) {
            bool ok;
            vec3 y = sample_light(l, x, u_light_strategy, rand2(), ok);
            if (ok) {
                vec3 wl = to_local(normalize(y - x), Fs);
                float p = pdf_light(l, x, y, u_light_strategy) + (use_b ? pdf_brdf(v, wl, albedo, rough, f0) : 0.0);
                vec3 f = diffuse ? albedo * (max(wl.z, 0.0) / PI) : brdf_cos(v, wl, albedo, rough, f0);
                if (p > 0.0 && f != vec3(0.0) && mc_visible(x, y)) sum += f * light_transmittance(l, x, y) / p;
            }
        }
        if (use_b) {
            vec3 wl = sample_brdf(v, albedo, rough, f0, vec3(rand2(), rand1()));
            vec3 w = Fs * wl;
            float s;
            if (wl.z > 0.0 && hit_light(l, x, w, s) && s > RAY_EPS) {
                vec3 y = x + s * w;
                float p = pdf_brdf(v, wl, albedo, rough, f0) + (use_l ? pdf_light(l, x, y, u_light_strategy) : 0.0);
                vec3 f = diffuse ? albedo * (max(wl.z, 0.0) / PI) : brdf_cos(v, wl, albedo, rough, f0);
                if (p > 0.0 && f != vec3(0.0) && mc_visible(x, y)) sum += f * light_transmittance(l, x, y) / p;
            }
        }
        total += u_light_radiance[l].rgb * sum;
    }
    return total;
}

// ---------------------------------------------------------------- the pixel
void main() {
    rng_seed(uvec2(gl_FragCoord.xy), uint(u_seed));
    vec3 acc = vec3(0.0);
    float count = 0.0;  // samples actually taken (the accumulator checks it against u_spp)
    for (int s = 0; s < u_spp; ++s) {
        count += 1.0;
        vec2 fc = gl_FragCoord.xy;
        if (u_jitter != 0) fc += rand2() - 0.5;
        vec3 o, d;
        camera_ray(fc, o, d);
        Hit h = ray_cast(o, d, 0.0, 1e30);
        float t_end = h.kind == 0 ? u_box_max.w : h.t;
        vec2 iv = medium_interval(o, d, t_end);
        vec3 L = vec3(0.0);
        if (u_mode != 2) L += airlight_mc(o, d, iv);
        if (u_mode != 1 && h.kind != 0) {
            vec3 x = o + h.t * d;
            vec3 Ls = vec3(0.0);
            if (h.kind == 1) Ls = surface_mc(x, h.n, -d, h.id);
            else if (light_reaches(h.id, o)) Ls = u_light_radiance[h.id].rgb;  // emitting face seen
            L += transmittance_ray(iv, h.t) * Ls;
        }
        acc += L;
    }
    frag_color = vec4(acc, count);
}
