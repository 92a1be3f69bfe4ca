// visibility.glsl — the part of a light that a point sees (SPEC §10), and the pass's closed forms
// over it; numpy twin: app/maths/visibility.py (same names).
//
// Direction space, relative to the shading point x: an occluder is the convex cone of directions
// from x that hit it, bounded by planes through x, one per silhouette edge (edges a[k] -> b[k],
// oriented inward: dot(cross(a, b), v) >= 0 inside; a zero edge is unused). The visible part of a
// light P is P minus the union of the cones; its boundary is a set of directed pieces: the parts
// of P's edges outside every cone, and the parts of each occluder's edges inside P's cone and
// outside the other cones, reversed (holes). Solid angle and form factors are sums over edges, so
// they take the pieces as they are, any number of overlapping occluders included, and nothing is
// clipped into a polygon. Loop shape (SPEC §9): the loops over occluders, their edges and an edge's
// pieces run to runtime counts (the occluders that meet this point's hull, compacted; the edges
// each uses; the pieces found), so a point pays for the occluders it has, not for the scene's most;
// the price is runtime-indexed arrays in this path. Pieces are split at the horizon z = 0; the
// horizon chords of the parts are one spoke per crossing to a point R of the light's outline on
// the horizon (the chords lie on one great circle, so chord(X, Y) = spoke(X, R) + spoke(R, Y)):
// no sorting of crossings.
//
// Boxes and spheres are not clipped at the shadowed light's plane: the scene check refuses one
// that crosses a light's plane, and one wholly beyond it is dropped (scene_occluder). Polygons
// (rectangles, other lights) are clipped to x's side of it; a plane object is a half-space.

// ltsd.glsl: polygon.glsl, edge_term_z, LTSD_LOBE2
#include "ltsd.glsl"

#ifndef OCCLUDER_EDGES
#define OCCLUDER_EDGES 12    // edges of one occluder's cone, at most: box 6, sphere SPHERE_SIDES, polygon n + 1
#endif
#ifndef SPHERE_SIDES
#define SPHERE_SIDES 12      // a sphere's tangent cone as a polygon of this many sides, of equal area
#endif
#ifndef SHADOW_CANDIDATES
#define SHADOW_CANDIDATES 8  // occluders per light and pixel, at most (objects and other lights)
#endif
// A block of 0 or 1 trips. On llvmpipe it costs what an if does: both run, masked, whether or not
// a lane takes them (ltsd.studies.branch_costs); a GPU branches around either where no lane does.
#define ONLY_IF(c) for (int only_if_ = 0; only_if_ < ((c) ? 1 : 0); ++only_if_)
#define OCC_VERTS 8            // vertices of a polygon occluder (a rectangle, a light), at most
const float VIS_EMPTY = 2.0;  // an empty coverage interval, past the end of every edge (u <= 1)

struct Occluder {
    vec3 a[OCCLUDER_EDGES];
    vec3 b[OCCLUDER_EDGES];
    int ne;     // edges in use: a[0..ne), some of them zero (unused)
    bool any;   // has a cone at all; one with only zero edges is every direction (a plane hiding the light)
};

Occluder no_occluder() {
    Occluder o;
    for (int k = 0; k < OCCLUDER_EDGES; ++k) { o.a[k] = vec3(0.0); o.b[k] = vec3(0.0); }
    o.ne = 0;
    o.any = false;
    return o;
}

// The current point's occluders, at module scope (GLSL passes arrays by value: a parameter would be
// copied into every call): slot s's edges are occ_a/occ_b[s * OCCLUDER_EDGES + k], k < occ_ne[s],
// with their planes' normals occ_n = cross(a, b); store_occluder fills a slot.
vec3 occ_a[SHADOW_CANDIDATES * OCCLUDER_EDGES];
vec3 occ_b[SHADOW_CANDIDATES * OCCLUDER_EDGES];
vec3 occ_n[SHADOW_CANDIDATES * OCCLUDER_EDGES];
int occ_ne[SHADOW_CANDIDATES];

