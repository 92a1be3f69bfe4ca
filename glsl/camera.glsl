// camera.glsl — pinhole camera rays through pixel centres.
// numpy twin: app/maths/camera.py (camera_ray, same name and arguments).
// World space; right-handed camera basis (right, up, forward); u_tan_half_fov = tan(vfov/2).
// gl_FragCoord has its origin at the bottom-left; the renderer flips rows on read-back so the
// image is stored top to bottom (SPEC §2).

uniform vec3 u_cam_pos;
uniform vec3 u_cam_right;
uniform vec3 u_cam_up;
uniform vec3 u_cam_fwd;
uniform float u_tan_half_fov;
uniform vec2 u_resolution;  // full image size in pixels (tiles share it)

void camera_ray(vec2 frag_xy, out vec3 o, out vec3 d) {
    vec2 ndc = 2.0 * frag_xy / u_resolution - 1.0;  // frag_xy is a pixel centre (x + 0.5)
    float aspect = u_resolution.x / u_resolution.y;
    o = u_cam_pos;
    d = normalize(u_cam_fwd + ndc.x * aspect * u_tan_half_fov * u_cam_right + ndc.y * u_tan_half_fov * u_cam_up);
}
