// ltsd.glsl — closed-form integral of the HG phase function over a polygonal light with
// Linearly Transformed Spherical Distributions (SPEC §4; Algorithm 1, Eq. 21 of the paper).
// numpy twin: app/maths/ltsd.py (ltsd_integral).
//
// Frame: polygon relative to the medium point, local frame z = wo. Per hemisphere h
// (upper; lower mirrored into z > 0): integral_{A_h} p ~ a_h S(A_h) + b_h E(M_h^-1 A_h),
// M_h = diag(alpha_h, alpha_h, 1). params rows are (alpha, a, b), the affine form: the paper's
// form (alpha, amplitude, tail_scale) is a special case of a S + b E, and the tables store it so
// (ltsd.maths.ltsd.paper_to_affine).

#include "phase.glsl"

// z component of edge (a, b)'s term of vector_form_factor (unscaled by 1/2pi).
float edge_term_z(vec3 a, vec3 b) {
    vec3 c = cross(b - a, a);
    float s = length(c);
    return s > 0.0 ? c.z * (atan(s, dot(a, b)) / s) : 0.0;
}

#ifndef LTSD_LOBE2
#define LTSD_LOBE2 3  // which hemispheres' second lobe (beta) form factors to compute: bit 1 upper, bit 2 lower
#endif

// Everything the LTSD closed form needs from a convex polygon P (relative to the medium point, in
// the frame z = wo), in one walk over its edges, without building the clipped parts (SPEC §9: no
// runtime-indexed writes; with a compile-time n every index is a constant):
//   S  = (solid angle of the upper part U = P clipped to z >= 0, of the whole P),
//   E  = (E(M_u^-1 U), E(M_l^-1 L)), M_h = diag(alpha_h, alpha_h, 1), L = the lower part mirrored,
//   E2 = the same for the second lobes' (beta_u, beta_l) where LTSD_LOBE2 asks for them, else 0,
//   Om[k] = the solid angle of the fan triangle (m, P[k], P[k+1]).
// Solid angles are fans from m, the point of P closest to the origin (polygon_closest_point): every
// triangle of P's fan is then >= 0; sgn = sign of the plane's distance h orients them
// (det[m, a, b] = 2 h area). lP = vertex lengths.
// The outline leaves z >= 0 at X on edge (a_X, b_X) and re-enters at Y on edge (a_Y, b_Y) (at most
// once each, P being convex); the horizon chord X -> Y closes both parts (as split_at_horizon
// builds them). Each edge adds its piece on its first vertex's side, (a, b) or (a, X|Y), to that
// hemisphere; after the walk come the two far pieces (X, b_X) below and (Y, b_Y) above and the
// chord. U's solid angle: the fan triangles of the edges wholly in z >= 0, plus (m, a_X, X),
// (m, Y, b_Y) and the chord's (m, X, Y), signed.
void split_measures(vec3 P[POLY_MAX], float lP[POLY_MAX], int n, vec3 m, float lm, float sgn,
                    vec2 alpha, vec2 beta, out vec2 S, out vec2 E, out vec2 E2, out float Om[POLY_MAX]) {
    vec3 su = vec3(1.0 / alpha.x, 1.0 / alpha.x, 1.0), sl = vec3(1.0 / alpha.y, 1.0 / alpha.y, -1.0);
    vec3 tu = vec3(1.0 / beta.x, 1.0 / beta.x, 1.0), tl = vec3(1.0 / beta.y, 1.0 / beta.y, -1.0);
    float Sp = 0.0, Su = 0.0, Fu = 0.0, Fl = 0.0, Gu = 0.0, Gl = 0.0;
    vec3 X = vec3(0.0), Y = vec3(0.0), aX = vec3(0.0), bX = vec3(0.0), bY = vec3(0.0);
    float laX = 0.0, lbY = 0.0;
    bool crossed = false;
    for (int i = 0; i < POLY_MAX; ++i) {
        Om[i] = 0.0;
        if (i >= n) break;
        int j = (i + 1 == n) ? 0 : i + 1;
        vec3 a = P[i], b = P[j];
        float om = max(sgn * triangle_solid_angle(m, a, b, lm, lP[i], lP[j]), 0.0);
        Om[i] = om;
        Sp += om;
        bool ua = a.z >= 0.0, ub = b.z >= 0.0;
        vec3 h = horizon_point(a, b);  // used only where ua != ub
        vec3 e = ua == ub ? b : h;     // the end of this edge's piece on a's side
        float Fe = edge_term_z(a * (ua ? su : sl), e * (ua ? su : sl));
        Fu += ua ? Fe : 0.0;
        Fl += ua ? 0.0 : Fe;
#if (LTSD_LOBE2 & 1) != 0
        Gu += ua ? edge_term_z(a * tu, e * tu) : 0.0;
#endif
#if (LTSD_LOBE2 & 2) != 0
        Gl += ua ? 0.0 : edge_term_z(a * tl, e * tl);
#endif
        Su += ua && ub ? om : 0.0;
        if (ua && !ub) { X = h; aX = a; bX = b; laX = lP[i]; }   // leaving the upper hemisphere
        if (!ua && ub) { Y = h; bY = b; lbY = lP[j]; }           // entering it
        crossed = crossed || ua != ub;
    }
    if (crossed) {
        float lX = length(X), lY = length(Y);
        Su += sgn * (triangle_solid_angle(m, aX, X, lm, laX, lX) + triangle_solid_angle(m, Y, bY, lm, lY, lbY)
                     + triangle_solid_angle(m, X, Y, lm, lX, lY));
        Fu += edge_term_z(Y * su, bY * su) + edge_term_z(X * su, Y * su);
        Fl += edge_term_z(X * sl, bX * sl) + edge_term_z(Y * sl, X * sl);
#if (LTSD_LOBE2 & 1) != 0
        Gu += edge_term_z(Y * tu, bY * tu) + edge_term_z(X * tu, Y * tu);
#endif
#if (LTSD_LOBE2 & 2) != 0
        Gl += edge_term_z(X * tl, bX * tl) + edge_term_z(Y * tl, X * tl);
#endif
    }
    // x on the light itself (m = origin): the limit from either side, 2 pi (as solid_angle)
    Sp = lm == 0.0 ? 2.0 * PI : min(Sp, 2.0 * PI);
    S = vec2(clamp(Su, 0.0, Sp), Sp);
    E = min(abs(vec2(Fu, Fl)) * INV_2PI, vec2(1.0));  // at most the hemisphere (issue 8)
    E2 = min(abs(vec2(Gu, Gl)) * INV_2PI, vec2(1.0));
}