// (a, b), or (b, a), whichever has `inside` in its half-space cross(a, b) . inside >= 0.
void inward_edge(vec3 a, vec3 b, vec3 inside, out vec3 ea, out vec3 eb) {
    bool keep = dot(cross(a, b), inside) >= 0.0;
    ea = keep ? a : b;
    eb = keep ? b : a;
}

// The silhouette cone of the box (centre c, half-extent vectors a0, a1, a2) seen from x: its edges
// whose two faces are turned one toward x and one away, two (or none) along each axis i: with the
// faces (j, sj) and (k, sk) of the other axes turned toward x, the edges (sj, +-) if only j has
// one, (+-, sk) if only k has, (sj, -sk) and (-sj, sk) if both. None from inside the box.
Occluder box_occluder(vec3 x, vec3 c, vec3 a0, vec3 a1, vec3 a2) {
    Occluder o = no_occluder();
    vec3 ax[3] = vec3[3](a0, a1, a2);
    vec3 q = vec3(dot(x - c, a0) / dot(a0, a0), dot(x - c, a1) / dot(a1, a1), dot(x - c, a2) / dot(a2, a2));
    vec3 rel = c - x;
    for (int i = 0; i < 3; ++i) {
        int j = i == 2 ? 0 : i + 1, k = i == 0 ? 2 : i - 1;
        bool fj = abs(q[j]) > 1.0, fk = abs(q[k]) > 1.0;  // a face of axis j (k) is turned toward x
        float sj = q[j] > 0.0 ? 1.0 : -1.0, sk = q[k] > 0.0 ? 1.0 : -1.0;
        vec2 e0 = fj && fk ? vec2(sj, -sk) : (fj ? vec2(sj, 1.0) : vec2(1.0, sk));
        vec2 e1 = fj && fk ? vec2(-sj, sk) : (fj ? vec2(sj, -1.0) : vec2(-1.0, sk));
        bool on = fj || fk;
        for (int h = 0; h < 2; ++h) {
            vec2 e = h == 0 ? e0 : e1;
            vec3 mid = rel + e.x * ax[j] + e.y * ax[k];
            vec3 ea, eb;
            inward_edge(mid - ax[i], mid + ax[i], rel, ea, eb);
            o.a[2 * i + h] = on ? ea : vec3(0.0);
            o.b[2 * i + h] = on ? eb : vec3(0.0);
        }
        o.any = o.any || on;
    }
    o.ne = 6;
    return o;
}

// The tangent cone of the sphere (c, r) seen from x, as a SPHERE_SIDES-gon of the same area in the
// plane of the tangent circle. None from inside the sphere.
Occluder sphere_occluder(vec3 x, vec3 c, float r) {
    Occluder o = no_occluder();
    vec3 rel = c - x;
    float d = length(rel);
    if (d <= r) return o;
    vec3 w = rel / d;
    vec3 u = normalize(cross(w, abs(w.x) < 0.6 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0)));
    vec3 v = cross(w, u);
    const float n = float(SPHERE_SIDES);
    float rho = r * sqrt(1.0 - (r / d) * (r / d)) * sqrt(2.0 * PI / (n * sin(2.0 * PI / n)));
    vec3 centre = w * (d - r * r / d);
    for (int k = 0; k < SPHERE_SIDES; ++k) {
        float t0 = 2.0 * PI * float(k) / n, t1 = 2.0 * PI * float(k + 1) / n;
        inward_edge(centre + rho * (cos(t0) * u + sin(t0) * v), centre + rho * (cos(t1) * u + sin(t1) * v),
                    rel, o.a[k], o.b[k]);
    }
    o.ne = SPHERE_SIDES;
    o.any = true;
    return o;
}

