"""Generator of tests/bad_scenes/*.toml: run it to (re)write them; the tests read the files.

Each file says why it is bad and, on `# expect:` lines, the words its error message must hold
(tests/scene/test_bad_scenes.py). Edit a case here, rerun, and commit the files."""
from pathlib import Path

CAMERA = """[camera]
position = [0.0, 1.0, 5.0]
look_at = [0.0, 1.0, 0.0]
"""
MEDIUM = """[medium]
sigma_s = 0.1
g = 0.5
"""
RENDER = """[render]
width = 16
height = 9
N = 4
"""
LIGHT = """[[lights]]
rect = { center = [0.0, 2.0, 0.0], size = [1.0, 1.0], normal = [0.0, -1.0, 0.0] }
intensity = 5.0
"""
OBJECT = """[[objects]]
type = "plane"
normal = [0.0, 1.0, 0.0]
"""
BASE = dict(camera=CAMERA, medium=MEDIUM, render=RENDER, lights=LIGHT, objects=OBJECT)


def scene(**parts):
    d = {**BASE, **parts}
    return "\n".join(v for v in (d["camera"], d["medium"], d["render"], d["lights"], d["objects"]) if v)


def poly(verts, extra=""):
    vs = ", ".join("[" + ", ".join(repr(float(c)) for c in v) + "]" for v in verts)
    return f"[[lights]]\nvertices = [{vs}]\nintensity = 5.0\n{extra}"


