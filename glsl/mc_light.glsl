// mc_light.glsl — sampling points on the polygonal lights (Monte Carlo reference, SPEC §6):
// uniform by area (fan triangles chosen by area) or uniform in solid angle (fan of spherical
// triangles chosen by solid angle, each sampled by Arvo 1995), with their pdfs in solid angle.
// No numpy twin: the MC built on it is checked against Mitsuba 3 (tests/reference/test_mc_mitsuba.py) and
// the deterministic references (tests/reference/test_deterministic.py).
//
// World space. A light sample is the point y on light l; wi = (y - x) / |y - x|.

#include "scene.glsl"

const int LIGHT_AREA = 0;
const int LIGHT_SOLID_ANGLE = 1;
// Solid-angle sampling in float32 is unreliable for tiny spherical triangles (Arvo's formula
// cancels); below this solid angle (sr) a light is sampled by area instead, a choice both the
// sampler and its pdf make from x alone.
const float SA_MIN = 1e-3;

vec3 light_vertex(int l, int k) { return u_light_v[l * LIGHT_VERTS + k].xyz; }

float light_area(int l) {
    int n = light_vertex_count(l);
    vec3 a = light_vertex(l, 0);
    float A = 0.0;
    for (int k = 1; k < LIGHT_VERTS - 1; ++k) {
        if (k + 1 >= n) break;
        A += 0.5 * length(cross(light_vertex(l, k) - a, light_vertex(l, k + 1) - a));
    }
    return A;
}

// Uniform point on the polygon (pdf 1 / area in the area measure).
vec3 sample_light_area(int l, vec2 u) {
    int n = light_vertex_count(l);
    vec3 a = light_vertex(l, 0);
    float target = u.x * light_area(l);
    float acc = 0.0;
    int tri = n - 3;
    float lo = 0.0, hi = 1.0;
    for (int k = 1; k < LIGHT_VERTS - 1; ++k) {
        if (k + 1 >= n) break;
        float Ak = 0.5 * length(cross(light_vertex(l, k) - a, light_vertex(l, k + 1) - a));
        if (target < acc + Ak || k + 2 >= n) { tri = k - 1; lo = acc; hi = acc + Ak; break; }
        acc += Ak;
    }
    float v = clamp((target - lo) / max(hi - lo, 1e-30), 0.0, 1.0);  // reuse u.x, rescaled
    vec3 b = light_vertex(l, tri + 1), c = light_vertex(l, tri + 2);
    float su = sqrt(v);
    return a + su * (1.0 - u.y) * (b - a) + su * u.y * (c - a);
}

// |cos| at the light for the direction from x to y (two-sided lights accept either face).
float light_cos(int l, vec3 x, vec3 y) {
    return abs(dot(u_light_normal[l].xyz, normalize(x - y)));
}

// Solid-angle pdf at x of area sampling, for the light point y.
float pdf_light_area(int l, vec3 x, vec3 y) {
    vec3 r = y - x;
    float c = light_cos(l, x, y);
    return c > 0.0 ? dot(r, r) / (c * light_area(l)) : 0.0;
}


// Arvo 1995: uniform direction in the spherical triangle (A, B, C) of unit vectors.
vec3 sample_spherical_triangle(vec3 A, vec3 B, vec3 C, float area, vec2 u) {
    // interior angle at A: between the great circles A-B and A-C
    vec3 nab = cross(A, B), nac = cross(A, C);
    float alpha = atan2_safe(length(cross(nab, nac)), dot(nab, nac));
    float cos_c = dot(A, B);
    float s = sin(u.x * area - alpha), t = cos(u.x * area - alpha);
    float uu = t - cos(alpha);
    float vv = s + sin(alpha) * cos_c;
    float q = ((vv * t - uu * s) * cos(alpha) - vv) / ((vv * s + uu * t) * sin(alpha));
    q = clamp(q, -1.0, 1.0);
    vec3 ca = C - dot(C, A) * A;
    vec3 Ch = q * A + sqrt(max(0.0, 1.0 - q * q)) * normalize(ca);
    float z = 1.0 - u.y * (1.0 - dot(Ch, B));
    vec3 cb = Ch - dot(Ch, B) * B;
    float lcb = length(cb);
    return lcb > 0.0 ? z * B + sqrt(max(0.0, 1.0 - z * z)) * (cb / lcb) : B;
}

float spherical_triangle_area(vec3 a, vec3 b, vec3 c) {  // Van Oosterom-Strackee, unit vectors
    float num = abs(dot(a, cross(b - a, c - a)));
    float den = 1.0 + dot(a, b) + dot(a, c) + dot(b, c);
    return 2.0 * atan2_safe(num, den);
}

// Solid angle of light l from x as the sum of its fan's spherical triangles (what the sampler
// picks triangles by; the same sum gives the pdf).
float light_solid_angle(int l, vec3 x) {
    int n = light_vertex_count(l);
    vec3 a = normalize(light_vertex(l, 0) - x);
    float total = 0.0;
    for (int k = 0; k < LIGHT_VERTS; ++k) {
        if (k + 2 >= n) break;
        total += spherical_triangle_area(a, normalize(light_vertex(l, k + 1) - x), normalize(light_vertex(l, k + 2) - x));
    }
    return total;
}

// Does x see enough of light l (solid angle) for solid-angle sampling?
bool use_solid_angle(int l, vec3 x, int strategy) {
    return strategy == LIGHT_SOLID_ANGLE && light_solid_angle(l, x) > SA_MIN;
}

// A point y on light l seen from x, by `strategy`; ok = false if none was found.
vec3 sample_light(int l, vec3 x, int strategy, vec2 u, out bool ok) {
    ok = true;
    if (!use_solid_angle(l, x, strategy)) return sample_light_area(l, u);
    int n = light_vertex_count(l);
    vec3 a = normalize(light_vertex(l, 0) - x);
    float areas[LIGHT_VERTS];
    float total = 0.0;
    for (int k = 0; k < LIGHT_VERTS; ++k) {
        areas[k] = 0.0;
        if (k + 2 < n) {
            areas[k] = spherical_triangle_area(a, normalize(light_vertex(l, k + 1) - x), normalize(light_vertex(l, k + 2) - x));
            total += areas[k];
        }
    }
    float target = u.x * total, acc = 0.0;
    int tri = max(n - 3, 0);
    for (int k = 0; k < LIGHT_VERTS; ++k) {
        if (k + 2 >= n) break;
        if (target < acc + areas[k] || k + 3 >= n) { tri = k; break; }
        acc += areas[k];
    }
    float v = clamp((target - acc) / max(areas[tri], 1e-30), 0.0, 0.99999994);
    vec3 b = normalize(light_vertex(l, tri + 1) - x), c = normalize(light_vertex(l, tri + 2) - x);
    vec3 w = sample_spherical_triangle(a, b, c, areas[tri], vec2(v, u.y));
    float t;
    ok = hit_light(l, x, w, t);
    return ok ? x + t * w : x;
}

// Solid-angle pdf at x of sample_light(strategy), for the light point y.
float pdf_light(int l, vec3 x, vec3 y, int strategy) {
    if (!use_solid_angle(l, x, strategy)) return pdf_light_area(l, x, y);
    return 1.0 / light_solid_angle(l, x);
}
