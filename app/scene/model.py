"""Scene files (TOML) -> validated, immutable scene objects.

Every error names the file, the TOML key path, the bad value and what is allowed
(`SceneError`). Unknown keys get a "did you mean". Units: scene units for lengths, 1/units
for sigma, degrees for angles. See scenes/default.toml for a commented example.

Decisions (issue 8):
- Anything the shader cannot represent is refused here, before a GL call: NaN/Inf (TOML has
  `nan`/`inf` literals), integers too large for a float, coordinates beyond +-COORD_MAX (float32
  keeps ~7 digits, and 1e38 overflows), light polygons that are non-planar, non-convex,
  self-intersecting (a star winds around twice while turning one way), degenerate, or that
  float32 rounding of their vertices would distort (a tiny light far from the world origin).
- `|g| >= 1` is refused (HG is singular there). `g` beyond the LTSD table's g_max is accepted
  and clamped by the shader's table lookup, with a `GClampWarning` (see `check_g_range`,
  called by the renderer, which knows the loaded table).
- Image size: [1, MAX_IMAGE_DIM] here; the GL implementation's own limits
  (GL_MAX_TEXTURE_SIZE, GL_MAX_VIEWPORT_DIMS) are checked by `check_image_size` before the
  renderer allocates anything.
- A camera on a light or a surface (within CAMERA_CLEARANCE x (1 + |position|), far below
  anything visible but above float32 rounding) is refused: every ray would start on the
  surface, and whether it hits it at t ~ 0 is decided by rounding (found: a camera on a
  two-sided light's face rendered black in GLSL and fog in the float64 twin).
- Every failure is a `SceneError`; no other exception type escapes `load_scene`/`parse_scene`
  for any input (tests/test_scene_fuzz.py).
"""

from __future__ import annotations

import copy
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from ltsd.scene.checks import _check_camera_clearance, _check_float32, _parse_polygon
from ltsd.scene.limits import (
    ACCURACY_DEFAULTS, AIRLIGHT_SCALES, FORMS, LIGHT_TRANSMITTANCE, MAX_IMAGE_DIM, MAX_LIGHTS, MAX_OBJECTS, MODES,
    N_MAX, NODES, OBJECT_TYPES, PEAK_LOBES, SIZE_MAX, TONE_CURVES
)
from ltsd.scene.validate import _V, SceneError, _show


def scenes_dir() -> Path:
    return Path(str(resources.files("ltsd.scenes")))


def default_scene_path() -> Path:
    return scenes_dir() / "default.toml"


def resolve_scene_path(name) -> Path:
    """A path, or the name of a shipped scene (`halo` -> scenes/halo.toml)."""
    if name is None:
        return default_scene_path()
    p = Path(name)
    if p.is_file():
        return p
    shipped = scenes_dir() / (p.name if p.suffix == ".toml" else p.name + ".toml")
    if shipped.is_file():
        return shipped
    names = ", ".join(sorted(f.stem for f in scenes_dir().glob("*.toml")))
    raise SceneError(f"{name}: no such scene file (shipped scenes: {names})")


# --------------------------------------------------------------------------- validation helpers


# --------------------------------------------------------------------------- scene objects

@dataclass(frozen=True)
class Camera:
    position: np.ndarray
    look_at: np.ndarray
    up: np.ndarray
    fov: float  # vertical, degrees

    def basis(self):
        """(right, up, forward) unit vectors of a right-handed camera looking along forward."""
        f = self.look_at - self.position
        f = f / np.linalg.norm(f)
        r = np.cross(f, self.up)
        r = r / np.linalg.norm(r)
        return r, np.cross(r, f), f


@dataclass(frozen=True)
class Medium:
    sigma_s: np.ndarray
    sigma_a: np.ndarray
    g: float
    box_min: np.ndarray | None = None
    box_max: np.ndarray | None = None
    max_distance: float = 100.0

    @property
    def sigma_t(self) -> np.ndarray:
        return self.sigma_s + self.sigma_a

    @property
    def bounded(self) -> bool:
        return self.box_min is not None