// split_measures for a polygon given only by its vertices: lengths, plane and closest point here.
void split_measures(vec3 P[POLY_MAX], int n, vec2 alpha, vec2 beta, out vec2 S, out vec2 E, out vec2 E2) {
    float lP[POLY_MAX];
    for (int i = 0; i < POLY_MAX; ++i) lP[i] = length(P[i]);
    vec3 N = polygon_normal(P, n);
    float nn = length(N);
    vec3 nhat = nn > 0.0 ? N / nn : vec3(0.0, 0.0, 1.0);
    float h = dot(nhat, P[0]);
    vec3 m = polygon_closest_point(P, n, nhat, h);
    float Om[POLY_MAX];
    split_measures(P, lP, n, m, length(m), h > 0.0 ? 1.0 : -1.0, alpha, beta, S, E, E2, Om);
    if (n < 3 || nn == 0.0) { S = vec2(0.0); E2 = vec2(0.0); }
}

// (E(M_u^-1 U), E(M_l^-1 L)) for the upper part U and mirrored lower part L of a convex polygon
// (the parts split_at_horizon returns: horizon vertices belong to both).
vec2 split_form_factors(vec3 P[POLY_MAX], int n, float alpha_u, float alpha_l) {
    vec2 S, E, E2;
    split_measures(P, n, vec2(alpha_u, alpha_l), vec2(alpha_u, alpha_l), S, E, E2);
    return E;
}

// The LTSD closed form from split_measures: per hemisphere a S + b E (+ c E2 of a second lobe,
// ltsd_peak.glsl; c = 0 for the one-lobe table). S(L) = S(P) - S(U). Each hemisphere's part
// approximates an integral of p >= 0: clamp it at 0 (a S + b E with b < 0 cancels; rounding,
// or a point on the light's plane, made it negative; issue 8).
float ltsd_combine(vec2 S, vec2 E, vec2 E2, vec3 upper, vec3 lower, vec3 upper2, vec3 lower2) {
    float Sl = max(S.y - S.x, 0.0);
    return max(upper.y * S.x + upper.z * E.x + upper2.y * E2.x, 0.0)
         + max(lower.y * Sl + lower.z * E.y + lower2.y * E2.y, 0.0);
}

float ltsd_integral(vec3 P[POLY_MAX], int n, vec3 upper, vec3 lower) {
    vec2 S, E, E2;
    split_measures(P, n, vec2(upper.x, lower.x), vec2(upper.x, lower.x), S, E, E2);
    return ltsd_combine(S, E, vec2(0.0), upper, lower, vec3(0.0), vec3(0.0));
}
