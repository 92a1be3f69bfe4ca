// polygon.glsl — spherical-polygon toolbox (SPEC §3); numpy twin: app/maths/polygon.py.
//
// Frame: polygons are arrays of vertices RELATIVE TO THE SHADING POINT, expressed in a local
// frame (z = wo for medium points, z = normal for surfaces). Lights are convex and planar.
// Measures (solid_angle, form_factor) are non-negative whatever the winding; which side of a
// light faces the point is decided once from the unclipped plane (faces_origin).
//
// float32 numerics: edge angles use atan(|a x b|, a.b), never acos (Mesa's acos is off by
// up to 1.6e-4); cross products are a x (b - a), which stays accurate for the short edges of
// small or distant lights; degenerate edges contribute 0 instead of NaN.

#ifndef POLY_MAX
#define POLY_MAX 9   // light polygons have at most POLY_MAX - 1 vertices; clipping adds one
#endif

const float PI = 3.14159265358979;
const float INV_2PI = 0.159154943091895;

// atan(y, x) is undefined at (0, 0) in GLSL; here it is 0.
float atan2_safe(float y, float x) {
    return (x == 0.0 && y == 0.0) ? 0.0 : atan(y, x);
}

// Signed solid angle of the triangle (a, b, c) seen from the origin (Van Oosterom-Strackee),
// vertex lengths given: 2 atan(det[a, b, c], |a||b||c| + (a.b)|c| + (a.c)|b| + (b.c)|a|).
float triangle_solid_angle(vec3 a, vec3 b, vec3 c, float la, float lb, float lc) {
    float num = dot(a, cross(b - a, c - a));
    float den = la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la;
    return 2.0 * atan2_safe(num, den);
}

// Where the edge (a, b) meets the horizon z = 0, for a and b on different sides (z >= 0 counts
// as upper, as in clip_to_upper): a or b itself when it lies on the horizon.
vec3 horizon_point(vec3 a, vec3 b) {
    vec3 q = a + (a.z / (a.z - b.z)) * (b - a);
    q.z = 0.0;
    return a.z == 0.0 ? a : (b.z == 0.0 ? b : q);
}

// The point of a convex polygon closest to the origin: the foot h nhat of the perpendicular
// if it falls inside, else the closest point of the closest edge (nhat: unit normal by the
// right-hand rule, h = dot(nhat, P[0]) the plane's signed distance).
vec3 polygon_closest_point(vec3 P[POLY_MAX], int n, vec3 nhat, float h) {
    vec3 foot = h * nhat;
    bool inside = true;
    float best = 1e30;
    vec3 q = foot;
    for (int i = 0; i < POLY_MAX; ++i) {
        if (i >= n) break;
        vec3 a = P[i], e = P[(i + 1 == n) ? 0 : i + 1] - a;
        if (dot(cross(e, foot - a), nhat) < 0.0) inside = false;
        float u = clamp(dot(foot - a, e) / max(dot(e, e), 1e-30), 0.0, 1.0);
        vec3 p = a + u * e;
        float dist = dot(p - foot, p - foot);
        if (dist < best) { best = dist; q = p; }
    }
    return inside ? foot : q;
}

// Sutherland-Hodgman clip against z >= 0. Vertices on the horizon count as inside; an
// intersection is added only on a strict sign change. Returns the vertex count (0 or 3..n+1).
int clip_to_upper(vec3 P[POLY_MAX], int n, out vec3 Q[POLY_MAX]) {
    for (int i = 0; i < POLY_MAX; ++i) Q[i] = vec3(0.0);
    int m = 0;
    for (int i = 0; i < POLY_MAX; ++i) {
        if (i >= n) break;
        vec3 a = P[i];
        vec3 b = P[(i + 1 == n) ? 0 : i + 1];
        if (a.z >= 0.0 && m < POLY_MAX) { Q[m] = a; m++; }
        if (((a.z > 0.0 && b.z < 0.0) || (a.z < 0.0 && b.z > 0.0)) && m < POLY_MAX) {
            float t = a.z / (a.z - b.z);
            vec3 q = a + t * (b - a);
            Q[m] = vec3(q.xy, 0.0); m++;
        }
    }
    return m >= 3 ? m : 0;
}

// Mirror through the horizon (z -> -z) and reverse the winding, keeping the orientation.
int mirror_z(vec3 P[POLY_MAX], int n, out vec3 Q[POLY_MAX]) {
    for (int i = 0; i < POLY_MAX; ++i) {
        Q[i] = vec3(0.0);
        if (i < n) { vec3 v = P[n - 1 - i]; Q[i] = vec3(v.xy, -v.z); }
    }
    return n;
}

// (upper part, lower part mirrored into the upper hemisphere); counts in nu, nl.
void split_at_horizon(vec3 P[POLY_MAX], int n, out vec3 U[POLY_MAX], out int nu,
                      out vec3 L[POLY_MAX], out int nl) {
    nu = clip_to_upper(P, n, U);
    vec3 M[POLY_MAX];
    mirror_z(P, n, M);
    nl = clip_to_upper(M, n, L);
}

// Area vector by a fan from vertex 0 (no cancellation far from the origin), right-hand rule.
vec3 polygon_normal(vec3 P[POLY_MAX], int n) {
    vec3 N = vec3(0.0);
    for (int i = 1; i < POLY_MAX - 1; ++i) {
        if (i + 1 >= n) break;
        N += cross(P[i] - P[0], P[i + 1] - P[0]);
    }
    return 0.5 * N;
}