@dataclass(frozen=True)
class Light:
    vertices: np.ndarray  # (n, 3), counter-clockwise seen from the emitting side
    radiance: np.ndarray  # RGB = colour x intensity
    two_sided: bool = False

    @property
    def centroid(self) -> np.ndarray:
        return self.vertices.mean(axis=0)

    @property
    def normal(self) -> np.ndarray:
        E = self.vertices[1:] - self.vertices[0]
        n = np.sum(np.cross(E[:-1], E[1:]), axis=0)
        return n / np.linalg.norm(n)


@dataclass(frozen=True)
class Material:
    albedo: np.ndarray
    roughness: float = 0.5
    f0: np.ndarray = field(default_factory=lambda: np.full(3, 0.04))


@dataclass(frozen=True)
class Object:
    type: str
    params: dict  # type-specific arrays (see glsl/scene.glsl for the packing)
    material: Material


@dataclass(frozen=True)
class Scene:
    camera: Camera
    medium: Medium
    lights: tuple
    objects: tuple
    width: int = 640
    height: int = 360
    N: int = 32
    exposure: float = 0.0
    tone: str = "aces"
    form: str = "affine"
    mode: str = "full"
    nodes: str = ACCURACY_DEFAULTS["nodes"]
    light_T: str = ACCURACY_DEFAULTS["light_T"]
    peak: str = ACCURACY_DEFAULTS["peak"]
    airlight_scale: int = 1
    source: str = "<scene>"
    raw: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def g(self) -> float:
        return self.medium.g

    def with_overrides(self, **kv) -> "Scene":
        """A new scene with dotted-key overrides applied to its TOML data, re-validated.

        Keys: 'render.N', 'medium.g', ... or the shorthands width, height, N, g, exposure,
        tone, form, mode, nodes, light_T, peak."""
        raw = copy.deepcopy(self.raw)
        for key, value in kv.items():
            set_dotted(raw, SHORTHANDS.get(key, key), value, self.source)
        return parse_scene(raw, self.source)


SHORTHANDS = {"width": "render.width", "height": "render.height", "N": "render.N", "g": "medium.g",
              "exposure": "render.exposure", "tone": "render.tone", "form": "render.form", "mode": "render.mode",
              "nodes": "render.nodes", "light_T": "render.light_T", "peak": "render.peak",
              "airlight_scale": "render.airlight_scale"}


def set_dotted(raw: dict, key: str, value, source="<overrides>") -> None:
    """Set raw['a']['b'][2] for key 'a.b.2' (list indices allowed)."""
    parts = key.split(".")
    node = raw
    for i, p in enumerate(parts[:-1]):
        nxt = parts[i + 1]
        if isinstance(node, list):
            try:
                node = node[int(p)]
            except (ValueError, IndexError):
                raise SceneError(f"{source}: {'.'.join(parts[:i + 1])}: no such list element") from None
        elif isinstance(node, dict):
            if p not in node:
                node[p] = [] if nxt.isdigit() else {}
            node = node[p]
        else:
            raise SceneError(f"{source}: {'.'.join(parts[:i])}: is {_show(node)}, not a table, "
                             f"so {key!r} cannot be set")
        if not isinstance(node, (dict, list)):
            raise SceneError(f"{source}: {'.'.join(parts[:i + 1])}: is {_show(node)}, not a table or array, "
                             f"so {key!r} cannot be set")
    last = parts[-1]
    if isinstance(node, list):
        try:
            node[int(last)] = value
        except (ValueError, IndexError):
            raise SceneError(f"{source}: {key}: no such list element") from None
    else:
        node[last] = value


def load_scene(path=None) -> Scene:
    """Read and validate a scene file (a path or a shipped scene's name; None = default)."""
    p = resolve_scene_path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise SceneError(f"{p}: not a UTF-8 text file ({exc.reason})") from None
    except OSError as exc:
        raise SceneError(f"{p}: cannot read ({exc.strerror})") from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{p}: invalid TOML: {exc}") from None
    except RecursionError:  # tomllib recurses into nested arrays / inline tables
        raise SceneError(f"{p}: invalid TOML: arrays or inline tables nested too deeply") from None
    return parse_scene(raw, str(p))