// The cone of the convex polygon V[0..n) (world, counter-clockwise about its normal: a rectangle or
// another light) seen from x, clipped to x's side of the shadowed light's plane dot(nl, y) = wl:
// only its part between x and that plane can cast a shadow. None if it is seen edge-on or lies on
// the plane (a coplanar light). Edge k is edge k's part on x's side; edge OCC_VERTS the chord.
Occluder polygon_occluder(vec3 x, vec3 V[OCC_VERTS], int n, vec3 nl, float wl) {
    Occluder o = no_occluder();
    float side = dot(nl, x) - wl > 0.0 ? 1.0 : -1.0;
    float hmax = -1e30;
    vec3 N = vec3(0.0);  // the area vector, as polygon_normal
    for (int k = 0; k < OCC_VERTS; ++k) {
        if (k >= n) break;
        hmax = max(hmax, side * (dot(nl, V[k]) - wl));
        if (k >= 1 && k + 1 < n) N += 0.5 * cross(V[k] - V[0], V[k + 1] - V[0]);
    }
    float facing = dot(N, x - V[0]);
    if (hmax <= 1e-5 * (1.0 + abs(wl)) || facing == 0.0) return o;
    vec3 X = vec3(0.0), Y = vec3(0.0);
    bool cut = false;
    for (int i = 0; i < OCC_VERTS; ++i) {
        if (i >= n) break;
        int j = (i + 1 == n) ? 0 : i + 1;
        vec3 a = V[i] - x, b = V[j] - x;
        float ha = side * (dot(nl, V[i]) - wl), hb = side * (dot(nl, V[j]) - wl);
        vec3 q = a + (ha / (ha - hb)) * (b - a);  // used only where the edge crosses the plane
        vec3 ea = ha >= 0.0 ? a : q, eb = hb >= 0.0 ? b : q;
        bool keep = ha >= 0.0 || hb >= 0.0;
        if (ha >= 0.0 && hb < 0.0) { X = q; cut = true; }
        if (ha < 0.0 && hb >= 0.0) Y = q;
        o.a[i] = keep ? (facing > 0.0 ? eb : ea) : vec3(0.0);  // counter-clockwise seen from x: reversed
        o.b[i] = keep ? (facing > 0.0 ? ea : eb) : vec3(0.0);
    }
    o.a[OCC_VERTS] = cut ? (facing > 0.0 ? Y : X) : vec3(0.0);
    o.b[OCC_VERTS] = cut ? (facing > 0.0 ? X : Y) : vec3(0.0);
    o.ne = OCC_VERTS + 1;
    o.any = true;
    return o;
}

// The half-space of directions from x that cross the plane dot(pn, y) = off before they reach the
// light PL[0..n) (world): its boundary is the plane's line across the light's plane, extended past
// the light. Every direction when the plane hides the whole light.
Occluder plane_occluder(vec3 x, vec3 pn, float off, vec3 PL[POLY_MAX], int n) {
    Occluder o = no_occluder();
    float side = dot(pn, x) - off;
    vec3 e0 = vec3(0.0), e1 = vec3(0.0), farv = vec3(0.0);
    bool first = true, any_far = false, all_far = true;
    for (int i = 0; i < POLY_MAX; ++i) {
        if (i >= n) break;
        int j = (i + 1 == n) ? 0 : i + 1;
        float si = dot(pn, PL[i]) - off, sj = dot(pn, PL[j]) - off;
        bool fi = si * side < 0.0, fj = sj * side < 0.0;
        any_far = any_far || fi;
        all_far = all_far && fi;
        if (fi) farv = PL[i];
        vec3 q = PL[i] + (si / (si - sj)) * (PL[j] - PL[i]);
        if (fi != fj) { if (first) e0 = q; else e1 = q; first = false; }
    }
    if (side == 0.0 || !any_far) return o;
    o.ne = 1;
    o.any = true;
    if (!all_far) inward_edge(2.0 * e0 - e1 - x, 2.0 * e1 - e0 - x, farv - x, o.a[0], o.b[0]);
    return o;
}

