// node_rules.glsl — where Algorithm 1's quadrature puts its N nodes along a camera ray, per light
// (render.nodes; airlight.glsl picks one at compile time with LTSD_NODES). World space; x(t) =
// o + t d with d unit; a rule returns (t, weight) with sum_k weight_k f(t_k) ~ the integral of f
// over the ray segment iv. The light is given by its centre c, radius R (largest centre-vertex
// distance), plane (xyz unit normal toward the emitting side, w = dot(normal, vertex)) and sidedness.
//
// equiangular: midpoints in the angle theta subtended at c, t = tc + D tan(theta) (Kulla &
//   Fajardo 2012, made deterministic): density ~ 1 / distance^2, the in-scatter's falloff.
// mis: N/2 uniform and N - N/2 equiangular midpoints, weighted by the balance heuristic
//   1 / (N_u p_u(t) + N_e p_e(t)) (Veach 1997, made deterministic).
// gauss: composite Gauss-Legendre in the equiangular angle theta, on the part of the ray the light
//   shines on. In theta the 1/distance^2 falloff is gone and what remains (the phase toward the
//   light, its cosine, the transmittance) is smooth, which Gauss-Legendre integrates to high order
//   where the midpoint rule is second order: an HG lobe looking into a light (g = 0.9) is
//   resolved by 8 nodes. A one-sided light is dark behind its plane: the segment ends there, so no
//   node is spent in the dark and the on/off jump is not inside a panel. N <= 16: one N-point
//   rule; more: ceil(N / 16) equal panels of 16 or fewer nodes (GAUSS_X/W hold the rules of
//   orders 1..16, from numpy.polynomial.legendre.leggauss; tests/test_node_rules.py checks them).

#include "polygon.glsl"

// The equiangular rule's constants on the ray segment iv for the light centred at c: (tc, D, a, b)
// = the ray parameter closest to c, the distance there (widened by a quarter of R^2, so that a ray
// through the light keeps a finite density), and the angles subtended at c by the segment's ends.
vec4 equiangular_setup(vec3 o, vec3 d, vec2 iv, vec3 c, float radius) {
    float tc = dot(c - o, d);
    float D = sqrt(max(dot(c - o, c - o) - tc * tc, 0.0) + 0.25 * radius * radius);
    return vec4(tc, D, atan(iv.x - tc, D), atan(iv.y - tc, D));
}

// Node k of N of the equiangular rule with constants eq (equiangular_setup): (t, weight).
vec2 equiangular_node(vec4 eq, int k, int N) {
    float th = eq.z + (float(k) + 0.5) * (eq.w - eq.z) / float(N);
    float ct = cos(th);
    return vec2(eq.x + eq.y * tan(th), (eq.w - eq.z) / float(N) * eq.y / (ct * ct));
}

// Node k of N of the "mis" rule: nodes 0 .. N/2 - 1 are uniform midpoints (density p_u = 1/L),
// the rest equiangular midpoints (p_e(t) = D / ((b - a) (D^2 + (t - tc)^2))).
vec2 mis_node(vec3 o, vec3 d, vec2 iv, vec3 c, float radius, int k, int N) {
    int Nu = N / 2, Ne = N - N / 2;
    vec4 eq = equiangular_setup(o, d, iv, c, radius);
    float L = iv.y - iv.x;
    float t = k < Nu ? iv.x + (float(k) + 0.5) * L / float(Nu)
                     : eq.x + eq.y * tan(eq.z + (float(k - Nu) + 0.5) * (eq.w - eq.z) / float(Ne));
    float u = t - eq.x;
    return vec2(t, 1.0 / (float(Nu) / L + float(Ne) * eq.y / ((eq.w - eq.z) * (eq.y * eq.y + u * u))));
}

// The part [t0, t1] of iv where x(t) is on the light's emitting side (as light_reaches: more than
// 1e-5 (1 + |w|) in front of its plane); t0 >= t1 when the light shines on none of it.
vec2 lit_segment(vec3 o, vec3 d, vec2 iv, vec4 plane, bool two_sided) {
    if (two_sided) return iv;
    float a = dot(plane.xyz, o) - plane.w - 1e-5 * (1.0 + abs(plane.w)), b = dot(plane.xyz, d);
    if (b > 0.0) return vec2(max(iv.x, -a / b), iv.y);  // n.x(t) - w - eps = a + t b > 0
    if (b < 0.0) return vec2(iv.x, min(iv.y, -a / b));
    return a > 0.0 ? iv : vec2(iv.x, iv.x);
}