def parse_scene(raw: dict, source: str = "<scene>") -> Scene:
    """Validate TOML data (a dict as tomllib returns it) into a Scene, or raise SceneError."""
    try:
        return _parse_scene(raw, source)
    except RecursionError:  # only pathological nesting (deepcopy of the raw data) gets here
        raise SceneError(f"{source}: data nested too deeply") from None


def _parse_scene(raw: dict, source: str) -> Scene:
    v = _V(source)
    v.table(raw, {"camera": True, "medium": False, "lights": True, "objects": False, "materials": False,
                  "render": False, "title": False, "description": False})
    for k in ("title", "description"):
        if k in raw:
            v.at(k).string(raw[k])
    materials = _parse_materials(raw.get("materials", {}), v.at("materials"))
    camera = _parse_camera(raw["camera"], v.at("camera"))
    medium = _parse_medium(raw.get("medium", {}), v.at("medium"))
    lights_raw = raw["lights"]
    if not isinstance(lights_raw, list):
        v.at("lights").fail("expected an array of tables ([[lights]])")
    if not 1 <= len(lights_raw) <= MAX_LIGHTS:
        v.at("lights").fail(f"{len(lights_raw)} lights; the shader allows 1 to {MAX_LIGHTS}")
    lights = tuple(_parse_light(d, v.at("lights").at(i)) for i, d in enumerate(lights_raw))
    objects_raw = raw.get("objects", [])
    if not isinstance(objects_raw, list):
        v.at("objects").fail("expected an array of tables ([[objects]])")
    if len(objects_raw) > MAX_OBJECTS:
        v.at("objects").fail(f"{len(objects_raw)} objects; the shader allows at most {MAX_OBJECTS}")
    objects = tuple(_parse_object(d, v.at("objects").at(i), materials) for i, d in enumerate(objects_raw))
    _check_camera_clearance(camera, lights, objects, v.at("camera").at("position"))
    r = raw.get("render", {})
    rv = v.at("render")
    rv.table(r, {"width": False, "height": False, "N": False, "exposure": False, "tone": False,
                 "form": False, "mode": False, "nodes": False, "light_T": False, "peak": False,
                 "airlight_scale": False})
    return Scene(
        camera=camera, medium=medium, lights=lights, objects=objects,
        width=rv.at("width").integer(r.get("width", 640), 1, MAX_IMAGE_DIM),
        height=rv.at("height").integer(r.get("height", 360), 1, MAX_IMAGE_DIM),
        N=rv.at("N").integer(r.get("N", 32), 1, N_MAX),
        exposure=rv.at("exposure").number(r.get("exposure", 0.0), -30, 30),
        tone=rv.at("tone").choice(r.get("tone", "aces"), TONE_CURVES),
        form=rv.at("form").choice(r.get("form", "affine"), FORMS),
        mode=rv.at("mode").choice(r.get("mode", "full"), MODES),
        nodes=rv.at("nodes").choice(r.get("nodes", ACCURACY_DEFAULTS["nodes"]), NODES),
        light_T=rv.at("light_T").choice(r.get("light_T", ACCURACY_DEFAULTS["light_T"]), LIGHT_TRANSMITTANCE),
        peak=rv.at("peak").choice(r.get("peak", ACCURACY_DEFAULTS["peak"]), PEAK_LOBES),
        airlight_scale=_airlight_scale(r.get("airlight_scale", 1), rv.at("airlight_scale")),
        source=source, raw=copy.deepcopy(raw),
    )


def _airlight_scale(x, v: _V) -> int:
    if isinstance(x, bool) or not isinstance(x, int) or x not in AIRLIGHT_SCALES:
        v.fail(f"{_show(x)} is not allowed; choose one of {', '.join(map(str, AIRLIGHT_SCALES))}")
    return x


def _parse_camera(d, v: _V) -> Camera:
    v.table(d, {"position": True, "look_at": True, "up": False, "fov": False})
    pos = v.at("position").point(d["position"])
    at = v.at("look_at").point(d["look_at"])
    if np.linalg.norm(at - pos) <= 1e-6 * max(1.0, np.abs(pos).max()):
        v.at("look_at").fail(f"{at.tolist()} must differ from camera.position {pos.tolist()} "
                             "(by more than 1e-6 of its magnitude)")
    up = v.at("up").unit(d.get("up", [0.0, 1.0, 0.0]))
    f = (at - pos) / np.linalg.norm(at - pos)
    if np.linalg.norm(np.cross(f, up)) < 1e-6:
        v.at("up").fail("must not be parallel to the viewing direction")
    fov = v.at("fov").number(d.get("fov", 45.0), 0.0, 179.0, lo_open=True)
    return Camera(pos, at, up, fov)


