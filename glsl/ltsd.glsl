// ltsd.glsl — closed-form integral of the HG phase function over a polygonal light with
// Linearly Transformed Spherical Distributions (SPEC §4; Algorithm 1, Eq. 21 of the paper).
// numpy twin: ltsd/phase.py (ltsd_integral_local).
//
// Frame: polygon relative to the medium point, local frame z = wo. Per hemisphere h
// (upper; lower mirrored into z > 0): integral_{A_h} p ~ a_h S(A_h) + b_h E(M_h^-1 A_h),
// M_h = diag(alpha_h, alpha_h, 1). params rows are (alpha, a, b) in the affine form, or
// (alpha, amplitude, tail_scale) in the paper form: tail lobe amp (S - c E) for c >= 0, peak
// lobe amp E marked by c < 0 — both special cases of a S + b E, which is what tables store.

#include "phase.glsl"

const int FORM_AFFINE = 0;
const int FORM_PAPER = 1;

vec3 paper_to_affine(vec3 p) {
    return p.z >= 0.0 ? vec3(p.x, p.y, -p.y * p.z) : vec3(p.x, 0.0, p.y);
}

// E(M^-1 P) for a polygon already in the upper hemisphere.
float ltc_form_factor(vec3 P[POLY_MAX], int n, float alpha) {
    if (n < 3) return 0.0;
    vec3 Q[POLY_MAX];
    vec3 s = vec3(1.0 / alpha, 1.0 / alpha, 1.0);
    for (int i = 0; i < POLY_MAX; ++i) Q[i] = P[i] * s;
    return abs(vector_form_factor(Q, n).z);
}

float ltsd_integral(vec3 P[POLY_MAX], int n, vec3 upper, vec3 lower, int form) {
    if (form == FORM_PAPER) { upper = paper_to_affine(upper); lower = paper_to_affine(lower); }
    vec3 U[POLY_MAX]; vec3 L[POLY_MAX]; int nu; int nl;
    split_at_horizon(P, n, U, nu, L, nl);
    float total = 0.0;
    if (nu >= 3) total += upper.y * solid_angle(U, nu) + upper.z * ltc_form_factor(U, nu, upper.x);
    if (nl >= 3) total += lower.y * solid_angle(L, nl) + lower.z * ltc_form_factor(L, nl, lower.x);
    return total;
}
