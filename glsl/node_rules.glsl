// node_rules.glsl — where Algorithm 1's quadrature puts its N nodes along a camera ray, per light
// (render.nodes; airlight.glsl picks one at compile time with LTSD_NODES). World space; x(t) =
// o + t d with d unit; a rule returns (t, weight) with sum_k weight_k f(t_k) ~ the integral of f
// over the ray segment iv. The light is given by its centre c, radius R (largest centre-vertex
// distance), plane (xyz unit normal toward the emitting side, w = dot(normal, vertex)) and sidedness.
// numpy twin: app/maths/node_rules.py (same names and argument order).
//
// equiangular: midpoints in the angle theta subtended at c, t = tc + D tan(theta) (Kulla &
//   Fajardo 2012, made deterministic): density ~ 1 / distance^2, the in-scatter's falloff.
// mis: N/2 uniform and N - N/2 equiangular midpoints, weighted by the balance heuristic
//   1 / (N_u p_u(t) + N_e p_e(t)) (Veach 1997, made deterministic).
// gauss: Gauss-Legendre on the part of the ray the light shines on (a one-sided light is dark
//   behind its plane: the segment ends there, no node is spent in the dark, and the on/off jump
//   is not inside a panel). In the equiangular angle theta the 1/distance^2 falloff is gone and
//   what remains (the phase toward the light, its cosine, the transmittance) is smooth, so
//   Gauss-Legendre in theta converges fast where the midpoint rule is second order: an HG lobe
//   looking into a light (g = 0.9) is resolved by 8 nodes. A ray passing within the light's
//   radius R of its plane sees the light switch on and off over a length ~ its height h where its
//   projection on the plane enters and leaves the polygon: the segment is cut there (and halfway
//   between), each piece gets Gauss-Legendre in a variable graded geometrically from h at its cut
//   (in t over the polygon, where the in-scatter is near its plateau; in theta off it, where it
//   falls off like 1 / distance^2), and the pieces share the nodes in proportion to the square
//   root of their one-node integrals (airlight.glsl estimates them), at least one each: the
//   piece that holds most of the light gets most of the nodes. Without a cut, a two-sided
//   light's plane crossing (its cosine has a kink there) splits the segment in two theta pieces.
//   A piece of n <= 16 nodes gets one n-point rule, more get ceil(n / 16) equal panels
//   (GAUSS_X/W hold the rules of orders 1..16, from numpy.polynomial.legendre.leggauss;
//   tests/maths/test_node_rules.py checks them).

#include "polygon.glsl"

#ifndef GAUSS_SHARE_POW
#define GAUSS_SHARE_POW 0.5   // the pieces share the nodes in proportion to (one-node integral)^GAUSS_SHARE_POW
#endif
#ifndef GAUSS_CUTS
#define GAUSS_CUTS 0          // cuts besides the light's own (cut_piece; 1 with analytic shadows, airlight.glsl)
#endif
#define GAUSS_PIECES (4 + GAUSS_CUTS)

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

// Node k of N of composite Gauss-Legendre on [0, 1] (ceil(N / 16) equal panels): (u, weight).
vec2 gauss_unit(int k, int N) {
    if (N <= 16) {  // one rule (the common case: no integer divisions)
        int off = N * (N - 1) / 2;  // the order-N rule's place in GAUSS_X/W
        return vec2(0.5 + 0.5 * GAUSS_X[off + k], 0.5 * GAUSS_W[off + k]);
    }
    int P = (N + 15) / 16, base = N / P, extra = N - base * P;  // panels; the first `extra` get base + 1
    int j, i, q;
    if (k < extra * (base + 1)) {
        q = base + 1; j = k / q; i = k - j * q;
    } else {
        int kk = k - extra * (base + 1);
        q = base; j = extra + kk / q; i = kk - (j - extra) * q;
    }
    int off = q * (q - 1) / 2;
    return vec2((float(j) + 0.5 + 0.5 * GAUSS_X[off + i]) / float(P), 0.5 * GAUSS_W[off + i] / float(P));
}