CASES = {
    # name: (why, expected substrings, text)
    "unknown_key_typo": ("a typo'd key", ["medium.sigma_z", "did you mean 'sigma_s'", "allowed keys"],
                         scene(medium="[medium]\nsigma_z = 0.1\n")),
    "unknown_top_level_table": ("a typo'd table name", ["camra", "did you mean 'camera'"],
                                scene(camera=CAMERA.replace("[camera]", "[camra]"))),
    "fov_wrong_type": ("a string where a number belongs", ["camera.fov", "'wide'", "expected a number", "allowed (0, 179]"],
                       scene(camera=CAMERA + 'fov = "wide"\n')),
    "fov_out_of_range": ("fov beyond 179 degrees", ["camera.fov", "200", "allowed (0, 179]"],
                         scene(camera=CAMERA + "fov = 200.0\n")),
    "fov_huge_integer": ("an integer too large for a float", ["camera.fov", "too large", "allowed (0, 179]"],
                         scene(camera=CAMERA + "fov = 1" + "0" * 400 + "\n")),
    "missing_camera_position": ("a required key left out", ["camera.position", "missing required key", "look_at, position"],
                                scene(camera="[camera]\nlook_at = [0.0, 1.0, 0.0]\n")),
    "missing_lights": ("no lights at all", ["lights", "missing required key", "camera, lights"], scene(lights="")),
    "lights_not_array": ("lights as a number", ["lights", "expected an array of tables"],
                         "lights = 3\n" + scene(lights="")),
    "sigma_s_negative": ("negative scattering", ["medium.sigma_s", "-0.1", "allowed [0, 1e+06]"],
                         scene(medium="[medium]\nsigma_s = -0.1\n")),
    "sigma_a_negative_component": ("one negative RGB component", ["medium.sigma_a[1]", "-0.2", "allowed [0, 1e+06]"],
                                   scene(medium="[medium]\nsigma_s = 0.1\nsigma_a = [0.1, -0.2, 0.1]\n")),
    "sigma_s_inf": ("TOML's inf literal", ["medium.sigma_s", "inf", "finite", "allowed [0, 1e+06]"],
                    scene(medium="[medium]\nsigma_s = inf\n")),
    "g_one": ("g = 1 (HG is singular)", ["medium.g", "1 is out of range", "allowed (-1, 1)"],
              scene(medium="[medium]\nsigma_s = 0.1\ng = 1.0\n")),
    "g_minus_one": ("g = -1", ["medium.g", "-1 is out of range", "allowed (-1, 1)"],
                    scene(medium="[medium]\nsigma_s = 0.1\ng = -1\n")),
    "g_nan": ("TOML's nan literal", ["medium.g", "nan", "finite", "allowed (-1, 1)"],
              scene(medium="[medium]\nsigma_s = 0.1\ng = nan\n")),
    "max_distance_zero": ("rays that integrate nothing", ["medium.max_distance", "0 is out of range", "allowed (0, 1e+07]"],
                          scene(medium=MEDIUM + "max_distance = 0.0\n")),
    "medium_box_inverted": ("box max below min", ["medium.box.max", "must exceed box.min"],
                            scene(medium=MEDIUM + "box = { min = [0.0, 0.0, 0.0], max = [1.0, -1.0, 1.0] }\n")),
    "medium_sigma_and_density": ("two spellings of sigma_s", ["medium.sigma_s", "either sigma_s or color + density"],
                                 scene(medium="[medium]\nsigma_s = 0.1\ndensity = 0.2\n")),
    "camera_position_nan": ("nan in a vector", ["camera.position[1]", "nan", "finite"],
                            scene(camera="[camera]\nposition = [0.0, nan, 5.0]\nlook_at = [0.0, 1.0, 0.0]\n")),
    "camera_position_too_far": ("a coordinate float32 cannot hold meaningfully", ["camera.position[0]", "1e+30", "allowed [-1e+06, 1e+06]"],
                                scene(camera="[camera]\nposition = [1e30, 1.0, 5.0]\nlook_at = [0.0, 1.0, 0.0]\n")),
    "camera_look_at_equals_position": ("no viewing direction", ["camera.look_at", "must differ from camera.position"],
                                       scene(camera="[camera]\nposition = [0.0, 1.0, 5.0]\nlook_at = [0.0, 1.0, 5.0]\n")),
    "camera_up_parallel": ("up along the view", ["camera.up", "must not be parallel"],
                           scene(camera="[camera]\nposition = [0.0, 5.0, 0.0]\nlook_at = [0.0, 0.0, 0.0]\n")),
    "camera_on_light": ("a camera on a light's face", ["camera.position", "lies on lights[0]", "allowed: at least"],
                        scene(camera="[camera]\nposition = [0.2, 2.0, 0.1]\nlook_at = [0.0, 1.0, 5.0]\n")),
    "camera_on_light_edge": ("a camera on a light's edge", ["camera.position", "lies on lights[0]", "allowed: at least"],
                             scene(camera="[camera]\nposition = [0.5, 2.0, 0.0]\nlook_at = [0.0, 1.0, 5.0]\n")),
    "camera_on_floor": ("a camera on the floor plane", ["camera.position", "lies on objects[0]", "surface of a plane"],
                        scene(camera="[camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 1.0, 0.0]\n")),
    "camera_on_sphere": ("a camera on a sphere's surface", ["camera.position", "lies on objects[0]", "surface of a sphere"],
                         scene(camera="[camera]\nposition = [0.0, 1.0, 3.0]\nlook_at = [0.0, 1.0, 0.0]\n",
                               objects='[[objects]]\ntype = "sphere"\ncenter = [0.0, 1.0, 2.0]\nradius = 1.0\n')),
    "N_zero": ("no quadrature intervals", ["render.N", "0 is out of range", "allowed [1, 1024]"],
               scene(render="[render]\nwidth = 16\nheight = 9\nN = 0\n")),
    "N_too_large": ("beyond N_max", ["render.N", "5000", "allowed [1, 1024]"],
                    scene(render="[render]\nwidth = 16\nheight = 9\nN = 5000\n")),
    "N_float": ("a fractional N", ["render.N", "expected an integer, got 4.5; allowed [1, 1024]"],
                scene(render="[render]\nwidth = 16\nheight = 9\nN = 4.5\n")),
    "width_negative": ("a negative image size", ["render.width", "-16", "allowed [1, 65536]"],
                       scene(render="[render]\nwidth = -16\nheight = 9\n")),
    "width_beyond_gl_limit": ("an image larger than the GL implementation allows",
                              ["render.width", "20000", "GL_MAX_TEXTURE_SIZE", "GL_MAX_VIEWPORT_DIMS", "allowed [1, "],
                              scene(render="[render]\nwidth = 20000\nheight = 9\nN = 1\n")),
    "airlight_scale_string": ("an integer choice given as a string (no 'did you mean' of the same digits)",
                              ["render.airlight_scale", "'2' is not allowed; choose one of 1, 2, 4"],
                              scene(render=RENDER + 'airlight_scale = "2"\n')),
    "airlight_scale_huge": ("an integer choice beyond any machine integer", ["render.airlight_scale", "10000",
                                                                             "is not allowed; choose one of 1, 2, 4"],
                            scene(render=RENDER + "airlight_scale = 1" + "0" * 100 + "\n")),
    "tone_unknown": ("an unknown tone curve", ["render.tone", "'filmic'", "choose one of linear, reinhard, aces"],
                     scene(render=RENDER + 'tone = "filmic"\n')),
    "form_typo": ("a typo'd choice", ["render.form", "'affline'", "did you mean 'affine'", "choose one of affine, paper"],
                  scene(render=RENDER + 'form = "affline"\n')),
    "mode_wrong_type": ("a number where a name belongs", ["render.mode", "1", "choose one of full, airlight, surface"],
                        scene(render=RENDER + "mode = 1\n")),
    "too_many_lights": ("more lights than the shader holds", ["lights", "9 lights", "allows 1 to 8"],
                        scene(lights="\n".join([LIGHT] * 9))),
    "too_many_objects": ("more objects than the shader holds", ["objects", "33 objects", "at most 32"],
                         scene(objects="\n".join([OBJECT] * 33))),
    "light_nonplanar": ("a quad with a lifted corner", ["lights[0].vertices", "not planar", "allowed 1e-4"],
                        scene(lights=poly([[-1, 2, -1], [1, 2, -1], [1, 2.2, 1], [-1, 2, 1]]))),
    "light_nonconvex": ("an arrow-head quad", ["lights[0].vertices", "not convex", "vertex"],
                        scene(lights=poly([[0, 2, 0], [1, 2, -1], [0.2, 2, 0], [1, 2, 1]][::-1]))),
    "light_bowtie": ("a self-intersecting quad", ["lights[0].vertices", "self-intersecting"],
                     scene(lights=poly([[-1, 2, -1], [1, 2, 1], [1, 2, -1], [-1, 2, 1]]))),
    "light_bowtie_asymmetric": ("a self-intersecting quad whose halves differ in size", ["lights[0].vertices", "not convex", "vertex"],
                                scene(lights=poly([[-1, 2, -1], [2, 2, 2], [2, 2, -1], [-1, 2, 1]]))),
    "light_pentagram": ("a star: turns one way yet winds twice", ["lights[0].vertices", "self-intersecting", "winds around 2 times", "allowed 1"],
                        scene(lights=poly([[0.0, 2.0, 1.0], [0.5878, 2.0, -0.809], [-0.9511, 2.0, 0.309],
                                           [0.9511, 2.0, 0.309], [-0.5878, 2.0, -0.809]][::-1]))),
    "light_collinear": ("vertices on one line", ["lights[0].vertices", "zero area", "collinear"],
                        scene(lights=poly([[0, 2, 0], [1, 2, 0], [2, 2, 0]]))),
    "light_repeated_vertex": ("a zero-length edge", ["lights[0].vertices[1]", "repeated vertex"],
                              scene(lights=poly([[-1, 2, 1], [1, 2, 1], [1, 2, 1], [1, 2, -1], [-1, 2, -1]]))),
    "light_tiny_triangle": ("a triangle of size 1e-150 (its shape tests are scale-invariant; float32 refuses it)",
                            ["lights[0].vertices", "too small for float32", "allowed 0.1%"],
                            scene(lights=poly([[0, 5, 0], [1e-150, 5, 0], [0, 5, 1e-150]]))),
    "light_too_many_vertices": ("beyond the shader's polygon size", ["lights[0].vertices", "3 to 8 vertices"],
                                scene(lights=poly([[__import__('math').cos(a), 2.0, __import__('math').sin(a)]
                                                   for a in [k * 0.698 for k in range(9)]]))),
    "light_vertex_inf": ("inf in a vertex", ["lights[0].vertices[2][0]", "inf", "finite"],
                        "\n".join([CAMERA, MEDIUM, RENDER, "[[lights]]\nvertices = [[0.0, 2.0, 0.0], [1.0, 2.0, 0.0], [inf, 2.0, 1.0]]\n"])),
    "light_rect_and_vertices": ("two shapes for one light", ["lights[0]", "exactly one of 'vertices'"],
                                scene(lights=LIGHT + "vertices = [[0.0, 2.0, 0.0], [1.0, 2.0, 0.0], [1.0, 2.0, 1.0]]\n")),
    "light_rect_zero_size": ("a rectangle of zero width", ["lights[0].rect.size[0]", "0 is out of range", "allowed (0, 1e+06]"],
                             scene(lights="[[lights]]\nrect = { center = [0.0, 2.0, 0.0], size = [0.0, 1.0], normal = [0.0, -1.0, 0.0] }\n")),
    "light_rect_zero_normal": ("no emitting direction", ["lights[0].rect.normal", "direction must be non-zero"],
                               scene(lights="[[lights]]\nrect = { center = [0.0, 2.0, 0.0], size = [1.0, 1.0], normal = [0.0, 0.0, 0.0] }\n")),
    "light_tiny_far_from_origin": ("a light float32 rounding would collapse", ["lights[0].rect", "too small for float32", "allowed 0.1%"],
                                   scene(lights="[[lights]]\nrect = { center = [100000.0, 2.0, 0.0], size = [1e-4, 1e-4], normal = [0.0, -1.0, 0.0] }\n")),
    "light_rect_underflow": ("a rectangle light whose area underflows to 0", ["lights[0].rect", "area underflows to 0"],
                             scene(lights="[[lights]]\nrect = { center = [0.0, 2.0, 0.0], size = [1e-200, 1e-200], normal = [0.0, -1.0, 0.0] }\n")),
    "light_two_sided_string": ("a string for a flag", ["lights[0].two_sided", "expected true or false", "'yes'"],
                               scene(lights=LIGHT + 'two_sided = "yes"\n')),
    "light_intensity_negative": ("negative emission", ["lights[0].intensity", "-5", "allowed [0, 1e+09]"],
                                 scene(lights=LIGHT.replace("intensity = 5.0", "intensity = -5.0"))),
    "object_unknown_type": ("a primitive the shader lacks", ["objects[0].type", "'cylinder'", "choose one of plane, rectangle, box, sphere"],
                            scene(objects='[[objects]]\ntype = "cylinder"\n')),
    "object_missing_type": ("an object without a type", ["objects[0].type", "missing required key"],
                            scene(objects="[[objects]]\nnormal = [0.0, 1.0, 0.0]\n")),
    "sphere_negative_radius": ("a negative radius", ["objects[0].radius", "-1 is out of range", "allowed (0, 1e+06]"],
                               scene(objects='[[objects]]\ntype = "sphere"\ncenter = [0.0, 0.0, 0.0]\nradius = -1.0\n')),
    "box_min_without_max": ("half an axis-aligned box", ["objects[0].max", "missing required key"],
                            scene(objects='[[objects]]\ntype = "box"\nmin = [0.0, 0.0, 0.0]\n')),
    "box_size_zero": ("a box of zero width", ["objects[0].size[0]", "0 is out of range", "allowed (0, 1e+06]"],
                      scene(objects='[[objects]]\ntype = "box"\nsize = [0.0, 1.0, 1.0]\n')),
    "box_size_underflow": ("a box too thin for the shader's float32", ["objects[0].size", "half-extent of 5e-321",
                                                                       "allowed sizes of at least 2.17e-19"],
                           scene(objects='[[objects]]\ntype = "box"\nsize = [1e-320, 1.0, 1.0]\n')),
    "box_object_inverted": ("an object box with max below min", ["objects[0].max", "must exceed min in every component"],
                            scene(objects='[[objects]]\ntype = "box"\nmin = [0.0, 0.0, 0.0]\nmax = [1.0, 1.0, -1.0]\n')),
    "rectangle_too_small": ("a rectangle object too small for the shader's float32",
                            ["objects[0].size", "[1e-300, 1e-300] is too small", "allowed sizes of at least 2.17e-19"],
                            scene(objects='[[objects]]\ntype = "rectangle"\ncenter = [0.0, 0.0, 0.0]\nsize = [1e-300, 1e-300]\n'
                                          'normal = [0.0, 1.0, 0.0]\n')),
    "box_rotation_nan": ("nan in a rotation", ["objects[0].rotation[2]", "nan", "finite"],
                        scene(objects='[[objects]]\ntype = "box"\nrotation = [0.0, 30.0, nan]\n')),
    "material_undefined": ("a reference to a material that does not exist", ["objects[0].material", "no material named 'steel'", "defined: none"],
                           scene(objects=OBJECT + 'material = "steel"\n')),
    "material_albedo_above_one": ("albedo > 1", ["materials.floor.albedo", "1.5", "allowed [0, 1]"],
                                  scene(objects=OBJECT + 'material = "floor"\n') + "\n[materials.floor]\nalbedo = 1.5\n"),
    "materials_not_table": ("materials as a number", ["materials", "expected a table"],
                            "materials = 3\n" + scene()),
    "title_not_string": ("a title that is not text", ["title", "expected a string", "3"], "title = 3\n" + scene()),
    "toml_syntax_error": ("unbalanced brackets", ["invalid TOML", "line"], scene().replace("look_at = [0.0, 1.0, 0.0]", "look_at = [0.0, 1.0, 0.0")),
    "toml_duplicate_key": ("a key given twice", ["invalid TOML", "line"], scene(camera=CAMERA + "fov = 40.0\nfov = 50.0\n")),
    "toml_nested_too_deeply": ("pathological nesting (Python's recursion limit)", ["invalid TOML", "nested too deeply"],
                               "title = " + "[" * 2000 + "]" * 2000 + "\n" + scene()),
}

out = Path(__file__).parent
for name, (why, expect, text) in CASES.items():
    head = f"# Bad scene: {why}.\n" + "".join(f"# expect: {e}\n" for e in expect)
    (out / f"{name}.toml").write_text(head + "\n" + text)
# not UTF-8: a Latin-1 byte in a comment
(out / "not_utf8.toml").write_bytes(b"# Bad scene: a file in Latin-1, not UTF-8.\n# expect: not a UTF-8 text file\n\n# caf\xe9\n" + scene().encode())
print(len(CASES) + 1, "files")
