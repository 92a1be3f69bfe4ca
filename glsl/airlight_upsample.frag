// airlight_upsample.frag — the reduced-resolution air-light (render.airlight_scale = s): the
// air-light rendered at 1/s resolution (ltsd_main.frag at the centres of s x s pixel blocks) is
// upsampled to full resolution by a joint bilateral filter and added to the full-resolution
// surface term (surfaces, lights seen directly; none for mode airlight). numpy twin: app/maths/airlight_upsample.py (upsample_airlight).
//
// Guides (ltsd_main.frag's second output): z = end of the ray's medium interval (the air-light
// integrates over it), and the hit (kind, id). Weights of the 2 x 2 coarse samples around the
// pixel: bilinear (coarse texel centres) x exp(-((z - z_i) / (SIGMA_Z z))^2) x [same kind and id].
// Where they all vanish (a silhouette that no coarse neighbour shares), the neighbour of closest z;
// pixels the surface pass refined (guide w = 2: it added their full-resolution air-light, see
// ltsd_main.frag) are taken as they are.
// Image rows bottom-up, as rendered; gl_FragCoord in full-resolution pixels. Alpha: 0 where the
// surface pass or a coarse sample around the pixel lost loop trips (ltsd_main.frag), else 1.

uniform sampler2D u_air;        // coarse air-light (rgb)
uniform sampler2D u_air_guide;  // coarse guide (z, kind, id)
uniform sampler2D u_guide;      // full-resolution guide
uniform sampler2D u_surface;    // full-resolution surface term (rgb)
uniform float u_scale;          // s

out vec4 frag_color;

const float SIGMA_Z = 0.05;
const float MIN_WEIGHT = 1e-4;  // below: no coarse neighbour shares this pixel's surface

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec4 G = texelFetch(u_guide, p, 0);
    ivec2 size = textureSize(u_air, 0);
    vec2 u = gl_FragCoord.xy / u_scale - 0.5;  // in coarse texel units, 0 at the first centre
    vec2 f0 = floor(u);
    vec2 f = u - f0;
    ivec2 i0 = ivec2(f0);
    vec3 acc = vec3(0.0), nearest = vec3(0.0);
    float wsum = 0.0, best = 1e30, held = 1.0;
    for (int k = 0; k < 4; ++k) {
        ivec2 o = ivec2(k & 1, k >> 1);
        ivec2 q = clamp(i0 + o, ivec2(0), size - 1);
        vec4 g = texelFetch(u_air_guide, q, 0);
        vec4 a4 = texelFetch(u_air, q, 0);
        vec3 a = a4.rgb;
        held = min(held, a4.a);
        float wb = (o.x == 1 ? f.x : 1.0 - f.x) * (o.y == 1 ? f.y : 1.0 - f.y);
        float dz = (G.x - g.x) / (SIGMA_Z * max(G.x, 1e-6));
        float w = (g.y == G.y && g.z == G.z) ? wb * exp(-dz * dz) : 0.0;
        acc += w * a;
        wsum += w;
        float dist = abs(G.x - g.x);
        if (dist < best) { best = dist; nearest = a; }
    }
    vec3 air = wsum > MIN_WEIGHT ? acc / wsum : nearest;
    vec4 S = texelFetch(u_surface, p, 0);  // refined: air-light + surface term
    frag_color = vec4(G.w > 1.5 ? S.rgb : air + S.rgb, min(held, S.a));
}
