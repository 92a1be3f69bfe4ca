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

// z component of edge (a, b)'s term of vector_form_factor (unscaled by 1/2pi).
float edge_term_z(vec3 a, vec3 b) {
    vec3 c = cross(b - a, a);
    float s = length(c);
    return s > 0.0 ? c.z * (atan(s, dot(a, b)) / s) : 0.0;
}

// (E(M_u^-1 U), E(M_l^-1 L)) for the upper part U and mirrored lower part L of a convex polygon,
// edge by edge, without building the clipped polygons (the parts split_at_horizon returns:
// horizon vertices belong to both; X, Y are where the outline leaves and re-enters z >= 0).
vec2 split_form_factors(vec3 P[POLY_MAX], int n, float alpha_u, float alpha_l) {
    vec3 su = vec3(1.0 / alpha_u, 1.0 / alpha_u, 1.0);
    vec3 sl = vec3(1.0 / alpha_l, 1.0 / alpha_l, -1.0);
    float Fu = 0.0, Fl = 0.0;
    vec3 X = vec3(0.0), Y = vec3(0.0);
    bool crossed = false;
    for (int i = 0; i < POLY_MAX; ++i) {
        if (i >= n) break;
        vec3 a = P[i];
        vec3 b = P[(i + 1 == n) ? 0 : i + 1];
        if (a.z >= 0.0 && b.z >= 0.0) {
            Fu += edge_term_z(a * su, b * su);
        } else if (a.z < 0.0 && b.z < 0.0) {
            Fl += edge_term_z(a * sl, b * sl);
        } else {
            float t = a.z / (a.z - b.z);
            vec3 q = a + t * (b - a); q.z = 0.0;
            crossed = true;
            if (a.z >= 0.0) {  // leaving the upper hemisphere
                X = a.z > 0.0 ? q : a;
                Fu += edge_term_z(a * su, X * su);
                Fl += edge_term_z(X * sl, b * sl);
            } else {           // entering it
                Y = b.z > 0.0 ? q : b;
                Fl += edge_term_z(a * sl, Y * sl);
                Fu += edge_term_z(Y * su, b * su);
            }
        }
    }
    if (crossed) {
        Fu += edge_term_z(X * su, Y * su);
        Fl += edge_term_z(Y * sl, X * sl);
    }
    return min(abs(vec2(Fu, Fl)) * INV_2PI, vec2(1.0));  // at most the hemisphere (issue 8)
}

// S(U) from the clipped upper part; S(L) = S(P) - S(U), exact in the solid angle's own
// arithmetic up to float32 rounding of S(P) (an absolute error of ~1e-7 sr).
float ltsd_integral(vec3 P[POLY_MAX], int n, vec3 upper, vec3 lower, int form) {
    if (form == FORM_PAPER) { upper = paper_to_affine(upper); lower = paper_to_affine(lower); }
    vec3 U[POLY_MAX];
    int nu = clip_to_upper(P, n, U);
    float Su = solid_angle(U, nu);
    float Sl = max(solid_angle(P, n) - Su, 0.0);
    vec2 E = split_form_factors(P, n, upper.x, lower.x);
    // Each hemisphere's part approximates an integral of p >= 0: clamp it at 0 (a S + b E with
    // b < 0 cancels; rounding, or a point on the light's plane, made it negative; issue 8).
    return max(upper.y * Su + upper.z * E.x, 0.0) + max(lower.y * Sl + lower.z * E.y, 0.0);
}