def _parse_medium(d, v: _V) -> Medium:
    v.table(d, {"sigma_s": False, "sigma_a": False, "g": False, "box": False, "max_distance": False,
                "color": False, "density": False})
    if "density" in d or "color" in d:  # colour + density shorthand for sigma_s
        if "sigma_s" in d:
            v.at("sigma_s").fail("give either sigma_s or color + density, not both")
        col = v.at("color").vec3(d.get("color", [1.0, 1.0, 1.0]), 0.0, 1e6, scalar_ok=True)
        sigma_s = col * v.at("density").number(d.get("density", 0.0), 0.0, 1e6)
    else:
        sigma_s = v.at("sigma_s").vec3(d.get("sigma_s", 0.0), 0.0, 1e6, scalar_ok=True)
    sigma_a = v.at("sigma_a").vec3(d.get("sigma_a", 0.0), 0.0, 1e6, scalar_ok=True)
    g = v.at("g").number(d.get("g", 0.0), -1.0, 1.0, lo_open=True, hi_open=True)
    box_min = box_max = None
    if "box" in d:
        bv = v.at("box")
        bv.table(d["box"], {"min": True, "max": True})
        box_min, box_max = bv.at("min").point(d["box"]["min"]), bv.at("max").point(d["box"]["max"])
        if np.any(box_max <= box_min):
            bv.at("max").fail(f"must exceed box.min in every component ({box_min.tolist()} vs {box_max.tolist()})")
    max_distance = v.at("max_distance").number(d.get("max_distance", 100.0), 0.0, 1e7, lo_open=True)
    return Medium(sigma_s, sigma_a, g, box_min, box_max, max_distance)


def _rect_vertices(center, size, normal, up, v: _V) -> np.ndarray:
    """Rectangle corners, counter-clockwise seen from the side `normal` points to."""
    vv = up - np.dot(up, normal) * normal
    if np.linalg.norm(vv) < 1e-6:
        vv = np.array([0.0, 0.0, 1.0]) if abs(normal[1]) > 0.9 else np.array([0.0, 1.0, 0.0])
        vv = vv - np.dot(vv, normal) * normal
    vv = vv / np.linalg.norm(vv)
    u = np.cross(vv, normal)  # (u, vv, normal) right-handed
    hu, hv = 0.5 * size[0] * u, 0.5 * size[1] * vv
    return np.array([center - hu - hv, center + hu - hv, center + hu + hv, center - hu + hv])


def _parse_rect(d, v: _V):
    center = v.at("center").point(d["center"])
    size = d["size"]
    if not isinstance(size, list) or len(size) != 2:
        v.at("size").fail(f"expected [width, height], got {_show(size)}")
    size = np.array([v.at("size").at(i).number(s, 0.0, SIZE_MAX, lo_open=True) for i, s in enumerate(size)])
    normal = v.at("normal").unit(d["normal"])
    up = v.at("up").unit(d.get("up", [0.0, 1.0, 0.0]))
    return center, size, normal, up


def _parse_light(d, v: _V) -> Light:
    v.table(d, {"vertices": False, "rect": False, "color": False, "intensity": False, "two_sided": False})
    if ("vertices" in d) == ("rect" in d):
        v.fail("give exactly one of 'vertices' (a convex polygon) or 'rect' (centre/size/normal)")
    if "rect" in d:
        rv = v.at("rect")
        rv.table(d["rect"], {"center": True, "size": True, "normal": True, "up": False})
        verts = _rect_vertices(*_parse_rect(d["rect"], rv), rv)
        _check_float32(verts, rv)
    else:
        verts = _parse_polygon(d["vertices"], v.at("vertices"))
    color = v.at("color").vec3(d.get("color", [1.0, 1.0, 1.0]), 0.0, 1e9, scalar_ok=True)
    intensity = v.at("intensity").number(d.get("intensity", 1.0), 0.0, 1e9)
    return Light(verts, color * intensity, v.at("two_sided").boolean(d.get("two_sided", False)))