const float GAUSS_X[136] = float[](
    0.000000000, -0.577350269, 0.577350269, -0.774596669, 0.000000000, 0.774596669,
    -0.861136312, -0.339981044, 0.339981044, 0.861136312, -0.906179846, -0.538469310,
    0.000000000, 0.538469310, 0.906179846, -0.932469514, -0.661209386, -0.238619186,
    0.238619186, 0.661209386, 0.932469514, -0.949107912, -0.741531186, -0.405845151,
    0.000000000, 0.405845151, 0.741531186, 0.949107912, -0.960289856, -0.796666477,
    -0.525532410, -0.183434642, 0.183434642, 0.525532410, 0.796666477, 0.960289856,
    -0.968160240, -0.836031107, -0.613371433, -0.324253423, 0.000000000, 0.324253423,
    0.613371433, 0.836031107, 0.968160240, -0.973906529, -0.865063367, -0.679409568,
    -0.433395394, -0.148874339, 0.148874339, 0.433395394, 0.679409568, 0.865063367, 0.973906529,
    -0.978228658, -0.887062600, -0.730152006, -0.519096129, -0.269543156, 0.000000000,
    0.269543156, 0.519096129, 0.730152006, 0.887062600, 0.978228658, -0.981560634, -0.904117256,
    -0.769902674, -0.587317954, -0.367831499, -0.125233409, 0.125233409, 0.367831499,
    0.587317954, 0.769902674, 0.904117256, 0.981560634, -0.984183055, -0.917598399,
    -0.801578091, -0.642349339, -0.448492751, -0.230458316, 0.000000000, 0.230458316,
    0.448492751, 0.642349339, 0.801578091, 0.917598399, 0.984183055, -0.986283809, -0.928434884,
    -0.827201315, -0.687292905, -0.515248636, -0.319112369, -0.108054949, 0.108054949,
    0.319112369, 0.515248636, 0.687292905, 0.827201315, 0.928434884, 0.986283809, -0.987992518,
    -0.937273392, -0.848206583, -0.724417731, -0.570972173, -0.394151347, -0.201194094,
    0.000000000, 0.201194094, 0.394151347, 0.570972173, 0.724417731, 0.848206583, 0.937273392,
    0.987992518, -0.989400935, -0.944575023, -0.865631202, -0.755404408, -0.617876244,
    -0.458016778, -0.281603551, -0.095012510, 0.095012510, 0.281603551, 0.458016778,
    0.617876244, 0.755404408, 0.865631202, 0.944575023, 0.989400935);
const float GAUSS_W[136] = float[](
    2.000000000, 1.000000000, 1.000000000, 0.555555556, 0.888888889, 0.555555556, 0.347854845,
    0.652145155, 0.652145155, 0.347854845, 0.236926885, 0.478628670, 0.568888889, 0.478628670,
    0.236926885, 0.171324492, 0.360761573, 0.467913935, 0.467913935, 0.360761573, 0.171324492,
    0.129484966, 0.279705391, 0.381830051, 0.417959184, 0.381830051, 0.279705391, 0.129484966,
    0.101228536, 0.222381034, 0.313706646, 0.362683783, 0.362683783, 0.313706646, 0.222381034,
    0.101228536, 0.081274388, 0.180648161, 0.260610696, 0.312347077, 0.330239355, 0.312347077,
    0.260610696, 0.180648161, 0.081274388, 0.066671344, 0.149451349, 0.219086363, 0.269266719,
    0.295524225, 0.295524225, 0.269266719, 0.219086363, 0.149451349, 0.066671344, 0.055668567,
    0.125580369, 0.186290211, 0.233193765, 0.262804545, 0.272925087, 0.262804545, 0.233193765,
    0.186290211, 0.125580369, 0.055668567, 0.047175336, 0.106939326, 0.160078329, 0.203167427,
    0.233492537, 0.249147046, 0.249147046, 0.233492537, 0.203167427, 0.160078329, 0.106939326,
    0.047175336, 0.040484005, 0.092121500, 0.138873510, 0.178145981, 0.207816048, 0.226283180,
    0.232551553, 0.226283180, 0.207816048, 0.178145981, 0.138873510, 0.092121500, 0.040484005,
    0.035119460, 0.080158087, 0.121518571, 0.157203167, 0.185538397, 0.205198464, 0.215263853,
    0.215263853, 0.205198464, 0.185538397, 0.157203167, 0.121518571, 0.080158087, 0.035119460,
    0.030753242, 0.070366047, 0.107159220, 0.139570678, 0.166269206, 0.186161000, 0.198431485,
    0.202578242, 0.198431485, 0.186161000, 0.166269206, 0.139570678, 0.107159220, 0.070366047,
    0.030753242, 0.027152459, 0.062253524, 0.095158512, 0.124628971, 0.149595989, 0.169156519,
    0.182603415, 0.189450610, 0.189450610, 0.182603415, 0.169156519, 0.149595989, 0.124628971,
    0.095158512, 0.062253524, 0.027152459);

// Node k of N of the gauss rule with constants eq = equiangular_setup on the lit segment: (t, weight).
vec2 gauss_node(vec4 eq, int k, int N) {
    int P = (N + 15) / 16, base = N / P, extra = N - base * P;  // panels; the first `extra` get base + 1
    int j, i, q;
    if (k < extra * (base + 1)) {
        q = base + 1; j = k / q; i = k - j * q;
    } else {
        int kk = k - extra * (base + 1);
        q = base; j = extra + kk / q; i = kk - (j - extra) * q;
    }
    int off = q * (q - 1) / 2;  // the order-q rule's place in GAUSS_X/W
    float h = (eq.w - eq.z) / float(P);
    float th = eq.z + h * (float(j) + 0.5 + 0.5 * GAUSS_X[off + i]);
    float ct = cos(th);
    return vec2(eq.x + eq.y * tan(th), 0.5 * h * GAUSS_W[off + i] * eq.y / (ct * ct));
}
