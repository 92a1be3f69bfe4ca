// tonemap.glsl — GLSL twin of ltsd.image.tone_map + srgb_encode (app/image.py), for the viewer's
// display blit. Curves are indexed as ltsd.image.TONE_CURVES: 0 linear (clip), 1 reinhard,
// 2 aces (Narkowicz). exposure in stops. tests/viewer/test_viewer.py checks it against image.to_png8.

vec3 tone_map(vec3 c, float exposure, int curve) {
    // clamped at 1e6, where every curve has saturated (keeps x*x finite in float32)
    vec3 x = min(max(c, vec3(0.0)) * exp2(exposure), vec3(1e6));
    vec3 y;
    if (curve == 0) y = x;
    else if (curve == 1) y = x / (1.0 + x);
    else y = (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14);
    return clamp(y, 0.0, 1.0);
}

vec3 srgb_encode(vec3 y) {
    vec3 lo = 12.92 * y;
    vec3 hi = 1.055 * pow(y, vec3(1.0 / 2.4)) - 0.055;
    return mix(hi, lo, vec3(lessThanEqual(y, vec3(0.0031308))));
}