// Culling (SPEC §10): can the occluder bounded by c + E u + r w (|u_k| <= 1, |w| <= 1: a box with
// half-extent vectors E[k], a sphere of radius r with E = 0, a rectangle) be between some point of
// the segment p0 p1 (p0 = p1: one surface point) and the light V[0..n) (world; plane
// dot(nl, y) = wl, centroid cl)? Only if it meets the convex hull of the light and the segment:
// false when a supporting plane of that hull has it wholly outside: the light's plane (the segment
// on one side of it), or for each light edge the plane through it and p0 or p1 that has the other
// point inside. Its reach along a normal m is r |m| + sum_k |m . E[k]|.
float occluder_reach(float r, mat3 E, vec3 m) {
    return r * length(m) + abs(dot(m, E[0])) + abs(dot(m, E[1])) + abs(dot(m, E[2]));
}

bool may_shadow(vec3 c, float r, mat3 E, vec3 V[POLY_MAX], int n, vec3 nl, float wl, vec3 cl, vec3 p0, vec3 p1) {
    float h0 = dot(nl, p0) - wl, h1 = dot(nl, p1) - wl, hc = dot(nl, c) - wl, rl = occluder_reach(r, E, nl);
    bool ok = !(h0 > 0.0 && h1 > 0.0 && hc < -rl) && !(h0 < 0.0 && h1 < 0.0 && hc > rl);
    for (int i = 0; i < POLY_MAX; ++i) {
        if (i >= n) break;
        vec3 a = V[i], e = V[(i + 1 == n) ? 0 : i + 1] - a;
        vec3 n0 = cross(e, p0 - a), n1 = cross(e, p1 - a);
        n0 = dot(n0, cl - a) < 0.0 ? -n0 : n0;  // the light's inside (its centroid) on the inside
        n1 = dot(n1, cl - a) < 0.0 ? -n1 : n1;
        // a supporting plane: the other end inside (or the same point: rounding must not decide)
        bool same = p0 == p1;
        bool s0 = dot(n0, cl - a) != 0.0 && (same || dot(n0, p1 - a) >= 0.0);
        bool s1 = dot(n1, cl - a) != 0.0 && (same || dot(n1, p0 - a) >= 0.0);
        ok = ok && !(s0 && dot(n0, c - a) < -occluder_reach(r, E, n0)) && !(s1 && dot(n1, c - a) < -occluder_reach(r, E, n1));
    }
    return ok;
}

// Can the plane dot(pn, y) = off hide part of the light V[0..n) from a point of the segment p0 p1?
// Only if it separates some of those points.
bool plane_may_shadow(vec3 pn, float off, vec3 V[POLY_MAX], int n, vec3 p0, vec3 p1) {
    float s0 = dot(pn, p0) - off, s1 = dot(pn, p1) - off;
    bool pos = s0 > 0.0 || s1 > 0.0, neg = s0 < 0.0 || s1 < 0.0;
    for (int i = 0; i < POLY_MAX; ++i) {
        if (i >= n) break;
        float s = dot(pn, V[i]) - off;
        pos = pos || s > 0.0;
        neg = neg || s < 0.0;
    }
    return pos && neg;
}

// Occluder o in the frame F (to_local: a rotation, orientation kept) into slot s, with its edges'
// plane normals, computed once for every segment tested against it.
void store_occluder(int s, Occluder o, mat3 F) {
    occ_ne[s] = o.any ? o.ne : 0;
    for (int k = 0; k < OCCLUDER_EDGES; ++k) {
        if (k >= o.ne) break;
        vec3 a = to_local(o.a[k], F), b = to_local(o.b[k], F);
        occ_a[s * OCCLUDER_EDGES + k] = a;
        occ_b[s * OCCLUDER_EDGES + k] = b;
        occ_n[s * OCCLUDER_EDGES + k] = cross(a, b);
    }
}