// The gauss rule's pieces of the lit segment, in the equiangular angle theta about the light's
// centre (eq): piece[j] = (A, B, lam, L), theta from A to B. L = 0: Gauss-Legendre in theta; else
// in s with theta = A + (B - A) (e^(s L) - 1) / |lam| (lam > 0; lam < 0: from B), L = ln(1 + |lam|),
// |lam| = (B - A) / h_theta, which grades the nodes geometrically from the scale h_theta at that end:
// a light switching on over a length ~ h there (in theta: h dtheta/dt).
struct GaussPieces {
    vec4 eq;         // equiangular_setup on the lit segment
    vec4 piece[GAUSS_PIECES];
    bool in_t[GAUSS_PIECES];    // the piece's ends and variable are t, not theta
    int count[GAUSS_PIECES];
    int pieces;
};

// Append the piece [tA, tB] of the lit segment, graded (mode 1: from tA, 2: from tB, 0: not) from
// the scale h (in t) at that end.
void add_piece(inout GaussPieces r, float tA, float tB, float h, int mode, bool in_t) {
    float A = in_t ? tA : atan(tA - r.eq.x, r.eq.y), B = in_t ? tB : atan(tB - r.eq.x, r.eq.y);
    float lam = 0.0, L = 0.0;
    r.in_t[r.pieces] = in_t;
    if (mode != 0) {
        float u = (mode == 1 ? tA : tB) - r.eq.x;
        float ht = in_t ? h : h * r.eq.y / (r.eq.y * r.eq.y + u * u);  // h in theta
        lam = (B - A) / max(ht, 1e-3 * (B - A));  // at most 3 decades
        if (lam > 0.1) L = log(1.0 + lam);
        else lam = 0.0;
        if (mode == 2) lam = -lam;
    }
    r.piece[r.pieces] = vec4(A, B, lam, L);
    r.pieces += 1;
}

// (t, weight) of piece j of r at sw = (s, weight) of a rule on [0, 1] in the piece's variable.
vec2 gauss_piece_map(GaussPieces r, int j, vec2 sw) {
    vec4 pc = r.piece[j];
    float span = pc.y - pc.x, th, dth;
    if (pc.w == 0.0) {
        th = pc.x + span * sw.x;
        dth = span * sw.y;
    } else {
        float lam = abs(pc.z), e = exp(sw.x * pc.w);
        float u = span * (e - 1.0) / lam;
        th = pc.z > 0.0 ? pc.x + u : pc.y - u;
        dth = span * pc.w * e / lam * sw.y;
    }
    if (r.in_t[j]) return vec2(th, dth);
    float ct = cos(th);
    return vec2(r.eq.x + r.eq.y * tan(th), dth * r.eq.y / (ct * ct));
}

// Share N nodes among the pieces: one each, the rest in proportion to wt[j] (cumulative rounding).
void gauss_share(inout GaussPieces r, float wt[GAUSS_PIECES], int N) {
    float total = 0.0;
    for (int j = 0; j < GAUSS_PIECES; ++j) if (j < r.pieces) total += wt[j];
    int extra = N - r.pieces, prev = 0;
    float cum = 0.0;
    for (int j = 0; j < GAUSS_PIECES; ++j) {
        if (j >= r.pieces) break;
        cum += wt[j];
        int upto = j == r.pieces - 1 ? extra : min(int(float(extra) * cum / max(total, 1e-30) + 0.5), extra);
        r.count[j] = 1 + upto - prev;
        prev = upto;
    }
}

