// viewer_blit.frag — the viewer's display pass: linear radiance textures -> tone-mapped sRGB
// in the window (the same mapping as the PNG writer, via tonemap.glsl). Drawn with the viewport
// set to the image rectangle; two images side by side (LTSD | Monte Carlo) when u_split is in (0,1).
// LTSD pixels whose loops the driver cut short (alpha 0, ltsd_main.frag) are shown magenta.

#include "tonemap.glsl"

uniform sampler2D u_left;    // linear radiance, rows bottom-up (as rendered); alpha 0: lost loop trips
uniform sampler2D u_right;   // (its alpha is not read: the Monte Carlo image keeps a count there)
uniform vec4 u_rect;         // image rectangle in window pixels: x, y, w, h
uniform float u_split;       // fraction of the width showing u_left (1 = only u_left)
uniform float u_exposure;
uniform int u_curve;

out vec4 frag_color;

vec4 fetch(sampler2D tex, vec2 uv) {
    ivec2 size = textureSize(tex, 0);
    if (ivec2(u_rect.zw) == size)  // 1:1 pixels: exact texel, no filtering
        return texelFetch(tex, ivec2(gl_FragCoord.xy - u_rect.xy), 0);
    return texture(tex, uv);
}

const vec3 LOST_TRIPS = vec3(1.0, 0.0, 1.0);

void main() {
    vec2 uv = (gl_FragCoord.xy - u_rect.xy) / u_rect.zw;
    bool left = uv.x < u_split;
    vec4 c = left ? fetch(u_left, uv) : fetch(u_right, uv);
    vec3 rgb = left && c.a < 0.5 ? LOST_TRIPS : srgb_encode(tone_map(c.rgb, u_exposure, u_curve));
    float px = (gl_FragCoord.x - u_rect.x) - u_split * u_rect.z;
    if (u_split > 0.0 && u_split < 1.0 && abs(px) < 1.0) rgb = vec3(1.0);  // divider line
    frag_color = vec4(rgb, 1.0);
}