// Slots 0..count into the frame F (a rotation).
void rotate_occluders(int count, mat3 F) {
    for (int s = 0; s < count; ++s) {
        for (int k = 0; k < occ_ne[s]; ++k) {
            int i = s * OCCLUDER_EDGES + k;
            occ_a[i] = to_local(occ_a[i], F); occ_b[i] = to_local(occ_b[i], F); occ_n[i] = to_local(occ_n[i], F);
        }
    }
}

// How the cone of o meets the light P[0..n) (both relative to x, one frame; sgn = the sign of the
// light plane's distance): VIS_APART if a plane through x of an edge of one has the other wholly
// outside (for two convex cones in a half-space such a plane exists whenever they are disjoint:
// the separating axis theorem in the gnomonic projection); VIS_COVERS if every light vertex is
// inside the cone (both are convex, so the whole light is); else VIS_PARTIAL. Decided before an
// occluder is stored, so that the boundary sums see only the cones that cut the light (SPEC §10).
const int VIS_APART = 0;
const int VIS_PARTIAL = 1;
const int VIS_COVERS = 2;
int cone_overlap(Occluder o, vec3 P[POLY_MAX], int n, float sgn) {
    if (!o.any) return VIS_APART;
    bool covers = true, apart = false;
    for (int k = 0; k < OCCLUDER_EDGES; ++k) {
        vec3 nk = cross(o.a[k], o.b[k]);
        if (k >= o.ne || dot(nk, nk) == 0.0) continue;
        bool outside = true;
        for (int i = 0; i < POLY_MAX; ++i) {
            if (i >= n) break;
            float f = dot(nk, P[i]);
            outside = outside && f < 0.0;
            covers = covers && f >= 0.0;
        }
        apart = apart || outside;
    }
    if (apart) return VIS_APART;
    if (covers) return VIS_COVERS;
    // a bounded cone (not a plane's half-space, one edge) is spanned by its edges' starts (its
    // edges run around it in a closed loop)
    if (o.ne < 3) return VIS_PARTIAL;
    for (int i = 0; i < POLY_MAX; ++i) {
        if (i >= n) break;
        vec3 ni = sgn * cross(P[i], P[(i + 1 == n) ? 0 : i + 1]);
        bool outside = true;
        for (int k = 0; k < OCCLUDER_EDGES; ++k) {
            vec3 nk = cross(o.a[k], o.b[k]);
            bool zero = k >= o.ne || dot(nk, nk) == 0.0;
            outside = outside && (zero || dot(ni, o.a[k]) < 0.0);
        }
        apart = apart || outside;
    }
    return apart ? VIS_APART : VIS_PARTIAL;
}

// The part [lo, hi] of the segment a + u (b - a), u in [0, 1], inside the cone of the occluder in
// slot s (Cyrus-Beck against the planes through x of its edges); (VIS_EMPTY, VIS_EMPTY) if none.
vec2 cone_interval(int s, vec3 a, vec3 b) {
    if (occ_ne[s] == 0) return vec2(VIS_EMPTY);
    float lo = 0.0, hi = 1.0;
    bool empty = false;
    for (int k = 0; k < occ_ne[s]; ++k) {
        vec3 nk = occ_n[s * OCCLUDER_EDGES + k];
        float f0 = dot(nk, a), df = dot(nk, b - a);
        if (dot(nk, nk) == 0.0) continue;  // an unused edge (the full cone has none)
        if (df == 0.0) { empty = empty || f0 < 0.0; continue; }
        if (df > 0.0) lo = max(lo, -f0 / df); else hi = min(hi, -f0 / df);
        if (empty || lo >= hi) break;  // outside already
    }
    return (empty || lo >= hi) ? vec2(VIS_EMPTY) : vec2(lo, hi);
}

