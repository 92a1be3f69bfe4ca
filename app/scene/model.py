"""Scene files (TOML) -> validated, immutable scene objects.

The format, its checks and its defaults are the pydantic models of ltsd.scene.schema; this module
reads the file, validates it there and converts the result into the frozen dataclasses below,
which the renderer and everything else use. Every error names the file, the TOML key path, the
bad value and what is allowed (`SceneError`, worded by ltsd.scene.validate). Unknown keys get a
"did you mean". Units: scene units for lengths, 1/units for sigma, degrees for angles. See
scenes/default.toml for a commented example, and `ltsd schema` for the format as a JSON Schema.

Decisions (issue 8):
- Anything the shader cannot represent is refused here, before a GL call: NaN/Inf (TOML has
  `nan`/`inf` literals), integers too large for a float, coordinates beyond +-COORD_MAX (float32
  keeps ~7 digits, and 1e38 overflows), light polygons that are non-planar, non-convex,
  self-intersecting (a star winds around twice while turning one way), degenerate, or that
  float32 rounding of their vertices would distort (a tiny light far from the world origin);
  rectangles and boxes whose half-extents underflow when the shader squares them in float32.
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
- Every failure is a `SceneError`; no other exception type (pydantic's ValidationError
  included) escapes `load_scene`/`parse_scene` for any input (tests/scene/test_scene_fuzz.py).
"""

from __future__ import annotations

import copy
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
from pydantic import ValidationError

from ltsd.scene.limits import ACCURACY_DEFAULTS
from ltsd.scene.schema import LightTable, MaterialTable, MediumTable, SceneFile
from ltsd.scene.validate import SceneError, scene_error, show_value


def scenes_dir() -> Path:
    return Path(str(resources.files("ltsd.scenes")))


def shipped_scenes() -> list[str]:
    """The shipped scenes' names (the files in scenes/), sorted: the one list every command uses."""
    return sorted(p.stem for p in scenes_dir().glob("*.toml"))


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
    names = ", ".join(shipped_scenes())
    raise SceneError(f"{name}: no such scene file (shipped scenes: {names})")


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
    shadows: str = "none"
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
              "airlight_scale": "render.airlight_scale", "shadows": "render.shadows"}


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
            raise SceneError(f"{source}: {'.'.join(parts[:i])}: is {show_value(node)}, not a table, "
                             f"so {key!r} cannot be set")
        if not isinstance(node, (dict, list)):
            raise SceneError(f"{source}: {'.'.join(parts[:i + 1])}: is {show_value(node)}, not a table or array, "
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
        try:
            validated = SceneFile.model_validate(raw)
        except ValidationError as exc:
            raise scene_error(exc, SceneFile, raw, source) from None
        return _to_scene(validated, source, raw)
    except RecursionError:  # pathological nesting, should anything still recurse into the raw data
        raise SceneError(f"{source}: data nested too deeply") from None


def _to_scene(f: SceneFile, source: str, raw: dict) -> Scene:
    """The validated file as the immutable Scene (a named material is one Material, shared)."""
    named = {name: _material(m) for name, m in f.materials.items()}
    c, r = f.camera, f.render
    return Scene(
        camera=Camera(np.array(c.position), np.array(c.look_at), np.array(c.up), c.fov),
        medium=_medium(f.medium),
        lights=tuple(_light(L) for L in f.lights),
        objects=tuple(Object(o.type, o.params, _object_material(o.material, named)) for o in f.objects),
        width=r.width, height=r.height, N=r.N, exposure=r.exposure, tone=r.tone, form=r.form, mode=r.mode,
        nodes=r.nodes, light_T=r.light_T, peak=r.peak, airlight_scale=r.airlight_scale,
        shadows=r.shadows, source=source, raw=copy.deepcopy(raw),
    )


def _object_material(m: str | MaterialTable, named: dict) -> Material:
    """An object's material: by name (defined: the schema checked it) or inline."""
    return named[m] if isinstance(m, str) else _material(m)


def _medium(m: MediumTable) -> Medium:
    box_min, box_max = (None, None) if m.box is None else (np.array(m.box.min), np.array(m.box.max))
    return Medium(m.scattering, np.array(m.sigma_a), m.g, box_min, box_max, m.max_distance)


def _light(L: LightTable) -> Light:
    return Light(L.polygon, np.array(L.color) * L.intensity, L.two_sided)


def _material(m: MaterialTable) -> Material:
    return Material(albedo=np.array(m.albedo), roughness=m.roughness, f0=np.array(m.f0))


def accuracy_options(scene: Scene, nodes=None, light_T=None, peak=None) -> tuple[str, str, str]:
    """The accuracy switches: explicit values, else the scene's (render.nodes, .light_T, .peak)."""
    return (scene.nodes if nodes is None else nodes, scene.light_T if light_T is None else light_T,
            scene.peak if peak is None else peak)


def uses_peak_table(scene: Scene, peak: str) -> bool:
    """The two-lobe peak table replaces the shipped one for the affine form only."""
    return peak == "two" and scene.form == "affine"
