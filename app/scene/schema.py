"""The scene file format (TOML) as pydantic models: types, ranges, defaults, choices, unknown and
missing keys, and the domain checks as validators (ltsd.scene.checks). `SceneFile` validates
what tomllib returns; ltsd.scene.model turns it into the immutable Scene. `scene_json_schema()`
is the same format as a JSON Schema, for editors (`ltsd schema`).

Strict, as the loader always was: 1 is a number but "1" and true are not, and 4.0 is not an
integer. Defaults are validated too, so a default written as one number (albedo = 0.5) is
expanded like a value in the file. Messages: ltsd.scene.validate rebuilds them from these
annotations (the bounds, the choices, `Expected`)."""

from __future__ import annotations

import math
from functools import cached_property
from typing import Annotated, Literal, Union

import annotated_types as at
import numpy as np
from pydantic import (
    AfterValidator, BaseModel, BeforeValidator, ConfigDict, Discriminator, Field, Tag, WrapValidator, model_validator
)
from pydantic.json_schema import GenerateJsonSchema

from ltsd.scene.checks import check_camera_clearance, check_float32, check_half_extents, check_ordered, check_polygon
from ltsd.scene.geometry import euler_matrix, rect_vertices, unit
from ltsd.scene.limits import (
    ACCURACY_DEFAULTS, AIRLIGHT_SCALES, COORD_MAX, SHADOWS, FORMS, LIGHT_TRANSMITTANCE, MAX_IMAGE_DIM, MAX_LIGHT_VERTS,
    MAX_LIGHTS, MAX_OBJECTS, MODES, N_MAX, NODES, OBJECT_TYPES, PEAK_LOBES, SIZE_MAX, TONE_CURVES
)
from ltsd.scene.validate import DomainError, Expected, choice_message, show_value

# --------------------------------------------------------------------------- value types


def Number(lo=-math.inf, hi=math.inf, *, lo_open=False, hi_open=False):
    """A finite float (an integer is accepted) in [lo, hi]; `lo_open`/`hi_open` exclude a bound."""
    bounds = []
    if math.isfinite(lo):
        bounds.append(at.Gt(float(lo)) if lo_open else at.Ge(float(lo)))
    if math.isfinite(hi):
        bounds.append(at.Lt(float(hi)) if hi_open else at.Le(float(hi)))
    return Annotated[float, *bounds] if bounds else float


def Integer(lo: int, hi: int):
    return Annotated[int, at.Ge(lo), at.Le(hi)]


def Triple(lo=-math.inf, hi=math.inf, *, lo_open=False):
    """[x, y, z]."""
    return Annotated[list[Number(lo, hi, lo_open=lo_open)], at.MinLen(3), at.MaxLen(3), Expected("a list of 3 numbers")]


def _one_for_all(x):
    return [x, x, x] if isinstance(x, (int, float)) and not isinstance(x, bool) else x


class _OrOneNumber:
    """JSON Schema of an [x, x, x] array that one number may stand for: both spellings."""

    def __get_pydantic_json_schema__(self, schema, handler):
        array = handler(schema)
        return {"anyOf": [array["items"], array]}


def Rgb(lo, hi):
    """[r, g, b] or one number for all three (a grey colour, the same sigma in every channel).
    A before-validator, not a union, so errors name the key (no union-member tags)."""
    return Annotated[list[Number(lo, hi)], at.MinLen(3), at.MaxLen(3), BeforeValidator(_one_for_all), _OrOneNumber(),
                     Expected("a list of 3 numbers or one number")]


def _unit_direction(x, validate) -> list:
    """Normalised; a wrap validator, so that the message shows the value as written."""
    v = validate(x)
    if not any(v):
        raise DomainError(f"direction must be non-zero, got {show_value(x)}")
    return unit(v).tolist()