// The part [lo, hi] of the segment a + u (b - a) inside the light P[0..n)'s cone (sgn = the sign of
// its plane's distance); lo >= hi if none.
vec2 light_interval(vec3 P[POLY_MAX], int n, float sgn, vec3 a, vec3 b) {
    float lo = 0.0, hi = 1.0;
    for (int i = 0; i < POLY_MAX; ++i) {
        if (i >= n) break;
        vec3 nk = sgn * cross(P[i], P[(i + 1 == n) ? 0 : i + 1]);
        float f0 = dot(nk, a), df = dot(nk, b - a);
        if (df == 0.0) { if (f0 < 0.0) hi = -1.0; continue; }
        if (df > 0.0) lo = max(lo, -f0 / df); else hi = min(hi, -f0 / df);
    }
    return vec2(lo, hi);
}

// A point of the light's outline on the horizon z = 0 (where it leaves z >= 0), or 0.
vec3 horizon_reference(vec3 P[POLY_MAX], int n) {
    vec3 R = vec3(0.0);
    for (int i = 0; i < POLY_MAX; ++i) {
        if (i >= n) break;
        vec3 a = P[i], b = P[(i + 1 == n) ? 0 : i + 1];
        if (a.z >= 0.0 && b.z < 0.0) R = horizon_point(a, b);
    }
    return R;
}

// What a piece of the visible boundary adds to (kind 0) the split measures of ltsd.glsl, sums
// (Sp, Su, Fu, Fl, Gu, Gl) as in split_measures; or (kind 1) the LTC terms, (diffuse, M^-1 lobe).
const int PIECES_SPLIT = 0;
const int PIECES_LTC = 1;
struct PieceRule {
    int kind;
    vec3 m; float lm; float sgn;   // split: the fan apex, its length, the plane's side
    vec3 su, sl, tu, tl;           // split: the lobes' scalings (upper, lower mirrored)
    vec3 R;                        // the horizon reference (z = 0)
    vec3 R2;                       // LTC: the second clip's reference (z' = 0 after M^-1)
    mat3 Mi;                       // LTC: M^-1
};
struct PieceSums { float Sp, Su, Fu, Fl, Gu, Gl; };

float vis_tri(vec3 m, float lm, vec3 a, vec3 b) { return triangle_solid_angle(m, a, b, lm, length(a), length(b)); }

// The z-edge terms of the piece (p, q) clipped to z >= 0, with its horizon spoke to R.
float upper_terms(vec3 p, vec3 q, vec3 R) {
    bool up = p.z >= 0.0, uq = q.z >= 0.0;
    vec3 h = horizon_point(p, q);
    float both = edge_term_z(p, q);
    float leave = edge_term_z(p, h) + edge_term_z(h, R), enter = edge_term_z(R, h) + edge_term_z(h, q);
    return up && uq ? both : (up ? leave : (uq ? enter : 0.0));
}

// upper_terms after M^-1 (unit vertices: the same arcs, no float32 overflow for a large M^-1).
float transformed_terms(mat3 Mi, vec3 p, vec3 q, vec3 R2) {
    vec3 tp = Mi * p, tq = Mi * q;
    float lp = length(tp), lq = length(tq);
    return upper_terms(lp > 0.0 ? tp / lp : tp, lq > 0.0 ? tq / lq : tq, R2);
}

