// brdf.glsl — the surface BRDF of SPEC §5 for the Monte Carlo reference: diffuse albedo/pi +
// GGX specular (alpha = roughness^2, height-correlated Smith G2, Schlick Fresnel with F0),
// its evaluation, and sampling (cosine for the diffuse part, GGX visible normals, Heitz 2018,
// for the specular part) with the mixture pdf. numpy twin: app/maths/brdf.py.
//
// Frame: tangent space, normal = +z; v = direction toward the viewer, l = toward the light.

#include "phase.glsl"

const float GGX_ALPHA_MIN = 1e-4;

float ggx_alpha(float roughness) { return max(roughness * roughness, GGX_ALPHA_MIN); }

float ggx_D(vec3 h, float a) {
    float a2 = a * a;
    float k = h.x * h.x + h.y * h.y + a2 * h.z * h.z;
    return h.z > 0.0 ? a2 / (PI * k * k) : 0.0;
}

float ggx_lambda(float c, float a) {
    float a2 = a * a;
    float s2 = max(1.0 - c * c, 0.0);
    float root = sqrt(c * c + a2 * s2);
    return a2 * s2 / (2.0 * c * (root + c));  // (sqrt(1 + a^2 tan^2) - 1) / 2 without cancellation
}

vec3 fresnel_schlick(vec3 f0, float vh) {
    float m = 1.0 - clamp(vh, 0.0, 1.0);
    float m2 = m * m;
    return f0 + (1.0 - f0) * (m2 * m2 * m);
}

// f_r(v, l) cos theta_l (RGB); 0 when v or l is below the horizon.
vec3 brdf_cos(vec3 v, vec3 l, vec3 albedo, float roughness, vec3 f0) {
    if (v.z <= 0.0 || l.z <= 0.0) return vec3(0.0);
    vec3 h = normalize(v + l);
    float a = ggx_alpha(roughness);
    float G2 = 1.0 / (1.0 + ggx_lambda(v.z, a) + ggx_lambda(l.z, a));
    vec3 spec = fresnel_schlick(f0, dot(v, h)) * (ggx_D(h, a) * G2 / (4.0 * v.z));
    return albedo * (l.z / PI) + spec;
}

// Probability of picking the diffuse lobe when sampling.
float brdf_diffuse_prob(vec3 albedo, vec3 f0) {
    float d = dot(albedo, vec3(1.0 / 3.0)), s = dot(f0, vec3(1.0 / 3.0));
    if (d + s <= 0.0) return 0.5;
    return clamp(d / (d + s), 0.1, 0.9);
}

// GGX visible-normal sample (Heitz 2018) for view v (v.z > 0): a microfacet normal.
vec3 sample_ggx_vndf(vec3 v, float a, vec2 u) {
    vec3 vh = normalize(vec3(a * v.x, a * v.y, v.z));
    float lensq = vh.x * vh.x + vh.y * vh.y;
    vec3 t1 = lensq > 0.0 ? vec3(-vh.y, vh.x, 0.0) * inversesqrt(lensq) : vec3(1.0, 0.0, 0.0);
    vec3 t2 = cross(vh, t1);
    float r = sqrt(u.x), phi = 2.0 * PI * u.y;
    float p1 = r * cos(phi), p2 = r * sin(phi);
    float s = 0.5 * (1.0 + vh.z);
    p2 = (1.0 - s) * sqrt(max(1.0 - p1 * p1, 0.0)) + s * p2;
    vec3 nh = p1 * t1 + p2 * t2 + sqrt(max(0.0, 1.0 - p1 * p1 - p2 * p2)) * vh;
    return normalize(vec3(a * nh.x, a * nh.y, max(nh.z, 0.0)));
}

// Solid-angle pdf of the reflected direction l under VNDF sampling: G1(v) D(h) / (4 v.z).
float pdf_ggx_vndf(vec3 v, vec3 l, float a) {
    if (v.z <= 0.0 || l.z <= 0.0) return 0.0;
    vec3 h = normalize(v + l);
    return ggx_D(h, a) / ((1.0 + ggx_lambda(v.z, a)) * 4.0 * v.z);
}

vec3 sample_brdf(vec3 v, vec3 albedo, float roughness, vec3 f0, vec3 u) {
    if (u.z < brdf_diffuse_prob(albedo, f0)) return sample_cosine(u.xy);
    vec3 m = sample_ggx_vndf(v, ggx_alpha(roughness), u.xy);
    return reflect(-v, m);
}

float pdf_brdf(vec3 v, vec3 l, vec3 albedo, float roughness, vec3 f0) {
    float pd = brdf_diffuse_prob(albedo, f0);
    return pd * pdf_cosine(l) + (1.0 - pd) * pdf_ggx_vndf(v, l, ggx_alpha(roughness));
}