def Choice(options: tuple):
    """One of `options`. Integer choices refuse true and 4.0 (pydantic's Literal compares by equality:
    true == 1, 4.0 == 4)."""
    if all(isinstance(o, str) for o in options):
        return Literal[options]

    def exact(x):  # also before pydantic's own Literal check, which refuses 10**100 as unparsable
        if isinstance(x, bool) or not isinstance(x, int) or x not in options:
            raise DomainError(choice_message(x, options))
        return x
    return Annotated[Literal[options], BeforeValidator(exact)]


Point = Annotated[Triple(-COORD_MAX, COORD_MAX), Field(description="[x, y, z] in scene units, |x| <= 1e6")]
Direction = Annotated[Triple(), WrapValidator(_unit_direction), Field(description="[x, y, z], any non-zero length")]
Polygon = Annotated[list[Point], at.MinLen(3), at.MaxLen(MAX_LIGHT_VERTS),
                    Expected(f"a list of 3 to {MAX_LIGHT_VERTS} vertices [x, y, z]"), AfterValidator(check_polygon)]
Size2 = Annotated[list[Number(0, SIZE_MAX, lo_open=True)], at.MinLen(2), at.MaxLen(2), Expected("[width, height]")]


class Table(BaseModel):
    """A TOML table: known keys only, no type coercion, no NaN or infinity."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, validate_default=True)


# --------------------------------------------------------------------------- tables

class CameraTable(Table, title="[camera]"):
    """[camera]: a pinhole camera."""

    position: Point = Field(description="Eye position, scene units")
    look_at: Point = Field(description="The point the camera looks at (must differ from position)")
    up: Direction = Field([0.0, 1.0, 0.0], description="Up direction (not parallel to the view)")
    fov: Number(0, 179, lo_open=True) = Field(45.0, description="Vertical field of view, degrees")

    @model_validator(mode="after")
    def _view(self):
        pos, target = np.array(self.position), np.array(self.look_at)
        if np.linalg.norm(target - pos) <= 1e-6 * max(1.0, np.abs(pos).max()):
            raise DomainError(f"{target.tolist()} must differ from camera.position {pos.tolist()} "
                              "(by more than 1e-6 of its magnitude)", at=("look_at",))
        forward = (target - pos) / np.linalg.norm(target - pos)
        if np.linalg.norm(np.cross(forward, self.up)) < 1e-6:
            raise DomainError("must not be parallel to the viewing direction", at=("up",))
        return self


class BoxTable(Table, title="medium.box"):
    """The medium's axis-aligned box; without one the fog fills all space."""

    min: Point = Field(description="Lowest corner, scene units")
    max: Point = Field(description="Highest corner (greater in every component)")

    @model_validator(mode="after")
    def _ordered(self):
        check_ordered(self.min, self.max, "box.min")
        return self


class MediumTable(Table):
    """[medium]: homogeneous fog with Henyey-Greenstein scattering. Give sigma_s, or color + density."""

    model_config = ConfigDict(title="[medium]", json_schema_extra={
        "not": {"anyOf": [{"required": ["sigma_s", "color"]}, {"required": ["sigma_s", "density"]}]}})

    sigma_s: Rgb(0, 1e6) = Field(0.0, description="Scattering coefficient, 1/scene unit: [r, g, b] or one number")
    sigma_a: Rgb(0, 1e6) = Field(0.0, description="Absorption coefficient, 1/scene unit: [r, g, b] or one number")
    color: Rgb(0, 1e6) = Field(1.0, description="Shorthand for sigma_s = color x density: the fog's colour")
    density: Number(0, 1e6) = Field(0.0, description="Shorthand for sigma_s = color x density, 1/scene unit")
    g: Number(-1, 1, lo_open=True, hi_open=True) = Field(
        0.0, description="Henyey-Greenstein anisotropy: > 0 scatters forward, 0 evenly")
    box: BoxTable | None = Field(None, description="Bounds of the fog (default: everywhere)")
    max_distance: Number(0, 1e7, lo_open=True) = Field(
        100.0, description="Rays that hit nothing integrate this far, scene units")

    @model_validator(mode="after")
    def _one_scattering_spelling(self):
        if self.uses_density and "sigma_s" in self.model_fields_set:
            raise DomainError("give either sigma_s or color + density, not both", at=("sigma_s",))
        return self

    @property
    def uses_density(self) -> bool:
        return bool({"color", "density"} & self.model_fields_set)

    @property
    def scattering(self) -> np.ndarray:
        """sigma_s, from color x density where those are given."""
        return np.array(self.color) * self.density if self.uses_density else np.array(self.sigma_s)