void add_visible_piece(PieceRule r, vec3 p, vec3 q, bool is_light, inout PieceSums acc) {
    bool up = p.z >= 0.0, uq = q.z >= 0.0;
    vec3 h = horizon_point(p, q);  // used only where up != uq
    if (r.kind == PIECES_SPLIT) {
        float om = r.sgn * vis_tri(r.m, r.lm, p, q);
        om = is_light ? max(om, 0.0) : om;
        acc.Sp += om;
        vec3 a = up ? p : h, b = up ? (uq ? q : h) : q;   // the upper part (when there is one)
        vec3 c = up ? h : p, d = uq ? h : q;              // the lower part
        if (up && uq) {
            acc.Su += om;
            acc.Fu += edge_term_z(p * r.su, q * r.su);
#if (LTSD_LOBE2 & 1) != 0
            acc.Gu += edge_term_z(p * r.tu, q * r.tu);
#endif
        } else if (!up && !uq) {
            acc.Fl += edge_term_z(p * r.sl, q * r.sl);
#if (LTSD_LOBE2 & 2) != 0
            acc.Gl += edge_term_z(p * r.tl, q * r.tl);
#endif
        } else {
            // the horizon chord as a spoke: leaving the upper part (h, R), entering it (R, h)
            vec3 x0 = up ? h : r.R, x1 = up ? r.R : h;
            acc.Su += r.sgn * (vis_tri(r.m, r.lm, a, b) + vis_tri(r.m, r.lm, x0, x1));
            acc.Fu += edge_term_z(a * r.su, b * r.su) + edge_term_z(x0 * r.su, x1 * r.su);
            acc.Fl += edge_term_z(c * r.sl, d * r.sl) + edge_term_z(x1 * r.sl, x0 * r.sl);
#if (LTSD_LOBE2 & 1) != 0
            acc.Gu += edge_term_z(a * r.tu, b * r.tu) + edge_term_z(x0 * r.tu, x1 * r.tu);
#endif
#if (LTSD_LOBE2 & 2) != 0
            acc.Gl += edge_term_z(c * r.tl, d * r.tl) + edge_term_z(x1 * r.tl, x0 * r.tl);
#endif
        }
    } else {
        acc.Fu += upper_terms(p, q, r.R);
        // M^-1 of the piece's upper part (with its first spoke), clipped again at z' = 0
        float both = transformed_terms(r.Mi, p, q, r.R2);
        float leave = transformed_terms(r.Mi, p, h, r.R2) + transformed_terms(r.Mi, h, r.R, r.R2);
        float enter = transformed_terms(r.Mi, r.R, h, r.R2) + transformed_terms(r.Mi, h, q, r.R2);
        acc.Fl += up && uq ? both : (up ? leave : (uq ? enter : 0.0));
    }
}

// The visible boundary's pieces of the segment a -> b (its part [lo, hi]) outside every cone but
// the one numbered `skip`, added by the rule r: the parts of [lo, hi] outside every coverage
// interval [s0, s1), found without sorting. A piece starts at lo or at an interval's end that no
// interval covers (each start once) and ends at the next interval's start, or at hi. The pieces
// are found first, then added: a point pays for the pieces it has.
void add_uncovered(PieceRule r, vec3 a, vec3 b, float lo, float hi, int count, int skip, bool is_light,
                   inout PieceSums acc) {
    float s0[SHADOW_CANDIDATES], s1[SHADOW_CANDIDATES];
    for (int s = 0; s < count; ++s) {
        vec2 iv = s != skip ? cone_interval(s, a, b) : vec2(VIS_EMPTY);
        s0[s] = iv.x; s1[s] = iv.y;
    }
    vec2 piece[SHADOW_CANDIDATES + 1];
    int np = 0;
    for (int i = 0; i <= count; ++i) {
        float u = i == 0 ? lo : s1[i - 1];
        bool ok = u >= lo && u < hi;
        float e = hi;
        for (int k = 0; k < count; ++k) {
            ok = ok && !(s0[k] <= u && u < s1[k]);
            ok = ok && !(k < i && (k == 0 ? lo : s1[k - 1]) == u);  // a start taken already
            e = s0[k] > u ? min(e, s0[k]) : e;
        }
        if (ok) { piece[np] = vec2(u, e); np++; }
    }
    for (int i = 0; i < np; ++i) {
        // a (1 - u) + b u: exactly a and b at the ends, so pieces sharing a vertex agree on its side
        vec2 ue = piece[i];
        add_visible_piece(r, a * (1.0 - ue.x) + b * ue.x, a * (1.0 - ue.y) + b * ue.y, is_light, acc);
    }
}

