// phase.glsl — Henyey-Greenstein, the LTC lobe, and the two hemisphere samplers;
// numpy twin: app/maths/phase.py.
//
// Frame: local, z = wo (direction toward the camera). Scattering cosine mu = dot(-wi, wo)
// = -wi.z, so for g > 0 the HG peak lies in the lower hemisphere (SPEC §2).

#include "polygon.glsl"

// p(mu) = (1 - g^2) / (4 pi (1 + g^2 - 2 g mu)^(3/2)), integrating to 1 over the sphere.
float hg(float mu, float g) {
    // 1 + g^2 - 2 g mu as (1 - |g|)^2 + 2 |g| (1 - sign(g) mu): no cancellation at the peak
    float ag = abs(g);
    float d = (1.0 - ag) * (1.0 - ag) + 2.0 * ag * (1.0 - (g < 0.0 ? -mu : mu));
    return (1.0 - g * g) / (4.0 * PI * d * sqrt(d));
}

// LTC density D_M(w) for M = diag(alpha, alpha, 1) over D_o = max(cos, 0)/pi; w unit.
// D_o(M^-1 w / l) |det M^-1| / l^3 = max(z, 0) / (pi alpha^2 l^4), l = |M^-1 w|.
float ltc_eval(vec3 w, float alpha) {
    vec3 u = vec3(w.xy / alpha, w.z);
    float l2 = dot(u, u);
    return max(w.z, 0.0) / (PI * alpha * alpha * l2 * l2);
}

vec3 spherical_dir(float phi, float cos_theta) {
    float sin_theta = sqrt(max(0.0, 1.0 - cos_theta * cos_theta));
    return vec3(cos(phi) * sin_theta, sin(phi) * sin_theta, cos_theta);
}

// Cosine-weighted upper-hemisphere direction; pdf max(cos theta, 0) / pi.
vec3 sample_cosine(vec2 u) { return spherical_dir(2.0 * PI * u.x, sqrt(1.0 - u.y)); }
float pdf_cosine(vec3 w) { return max(w.z, 0.0) / PI; }

// Inverse-cosine distribution (supplement §1): phi = 2 pi u1, theta = acos(1 - sqrt(u2));
// pdf (1 - cos theta) / pi on the upper hemisphere.
vec3 sample_inverse_cosine(vec2 u) { return spherical_dir(2.0 * PI * u.x, 1.0 - sqrt(u.y)); }
float pdf_inverse_cosine(vec3 w) { return w.z >= 0.0 ? (1.0 - w.z) / PI : 0.0; }