class RectTable(Table, title="lights.rect"):
    """A rectangle: centre, size and the normal of its front (emitting) side."""

    center: Point = Field(description="Centre, scene units")
    size: Size2 = Field(description="[width, height], scene units")
    normal: Direction = Field(description="Normal of the front side")
    up: Direction = Field([0.0, 1.0, 0.0], description="Direction of the height side, projected onto the plane")

    @cached_property
    def corners(self) -> np.ndarray:
        return rect_vertices(self.center, self.size, self.normal, self.up)


class LightTable(Table):
    """[[lights]]: a convex polygonal area light. Give exactly one of vertices or rect."""

    model_config = ConfigDict(title="[[lights]]",
                              json_schema_extra={"oneOf": [{"required": ["vertices"]}, {"required": ["rect"]}]})

    vertices: Polygon | None = Field(None, description=(
        f"3 to {MAX_LIGHT_VERTS} vertices of a planar convex polygon, counter-clockwise seen from the emitting side"))
    rect: RectTable | None = Field(None, description="A rectangle that emits towards its normal")
    color: Rgb(0, 1e9) = Field(1.0, description="Linear RGB colour (multiplied by intensity): [r, g, b] or one number")
    intensity: Number(0, 1e9) = Field(1.0, description="Radiance scale")
    two_sided: bool = Field(False, description="Emit from both sides")

    @model_validator(mode="after")
    def _one_shape(self):
        if (self.vertices is None) == (self.rect is None):
            raise DomainError("give exactly one of 'vertices' (a convex polygon) or 'rect' (centre/size/normal)")
        if self.rect is not None:
            check_float32(self.rect.corners, at=("rect",))
        return self

    @cached_property
    def polygon(self) -> np.ndarray:
        """The vertices, (n, 3), counter-clockwise seen from the emitting side."""
        return self.rect.corners if self.rect is not None else np.array(self.vertices)


class MaterialTable(Table, title="[materials.NAME]"):
    """A surface material: Lambert diffuse plus a GGX specular lobe."""

    albedo: Rgb(0, 1) = Field(0.5, description="Diffuse reflectance: [r, g, b] or one number")
    roughness: Number(0, 1) = Field(0.5, description="GGX roughness: 0 mirror-like, 1 matte")
    f0: Rgb(0, 1) = Field(0.04, description="Specular reflectance at normal incidence: [r, g, b] or one number")


MaterialRef = Annotated[
    Union[Annotated[str, Tag("name")], Annotated[MaterialTable, Tag("table")]],
    Discriminator(lambda x: "name" if isinstance(x, str) else "table"),
    Field(description="The name of a [materials.NAME] table, or an inline material table")]


_TYPE = f"What the object is: one of {', '.join(OBJECT_TYPES)}"


class _ObjectTable(Table):
    material: MaterialRef = Field(default_factory=MaterialTable)


class PlaneObject(_ObjectTable, title='[[objects]] type = "plane"'):
    """An infinite plane."""

    type: Literal["plane"] = Field(description=_TYPE)
    normal: Direction = Field(description="Normal of the plane")
    point: Point = Field([0.0, 0.0, 0.0], description="A point on the plane")

    @cached_property
    def params(self) -> dict:
        n = np.array(self.normal)
        return {"normal": n, "offset": float(np.dot(n, self.point))}