// The sums of the rule r over the boundary of the visible part of the light P[0..n) (relative to
// x, in r's frame; sgn = the sign of its plane's distance), behind the occluders in slots 0..count
// (same frame), oriented as P (SPEC §10).
PieceSums visible_boundary(PieceRule r, vec3 P[POLY_MAX], int n, float sgn, int count) {
    PieceSums acc = PieceSums(0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    // one loop over every edge, the light's then each occluder's (one copy of its body: code size)
    int total = n;
    for (int s = 0; s < count; ++s) total += occ_ne[s];
    int j = 0, k = -1;
    for (int e = 0; e < total; ++e) {
        bool is_light = e < n;
        if (!is_light) {  // the next occluder edge (j, k)
            k++;
            while (k >= occ_ne[j]) { j++; k = 0; }
        }
        vec3 a, b;
        float lo = 0.0, hi = 1.0;
        if (is_light) {
            a = P[e]; b = P[(e + 1 == n) ? 0 : e + 1];
        } else {
            int i = j * OCCLUDER_EDGES + k;
            a = sgn > 0.0 ? occ_b[i] : occ_a[i]; b = sgn > 0.0 ? occ_a[i] : occ_b[i];  // a hole: reversed
            vec2 lh = a == b ? vec2(1.0, 0.0) : light_interval(P, n, sgn, a, b);
            lo = lh.x; hi = lh.y;
        }
        if (lo < hi) add_uncovered(r, a, b, lo, hi, count, is_light ? -1 : j, is_light, acc);
    }
    return acc;
}

// split_measures (ltsd.glsl) of the visible part of P: P and the occluders relative to the medium
// point in the frame z = wo; m = P's closest point (the fan apex, polygon_closest_point).
void visible_split_measures(vec3 P[POLY_MAX], int n, vec3 m, float lm, float sgn, vec2 alpha, vec2 beta,
                            int count, out vec2 S, out vec2 E, out vec2 E2) {
    PieceRule r;
    r.kind = PIECES_SPLIT;
    r.m = m; r.lm = lm; r.sgn = sgn;
    r.su = vec3(1.0 / alpha.x, 1.0 / alpha.x, 1.0); r.sl = vec3(1.0 / alpha.y, 1.0 / alpha.y, -1.0);
    r.tu = vec3(1.0 / beta.x, 1.0 / beta.x, 1.0); r.tl = vec3(1.0 / beta.y, 1.0 / beta.y, -1.0);
    r.R = horizon_reference(P, n);
    r.R2 = vec3(0.0);
    r.Mi = mat3(1.0);
    PieceSums acc = visible_boundary(r, P, n, sgn, count);
    float Sp = lm == 0.0 ? 2.0 * PI : clamp(acc.Sp, 0.0, 2.0 * PI);
    S = vec2(clamp(acc.Su, 0.0, Sp), Sp);
    E = min(abs(vec2(acc.Fu, acc.Fl)) * INV_2PI, vec2(1.0));
    E2 = min(abs(vec2(acc.Gu, acc.Gl)) * INV_2PI, vec2(1.0));
}

// (E(clip_H(A_vis)), E(M^-1 clip_H(A_vis)) clipped again to z >= 0): ltc_diffuse and ltc_evaluate
// of the visible part. P and the occluders relative to the surface point in its tangent frame.
vec2 visible_form_factors(vec3 P[POLY_MAX], int n, float sgn, mat3 Mi, int count) {
    PieceRule r;
    r.kind = PIECES_LTC;
    r.m = vec3(0.0); r.lm = 0.0; r.sgn = sgn;
    r.su = vec3(1.0); r.sl = vec3(1.0); r.tu = vec3(1.0); r.tl = vec3(1.0);
    r.R = horizon_reference(P, n);
    // the second clip's reference: the middle of the horizon z' = 0 inside M^-1's image of z >= 0
    float det = determinant(Mi);
    r.R2 = vec3(-Mi[0][2] * det >= 0.0 ? 1.0 : -1.0, 0.0, 0.0);
    r.Mi = Mi;
    PieceSums acc = visible_boundary(r, P, n, sgn, count);
    return vec2(min(abs(acc.Fu) * INV_2PI, 1.0), abs(acc.Fl) * INV_2PI);
}