// The pieces of [A, B] between two points of the cut list: split halfway when a cut is at both
// ends, each half graded toward its cut (hA, hB: the scales; 0 = no cut there).
void add_span(inout GaussPieces r, float A, float hA, float B, float hB, vec2 fp) {
    if (B <= A) return;
    if (hA > 0.0 && hB > 0.0) {
        float m = 0.5 * (A + B);
        add_piece(r, A, m, hA, 1, 0.5 * (A + m) > fp.x && 0.5 * (A + m) < fp.y);
        add_piece(r, m, B, hB, 2, 0.5 * (m + B) > fp.x && 0.5 * (m + B) < fp.y);
    } else {
        float mid = 0.5 * (A + B);
        add_piece(r, A, B, hA > 0.0 ? hA : hB, hA > 0.0 ? 1 : (hB > 0.0 ? 2 : 0), mid > fp.x && mid < fp.y);
    }
}

// How many pieces add_span makes of the cut list (seg.x, cuts, seg.y); cuts = (t0, h0, t1, h1),
// h = 1e30: no cut.
int span_count(vec2 seg, vec4 cuts) {
    bool h0 = cuts.y < 1e29, h1 = cuts.w < 1e29;
    if (!h0) return 1;
    float lo = h1 ? min(cuts.x, cuts.z) : cuts.x, hi = h1 ? max(cuts.x, cuts.z) : cuts.x;
    return (lo > seg.x ? 1 : 0) + (h1 ? 2 : 0) + (hi < seg.y ? 1 : 0);
}

// Cut the lit segment seg of the light with vertices V[0..n-1] (relative to o, world space,
// counter-clockwise about the plane's normal) where the ray's projection on the light's plane
// enters and leaves the polygon at a height h < R (the light switches on or off over ~ h there),
// and share N nodes equally among the pieces (airlight.glsl re-shares them by estimate). With
// fewer nodes than pieces the less sharp cut (larger h) goes first.
GaussPieces gauss_setup(vec3 o, vec3 d, vec2 seg, vec3 c, float radius, vec3 V[POLY_MAX], int n, vec4 plane,
                        bool two_sided, int N) {
    GaussPieces r;
    r.eq = equiangular_setup(o, d, seg, c, radius);
    r.pieces = 0;
    for (int j = 0; j < GAUSS_PIECES; ++j) { r.piece[j] = vec4(0.0); r.in_t[j] = false; r.count[j] = 0; }
    // the footprint: where (t d - V_i) . m_i >= 0 for every edge's inward normal m_i (Cyrus-Beck)
    float t_in = -1e30, t_out = 1e30;
    for (int i = 0; i < POLY_MAX; ++i) {
        if (i >= n) break;
        vec3 m = cross(plane.xyz, V[i + 1 < n ? i + 1 : 0] - V[i]);
        float dm = dot(d, m), qm = dot(V[i], m);
        if (dm > 0.0) t_in = max(t_in, qm / dm);
        else if (dm < 0.0) t_out = min(t_out, qm / dm);
        else if (qm > 0.0) t_out = -1e30;  // parallel to this edge, outside it
    }
    float dn = dot(plane.xyz, d), h0 = dot(plane.xyz, o) - plane.w;
    vec4 cuts = vec4(0.0, 1e30, 0.0, 1e30);
    vec2 fp = vec2(1e30, -1e30);  // pieces ruled in t: from an entry cut to the exit (over the polygon)
    if (t_in < t_out) {
        float h_in = abs(h0 + t_in * dn), h_out = abs(h0 + t_out * dn);
        if (t_in > seg.x && t_in < seg.y && h_in < radius) { cuts.xy = vec2(t_in, h_in); fp = vec2(t_in, t_out); }
        if (t_out > seg.x && t_out < seg.y && h_out < radius) cuts.zw = vec2(t_out, h_out);
        if (cuts.w < cuts.y) cuts = cuts.zwxy;  // the sharper first
    }
    float tp = -h0 / dn;
    if (span_count(seg, cuts) > N) cuts.zw = vec2(0.0, 1e30);  // too few nodes: the sharper cut only
    if (span_count(seg, cuts) > N) cuts.xy = vec2(0.0, 1e30);
    if (cuts.w < 1e29 && cuts.z < cuts.x) cuts = cuts.zwxy;  // in order along the ray
    if (cuts.y < 1e29) {
        if (cuts.w < 1e29) {
            add_span(r, seg.x, 0.0, cuts.x, cuts.y, fp);
            add_span(r, cuts.x, cuts.y, cuts.z, cuts.w, fp);
            add_span(r, cuts.z, cuts.w, seg.y, 0.0, fp);
        } else {
            add_span(r, seg.x, 0.0, cuts.x, cuts.y, fp);
            add_span(r, cuts.x, cuts.y, seg.y, 0.0, fp);
        }
    } else if (two_sided && dn != 0.0 && tp > seg.x && tp < seg.y && length(o + tp * d - c) < 2.0 * radius && N >= 2) {
        // a two-sided light's cosine has a kink where the ray crosses its plane (within 2 R of its centre)
        add_piece(r, seg.x, tp, 0.0, 0, false);
        add_piece(r, tp, seg.y, 0.0, 0, false);
    } else {
        add_piece(r, seg.x, seg.y, 0.0, 0, false);
    }
    float wt[GAUSS_PIECES];
    for (int j = 0; j < GAUSS_PIECES; ++j) wt[j] = 1.0;
    gauss_share(r, wt, N);
    return r;
}