class RectangleObject(_ObjectTable, RectTable, title='[[objects]] type = "rectangle"'):
    """A rectangle (one-sided surface facing its normal)."""

    type: Literal["rectangle"] = Field(description=_TYPE)

    @model_validator(mode="after")
    def _resolvable(self):
        check_half_extents(0.5 * np.array(self.size), show_value(self.size), at=("size",))
        return self

    @cached_property
    def params(self) -> dict:
        v = self.corners
        return {"center": v.mean(0), "u": 0.5 * (v[1] - v[0]), "v": 0.5 * (v[3] - v[0])}


class BoxObject(_ObjectTable):
    """A box: min/max (axis-aligned), or center/size/rotation."""

    model_config = ConfigDict(title='[[objects]] type = "box"',
                              json_schema_extra={"dependentRequired": {"min": ["max"], "max": ["min"]}})

    type: Literal["box"] = Field(description=_TYPE)
    center: Point = Field([0.0, 0.0, 0.0], description="Centre, scene units")
    size: Triple(0, SIZE_MAX, lo_open=True) = Field([1.0, 1.0, 1.0],
                                                    description="Edge lengths along its axes, scene units")
    rotation: Triple(-3600, 3600) = Field([0.0, 0.0, 0.0], description="Rotation about x, then y, then z, degrees")
    min: Point | None = Field(None, description="Lowest corner of an axis-aligned box (with max)")
    max: Point | None = Field(None, description="Highest corner of an axis-aligned box (with min)")

    @model_validator(mode="after")
    def _one_placement(self):
        given = self.model_fields_set
        if {"min", "max"} & given:
            if {"center", "size", "rotation"} & given:
                raise DomainError("give either min/max (axis-aligned) or center/size[/rotation], not both")
            for key in ("min", "max"):
                if key not in given:
                    raise DomainError("missing required key", at=(key,))
            check_ordered(self.min, self.max, "min")
            extent = (np.array(self.max) - np.array(self.min)).tolist()
            check_half_extents(0.5 * np.array(extent), f"max - min = {show_value(extent)}", at=("max",))
        else:
            check_half_extents(0.5 * np.array(self.size), show_value(self.size), at=("size",))
        return self

    @cached_property
    def params(self) -> dict:
        if self.min is not None:
            lo, hi = np.array(self.min), np.array(self.max)
            center, half, R = 0.5 * (lo + hi), 0.5 * (hi - lo), np.eye(3)
        else:
            center, half, R = np.array(self.center), 0.5 * np.array(self.size), euler_matrix(self.rotation)
        return {"center": center, "axes": R.T * half[:, None]}  # rows: half-extent vectors


class SphereObject(_ObjectTable, title='[[objects]] type = "sphere"'):
    """A sphere."""

    type: Literal["sphere"] = Field(description=_TYPE)
    center: Point = Field(description="Centre, scene units")
    radius: Number(0, SIZE_MAX, lo_open=True) = Field(description="Radius, scene units")

    @cached_property
    def params(self) -> dict:
        return {"center": np.array(self.center), "radius": self.radius}


OBJECT_MODELS = (PlaneObject, RectangleObject, BoxObject, SphereObject)  # in OBJECT_TYPES order (a test checks)
ObjectTable = Annotated[Union[OBJECT_MODELS], Field(discriminator="type")]