def _parse_material(d, v: _V) -> Material:
    v.table(d, {"albedo": False, "roughness": False, "f0": False})
    return Material(
        albedo=v.at("albedo").vec3(d.get("albedo", 0.5), 0.0, 1.0, scalar_ok=True),
        roughness=v.at("roughness").number(d.get("roughness", 0.5), 0.0, 1.0),
        f0=v.at("f0").vec3(d.get("f0", 0.04), 0.0, 1.0, scalar_ok=True),
    )


def _parse_materials(d, v: _V) -> dict:
    if not isinstance(d, dict):
        v.fail("expected a table of named materials")
    return {k: _parse_material(m, v.at(k)) for k, m in d.items()}


def _euler_matrix(deg) -> np.ndarray:
    rx, ry, rz = np.radians(deg)
    cx, sx, cy, sy, cz, sz = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry), np.cos(rz), np.sin(rz)
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def _parse_object(d, v: _V, materials: dict) -> Object:
    if not isinstance(d, dict):
        v.fail(f"expected a table, got {_show(d)}")
    t = v.at("type").choice(v.required(d, "type"), OBJECT_TYPES)
    common = {"type": True, "material": False}
    if "material" in d and isinstance(d["material"], str):
        if d["material"] not in materials:
            v.at("material").fail(f"no material named {d['material']!r}; defined: {', '.join(materials) or 'none'}")
        mat = materials[d["material"]]
    else:
        mat = _parse_material(d.get("material", {}), v.at("material"))
    if t == "plane":
        v.table(d, {**common, "normal": True, "point": False})
        n = v.at("normal").unit(d["normal"])
        p = v.at("point").point(d.get("point", [0.0, 0.0, 0.0]))
        params = {"normal": n, "offset": float(np.dot(n, p))}
    elif t == "rectangle":
        v.table(d, {**common, "center": True, "size": True, "normal": True, "up": False})
        verts = _rect_vertices(*_parse_rect(d, v), v)
        params = {"center": verts.mean(0), "u": 0.5 * (verts[1] - verts[0]), "v": 0.5 * (verts[3] - verts[0])}
    elif t == "box":
        v.table(d, {**common, "center": False, "size": False, "rotation": False, "min": False, "max": False})
        if "min" in d or "max" in d:
            if "center" in d or "size" in d or "rotation" in d:
                v.fail("give either min/max (axis-aligned) or center/size[/rotation], not both")
            lo, hi = v.at("min").point(v.required(d, "min")), v.at("max").point(v.required(d, "max"))
            if np.any(hi <= lo):
                v.at("max").fail("must exceed min in every component")
            center, half, R = 0.5 * (lo + hi), 0.5 * (hi - lo), np.eye(3)
        else:
            center = v.at("center").point(d.get("center", [0.0, 0.0, 0.0]))
            half = 0.5 * v.at("size").vec3(d.get("size", [1.0, 1.0, 1.0]), 0.0, SIZE_MAX)
            if np.any(half <= 0):
                v.at("size").fail("every component must be > 0")
            R = _euler_matrix(v.at("rotation").vec3(d.get("rotation", [0.0, 0.0, 0.0]), -3600.0, 3600.0))
        params = {"center": center, "axes": R.T * half[:, None]}  # rows: half-extent vectors
    else:  # sphere
        v.table(d, {**common, "center": True, "radius": True})
        params = {"center": v.at("center").point(d["center"]),
                  "radius": v.at("radius").number(d["radius"], 0.0, SIZE_MAX, lo_open=True)}
    return Object(t, params, mat)


def accuracy_options(scene: Scene, nodes=None, light_T=None, peak=None) -> tuple[str, str, str]:
    """The accuracy switches: explicit values, else the scene's (render.nodes, .light_T, .peak)."""
    return (scene.nodes if nodes is None else nodes, scene.light_T if light_T is None else light_T,
            scene.peak if peak is None else peak)


def uses_peak_table(scene: Scene, peak: str) -> bool:
    """The two-lobe peak table replaces the shipped one for the affine form only."""
    return peak == "two" and scene.form == "affine"