// Exact solid angle of a convex polygon seen from the origin: a fan of Van Oosterom-Strackee
// triangles, tan(omega/2) = det[a,b,c] / (|a||b||c| + (a.b)|c| + (a.c)|b| + (b.c)|a|).
// float32 hazards avoided: (1) when the origin projects inside the polygon (a point near a
// big light's plane), fan diagonals through that projection make det and denominator both ~0,
// so the fan is taken from the foot point p, where the formula divides through by |p|
// exactly; (2) all fan triangles share one side of the origin, so the sign is taken once from
// the plane and a determinant that rounding flipped is clamped; (3) a point within rounding of
// the light's plane and on its outline (a camera on a light's edge or vertex) makes terms 0/0:
// atan2_safe gives 0 there (Mesa's atan(0, 0) is 3pi/4), and the sum is clamped to 2pi, the
// largest solid angle of a planar polygon (unclamped it reached 3pi; issue 8).
float solid_angle(vec3 P[POLY_MAX], int n) {
    if (n < 3) return 0.0;
    vec3 N = polygon_normal(P, n);
    float nn = length(N);
    if (nn == 0.0) return 0.0;
    vec3 nhat = N / nn;
    vec3 mean_vertex = vec3(0.0);
    for (int i = 0; i < POLY_MAX; ++i) if (i < n) mean_vertex += P[i];
    float h = dot(nhat, mean_vertex / float(n));  // signed distance of the plane from the origin
    vec3 foot = h * nhat;
    bool inside = true;
    for (int i = 0; i < POLY_MAX; ++i) {
        if (i >= n) break;
        vec3 b = P[i], c = P[(i + 1 == n) ? 0 : i + 1];
        if (dot(cross(c - b, foot - b), nhat) < 0.0) inside = false;
    }
    float omega = 0.0;
    if (inside) {  // fan from the foot: tan(omega_i/2) = A_i / (|b||c| + b.c + |h|(|b|+|c|))
        if (h == 0.0) return 2.0 * PI;  // on the light itself: the limit from either side
        for (int i = 0; i < POLY_MAX; ++i) {
            if (i >= n) break;
            vec3 b = P[i], c = P[(i + 1 == n) ? 0 : i + 1];
            float lb = length(b), lc = length(c);
            float num = dot(nhat, cross(b - foot, c - foot));
            omega += 2.0 * atan2_safe(max(num, 0.0), lb * lc + dot(b, c) + abs(h) * (lb + lc));
        }
        return min(omega, 2.0 * PI);
    }
    vec3 a = P[0];
    float la = length(a);
    float sgn = h > 0.0 ? 1.0 : -1.0;  // det[a,b,c] = 2 h area for a polygon wound about N
    for (int i = 1; i < POLY_MAX - 1; ++i) {
        if (i + 1 >= n) break;
        vec3 b = P[i], c = P[i + 1];
        float lb = length(b), lc = length(c);
        float num = dot(a, cross(b - a, c - a));
        float den = la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la;
        omega += 2.0 * atan2_safe(max(sgn * num, 0.0), den);
    }
    return min(omega, 2.0 * PI);
}

// Vector form factor (1/2pi) sum_edges theta_e unit(v_{i+1} x v_i): unclipped, signed,
// positive for a polygon facing the origin. Its z, for a polygon in z >= 0, is E.
vec3 vector_form_factor(vec3 P[POLY_MAX], int n) {
    vec3 F = vec3(0.0);
    for (int i = 0; i < POLY_MAX; ++i) {
        if (i >= n) break;
        vec3 a = P[i];
        vec3 b = P[(i + 1 == n) ? 0 : i + 1];
        vec3 c = cross(b - a, a);  // = b x a without cancellation
        float s = length(c);
        if (s > 0.0) F += c * (atan(s, dot(a, b)) / s);
    }
    return F * INV_2PI;
}

// E(P) = (1/pi) * integral of max(cos theta, 0) over the polygon; E(hemisphere) = 1.
float form_factor(vec3 P[POLY_MAX], int n) {
    vec3 Q[POLY_MAX];
    int m = clip_to_upper(P, n, Q);
    // at most 1 (the whole hemisphere): float32 rounding gave 1 + 1e-6 for a polygon around the
    // point in its horizon plane (issue 8)
    return m < 3 ? 0.0 : min(abs(vector_form_factor(Q, m).z), 1.0);
}

// True if the origin is on the emitting side (vertices counter-clockwise seen from it).
bool faces_origin(vec3 P[POLY_MAX], int n) {
    return dot(polygon_normal(P, n), -P[0]) > 0.0;
}

// Orthonormal basis with z = w (Duff et al. 2017); rows of the returned matrix' transpose.
// to_local(v, w) = transpose(local_frame(w)) * v is v expressed in that frame.
mat3 local_frame(vec3 w) {
    float s = w.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + w.z);
    float b = w.x * w.y * a;
    vec3 x = vec3(1.0 + s * w.x * w.x * a, s * b, -s * w.x);
    vec3 y = vec3(b, s + w.y * w.y * a, -w.y);
    return mat3(x, y, w);  // columns x, y, z
}

vec3 to_local(vec3 v, mat3 frame) {
    return v * frame;  // row-vector times matrix = (dot(v, x), dot(v, y), dot(v, z))
}