// Cut r's piece that holds t there (t not within 1 % of its span of either end: no sliver), in
// the piece's variable; a graded piece keeps its grading scale on the part at its graded end, the
// other part is plain. The counts are stale: gauss_share them again. Used where the ray leaves
// the part that occluders can shadow (the hull of shadows.glsl's shadow_spans; airlight.glsl),
// where the in-scatter has a kink or a step that the light's own cuts do not know.
void cut_piece(inout GaussPieces r, float t) {
    if (r.pieces >= GAUSS_PIECES) return;
    int at = -1;
    float c = 0.0;
    for (int j = 0; j < GAUSS_PIECES; ++j) {
        if (j >= r.pieces) break;
        vec4 pc = r.piece[j];
        float cj = r.in_t[j] ? t : atan(t - r.eq.x, r.eq.y);
        float e = 0.01 * (pc.y - pc.x);
        if (at < 0 && cj > pc.x + e && cj < pc.y - e) { at = j; c = cj; }
    }
    if (at < 0) return;
    for (int j = GAUSS_PIECES - 1; j > 0; --j)  // make room: the pieces after `at` move up one
        if (j > at && j <= r.pieces) { r.piece[j] = r.piece[j - 1]; r.in_t[j] = r.in_t[j - 1]; }
    vec4 pc = r.piece[at];
    float ht = pc.z == 0.0 ? 0.0 : (pc.y - pc.x) / abs(pc.z);  // the grading scale, in the variable
    vec4 lo = vec4(pc.x, c, 0.0, 0.0), hi = vec4(c, pc.y, 0.0, 0.0);
    if (pc.z > 0.0) { float lam = (c - pc.x) / ht; if (lam > 0.1) lo.zw = vec2(lam, log(1.0 + lam)); }
    if (pc.z < 0.0) { float lam = (pc.y - c) / ht; if (lam > 0.1) hi.zw = vec2(-lam, log(1.0 + lam)); }
    r.piece[at] = lo;
    r.piece[at + 1] = hi;
    r.in_t[at + 1] = r.in_t[at];
    r.pieces += 1;
}

// Node k of the gauss rule with pieces r (gauss_setup): (t, weight).
vec2 gauss_pieces_node(GaussPieces r, int k) {
    int j = 0, start = 0;
    for (int p = 0; p < GAUSS_PIECES - 1; ++p) {
        if (p + 1 >= r.pieces || k < start + r.count[p]) break;
        start += r.count[p];
        j = p + 1;
    }
    return gauss_piece_map(r, j, gauss_unit(k - start, r.count[j]));
}