class RenderTable(Table, title="[render]"):
    """[render]: image size, quadrature and the accuracy switches (docs/accuracy.md)."""

    width: Integer(1, MAX_IMAGE_DIM) = Field(640, description="Image width, pixels")
    height: Integer(1, MAX_IMAGE_DIM) = Field(360, description="Image height, pixels")
    N: Integer(1, N_MAX) = Field(32, description="Quadrature intervals along each ray")
    exposure: Number(-30, 30) = Field(0.0, description="Exposure, stops")
    tone: Choice(TONE_CURVES) = Field("aces", description="Tone curve")
    form: Choice(FORMS) = Field("affine", description="LTSD form: affine, or paper (Eq. 21)")
    mode: Choice(MODES) = Field("full", description="What is drawn: all, the air-light only, or the surfaces only")
    nodes: Choice(NODES) = Field(ACCURACY_DEFAULTS["nodes"], description="Quadrature nodes along the ray")
    light_T: Choice(LIGHT_TRANSMITTANCE) = Field(ACCURACY_DEFAULTS["light_T"],
                                                 description="Transmittance from a light to the ray")
    peak: Choice(PEAK_LOBES) = Field(ACCURACY_DEFAULTS["peak"], description="Peak lobes of the affine form's table")
    airlight_scale: Choice(AIRLIGHT_SCALES) = Field(1, description="Compute the air-light at 1/scale resolution")
    shadows: Choice(SHADOWS) = Field("none", description="Shadows: none, analytic (the visible part of each light, "
                                                          "in the pass), or ratio (LTSD x a Monte Carlo shadow ratio)")


class SceneFile(Table):
    """An ltsd scene: fog lit by polygonal area lights. Units: scene units (e.g. metres) for
    lengths, 1/unit for sigma, degrees for angles."""

    model_config = ConfigDict(title="ltsd scene")

    title: str | None = Field(None, description="A one-line name of the scene")
    description: str | None = Field(None, description="What the scene shows")
    camera: CameraTable
    medium: MediumTable = Field(default_factory=MediumTable)
    render: RenderTable = Field(default_factory=RenderTable)
    materials: Annotated[dict[str, MaterialTable], Expected("a table of named materials", show_got=False)] = Field(
        {}, description="Named materials ([materials.NAME]) for objects to refer to by name")
    lights: Annotated[list[LightTable], at.MinLen(1), at.MaxLen(MAX_LIGHTS),
                      Expected("an array of tables ([[lights]])", show_got=False, count_noun="lights")] = Field(
        description=f"[[lights]]: 1 to {MAX_LIGHTS} area lights")
    objects: Annotated[list[ObjectTable], at.MaxLen(MAX_OBJECTS),
                       Expected("an array of tables ([[objects]])", show_got=False, count_noun="objects")] = Field(
        [], description=f"[[objects]]: at most {MAX_OBJECTS} surfaces")

    @model_validator(mode="after")
    def _references_and_clearance(self):
        for i, obj in enumerate(self.objects):
            if isinstance(obj.material, str) and obj.material not in self.materials:
                raise DomainError(f"no material named {obj.material!r}; defined: {', '.join(self.materials) or 'none'}",
                                  at=("objects", i, "material"))
        check_camera_clearance(self.camera.position, [L.polygon for L in self.lights], self.objects,
                               at=("camera", "position"))
        return self


# --------------------------------------------------------------------------- JSON Schema

class _TomlJsonSchema(GenerateJsonSchema):
    """TOML has no null: a key that may be left out is optional, not nullable, so `X | None =
    None` is written as X with no default. Titles (an editor's hover) are the TOML names: a
    key's own name (sigma_s, not "Sigma S"), a table's as the file writes it (the models' titles:
    [camera], [[lights]], ...). No OpenAPI `discriminator`: JSON Schema has no such keyword."""

    def get_title_from_name(self, name: str) -> str:
        return name

    def tagged_union_schema(self, schema):
        out = super().tagged_union_schema(schema)
        out.pop("discriminator", None)
        return out

    def nullable_schema(self, schema):
        return self.generate_inner(schema["schema"])

    def default_schema(self, schema):
        if schema.get("default", ...) is None:
            return self.generate_inner(schema["schema"])
        return super().default_schema(schema)


def scene_json_schema() -> dict:
    """The scene format as a JSON Schema (draft 2020-12), for editors and validators.

    Types, ranges, choices, required and unknown keys are all in it; the domain checks (a light
    polygon convex and planar, the camera clear of surfaces, a material name defined, ...) are
    not expressible there and are made by the loader only."""
    return {"$schema": GenerateJsonSchema.schema_dialect,
            **SceneFile.model_json_schema(schema_generator=_TomlJsonSchema)}
