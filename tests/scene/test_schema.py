"""`ltsd schema`: the scene format as a JSON Schema (from the pydantic models of ltsd.scene.schema).

The schema, as a JSON Schema validator sees it, accepts every shipped scene and rejects the bad
scenes whose fault is a type, range, choice, unknown key or missing key. The loader and the
schema agree: every shipped scene loads, and no file that the schema rejects loads."""

from __future__ import annotations

import json
import math
import random
import tomllib
import types
import typing
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from pydantic import ValidationError

import ltsd.scene.schema as schema_module
from ltsd.cli import main
from ltsd.scene import OBJECT_TYPES, SceneError, load_scene, parse_scene, scenes_dir, shipped_scenes
from ltsd.scene.checks import check_camera_clearance, check_polygon
from ltsd.scene.schema import OBJECT_MODELS, SceneFile
from ltsd.scene.validate import MESSAGE_KINDS, DomainError, scene_error, show_value
from scene_mutations import mutate, sources
from paths import BAD_SCENES

BAD = BAD_SCENES
SHIPPED = [scenes_dir() / f"{n}.toml" for n in shipped_scenes()]

# Bad scenes whose fault JSON Schema can express: a type, a range, a choice, a count, an unknown
# or a missing key (and the two either/or rules the schema states: vertices xor rect, a box's
# min with max).
SCHEMA_FAULTS = [
    "N_float", "N_too_large", "N_zero", "airlight_scale_huge", "airlight_scale_string", "airlight_scale_three",
    "box_size_zero", "box_min_without_max", "camera_position_too_far",
    "fov_huge_integer", "fov_out_of_range", "fov_wrong_type", "form_typo", "g_minus_one", "g_one",
    "light_intensity_negative", "light_rect_and_vertices", "light_rect_zero_size", "light_too_many_vertices",
    "light_two_sided_string", "light_vertex_inf", "lights_not_array", "material_albedo_above_one",
    "materials_not_table", "max_distance_zero", "medium_sigma_and_density", "missing_camera_position",
    "missing_lights", "mode_wrong_type", "object_missing_type", "object_unknown_type", "sigma_a_negative_component",
    "sigma_s_inf", "sigma_s_negative", "sphere_negative_radius", "title_not_string", "tone_unknown",
    "too_many_lights", "too_many_objects", "unknown_key_typo", "unknown_top_level_table", "width_negative",
]
# Faults JSON Schema cannot express, which only the loader finds: the geometry of a light
# polygon (planar, convex, simple, float32-safe), rectangles and boxes too small for float32,
# the camera's clearance from lights and surfaces and its view (look_at != position, up not
# parallel), a box's max > min, a material name that must be defined. And NaN: JSON has none, and a NaN compares false against every
# bound, so "minimum"/"maximum" let it through.
DOMAIN_FAULTS = [
    "light_nonconvex", "light_pentagram", "light_nonplanar", "light_tiny_far_from_origin", "camera_on_light",
    "camera_look_at_equals_position", "camera_up_parallel", "medium_box_inverted", "material_undefined", "g_nan",
    "light_tiny_triangle", "light_rect_underflow", "box_size_underflow", "box_object_inverted", "rectangle_too_small",
]


def read_toml(path: Path) -> dict:
    return tomllib.loads(path.read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def schema(tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp("schema") / "ltsd-scene.schema.json"
    assert main(["schema", "-o", str(out)]) == 0
    return json.loads(out.read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def validator(schema):
    cls = jsonschema.validators.validator_for(schema)
    assert cls is jsonschema.Draft202012Validator  # the dialect pydantic emits, named by "$schema"
    cls.check_schema(schema)
    return cls(schema)


def test_schema_prints_to_stdout_the_same_as_to_a_file(schema, capsys):
    assert main(["schema"]) == 0
    assert json.loads(capsys.readouterr().out) == schema


def test_schema_to_an_unwritable_path_is_a_clean_error(tmp_path, capsys):
    rc = main(["schema", "-o", str(tmp_path / "no" / "such" / "dir.json")])
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("ltsd: error: ") and "cannot write" in err


def test_schema_describes_the_keys_for_an_editor(schema):
    """Every key of every table has a description (an editor shows it on hover), units included."""
    tables = [schema, *schema["$defs"].values()]
    missing = [(t.get("title"), k) for t in tables for k, p in t.get("properties", {}).items()
               if "description" not in p and "$ref" not in p]
    assert not missing
    assert all("description" in d for d in schema["$defs"].values())
    camera = schema["$defs"]["CameraTable"]["properties"]  # ($defs keys are the models' names; titles the TOML's)
    assert "degrees" in camera["fov"]["description"]
    assert camera["fov"]["exclusiveMinimum"] == 0 and camera["fov"]["maximum"] == 179
    assert "1/scene unit" in schema["$defs"]["MediumTable"]["properties"]["sigma_s"]["description"]


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_schema_accepts_every_shipped_scene(path, validator):
    errors = [f"{list(e.absolute_path)}: {e.message}" for e in validator.iter_errors(read_toml(path))]
    assert not errors


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_every_shipped_scene_loads(path):
    SceneFile.model_validate(read_toml(path))
    load_scene(path)


@pytest.mark.parametrize("name", SCHEMA_FAULTS)
def test_schema_rejects_bad_scenes_with_type_range_or_key_faults(name, validator):
    assert not validator.is_valid(read_toml(BAD / f"{name}.toml"))


@pytest.mark.parametrize("name", DOMAIN_FAULTS)
def test_domain_faults_are_found_by_the_loader_only(name, validator):
    raw = read_toml(BAD / f"{name}.toml")
    assert validator.is_valid(raw)
    with pytest.raises(SceneError):
        load_scene(BAD / f"{name}.toml")


def test_the_schema_is_never_stricter_than_the_loader(validator, tmp_path):
    """Mutated scene files (as tests/scene/test_scene_fuzz.py makes them): whatever the schema rejects,
    the loader refuses too, so an editor never flags a file that ltsd would render."""
    rng = random.Random(20260509)
    good, bad = sources()
    counts = {"schema rejects": 0, "both accept": 0, "loader only rejects": 0}
    for k in range(400):
        data = mutate(rng.choice(good if rng.random() < 0.7 else bad), rng)
        try:
            raw = tomllib.loads(data.decode("utf-8"))
        except (UnicodeDecodeError, tomllib.TOMLDecodeError, RecursionError):
            continue
        path = tmp_path / f"m{k:03d}.toml"
        path.write_bytes(data)
        try:
            load_scene(path)
            loads = True
        except SceneError:
            loads = False
        if not validator.is_valid(raw):
            counts["schema rejects"] += 1
            assert not loads, path.read_text()
        else:
            counts["both accept" if loads else "loader only rejects"] += 1
    assert all(n > 0 for n in counts.values()), counts


# --------------------------------------------------------------------------- titles

TABLE_TITLES = {"CameraTable": "[camera]", "MediumTable": "[medium]", "BoxTable": "medium.box", "RenderTable": "[render]",
                "LightTable": "[[lights]]", "RectTable": "lights.rect", "MaterialTable": "[materials.NAME]",
                **{f"{t.capitalize()}Object": f'[[objects]] type = "{t}"' for t in OBJECT_TYPES}}


def _walk_json(node):
    yield node
    for v in (node.values() if isinstance(node, dict) else node if isinstance(node, list) else ()):
        yield from _walk_json(v)


def test_schema_titles_are_the_toml_names(schema):
    """An editor shows `title` on hover: a key's title is the key itself (sigma_s, look_at), a
    table's is its TOML name ([camera], [[lights]]); no OpenAPI-only `discriminator`."""
    assert {k: d["title"] for k, d in schema["$defs"].items()} == TABLE_TITLES
    for table in [schema, *schema["$defs"].values()]:
        for key, prop in table["properties"].items():
            assert prop.get("title", key) == key, (table["title"], key, prop.get("title"))
            assert "title" in prop or "$ref" in prop, (table["title"], key)  # a table's property: its table's title
    assert schema["$defs"]["MediumTable"]["properties"]["sigma_s"]["title"] == "sigma_s"
    assert schema["$defs"]["CameraTable"]["properties"]["look_at"]["title"] == "look_at"
    assert not [n for n in _walk_json(schema) if isinstance(n, dict) and "discriminator" in n]


def test_object_models_follow_object_types():
    """OBJECT_MODELS is in OBJECT_TYPES order (the shader's object type codes)."""
    assert tuple(typing.get_args(m.model_fields["type"].annotation)[0] for m in OBJECT_MODELS) == OBJECT_TYPES


# --------------------------------------------------------------------------- messages

def _base() -> dict:
    return read_toml(scenes_dir() / "default.toml")


def _set(raw: dict, path: str, value) -> dict:
    *parents, last = [int(p) if p.isdigit() else p for p in path.split(".")]
    node = raw
    for p in parents:
        node = node[p]
    if value is DELETE:
        del node[last]
    else:
        node[last] = value
    return raw


DELETE = object()
LIGHT = {"rect": {"center": [0.0, 3.0, 0.0], "size": [1.0, 1.0], "normal": [0.0, -1.0, 0.0]}}
# one bad value per kind of pydantic error the scene models produce: (kind, key, value, key path, message)
KIND_CASES = [
    ("missing", "camera.position", DELETE, "camera.position", "missing required key; required keys here: look_at, position"),
    ("extra_forbidden", "medium.sigma_z", 0.1, "medium.sigma_z", "unknown key (did you mean 'sigma_s'?); allowed keys: "),
    ("float_type", "camera.fov", "wide", "camera.fov", "expected a number, got 'wide'; allowed (0, 179]"),
    ("float_type", "camera.fov", 10 ** 400, "camera.fov", "is too large for a floating-point number; allowed (0, 179]"),
    ("finite_number", "medium.g", math.nan, "medium.g", "must be a finite number, got nan; allowed (-1, 1)"),
    ("greater_than", "camera.fov", 0, "camera.fov", "0 is out of range; allowed (0, 179]"),
    ("greater_than_equal", "render.N", 0, "render.N", "0 is out of range; allowed [1, 1024]"),
    ("less_than", "medium.g", 1.0, "medium.g", "1 is out of range; allowed (-1, 1)"),
    ("less_than_equal", "render.N", 5000, "render.N", "5000 is out of range; allowed [1, 1024]"),
    ("int_type", "render.N", 4.5, "render.N", "expected an integer, got 4.5; allowed [1, 1024]"),
    ("bool_type", "lights.0.two_sided", "yes", "lights[0].two_sided", "expected true or false, got 'yes'"),
    ("string_type", "title", 3, "title", "expected a string, got 3"),
    ("literal_error", "render.tone", "filmic", "render.tone", "'filmic' is not allowed; choose one of linear, reinhard, aces"),
    ("literal_error", "render.form", "affline", "render.form", "'affline' is not allowed (did you mean 'affine'?); choose"),
    ("union_tag_invalid", "objects.0.type", "cylinder", "objects[0].type",
     "'cylinder' is not allowed; choose one of plane, rectangle, box, sphere"),
    ("union_tag_not_found", "objects.0", {"normal": [0.0, 1.0, 0.0]}, "objects[0].type",
     "missing required key; choose one of plane, rectangle, box, sphere"),
    ("model_type", "camera", 3, "camera", "expected a table, got 3"),
    ("model_attributes_type", "objects.0", 3, "objects[0]", "expected a table, got 3"),
    ("dict_type", "materials", 3, "materials", "expected a table of named materials"),
    ("list_type", "camera.position", "abc", "camera.position", "expected a list of 3 numbers, got 'abc'"),
    ("list_type", "lights", 3, "lights", "expected an array of tables ([[lights]])"),
    ("too_short", "camera.position", [1, 2], "camera.position", "expected a list of 3 numbers, got [1, 2]"),
    ("too_short", "lights", [], "lights", "0 lights; the shader allows 1 to 8"),
    ("too_long", "lights", [LIGHT] * 9, "lights", "9 lights; the shader allows 1 to 8"),
    ("too_long", "medium.sigma_s", [1, 2, 3, 4], "medium.sigma_s", "expected a list of 3 numbers or one number, got [1, 2, 3, 4]"),
    ("value_error", "camera.up", [0, 0, 0], "camera.up", "direction must be non-zero, got [0, 0, 0]"),  # a DomainError
    ("value_error", "render.airlight_scale", "2", "render.airlight_scale", "'2' is not allowed; choose one of 1, 2, 4"),
    ("value_error", "render.airlight_scale", 10 ** 100, "render.airlight_scale", "is not allowed; choose one of 1, 2, 4"),
]


@pytest.mark.parametrize("kind,key,value,path,message", KIND_CASES, ids=[f"{c[0]}-{c[1]}" for c in KIND_CASES])
def test_every_error_kind_has_its_own_wording(kind, key, value, path, message):
    """Each pydantic error type the models produce is worded by its own branch of
    ltsd.scene.validate (the bounds, the choices, the keys), never the catch-all."""
    raw = _set(_base(), key, value)
    with pytest.raises(ValidationError) as info:
        SceneFile.model_validate(raw)
    assert [e["type"] for e in info.value.errors()] == [kind]
    err = info.value.errors()[0]
    assert kind in MESSAGE_KINDS or isinstance(err["ctx"]["error"], DomainError)
    text = str(scene_error(info.value, SceneFile, raw, "<s>"))
    assert text.startswith(f"<s>: {path}: ") and message in text, text
    assert err["msg"] not in text  # pydantic's own wording is not what the user reads


def test_every_worded_kind_has_a_case():
    assert {c[0] for c in KIND_CASES} == MESSAGE_KINDS | {"value_error"}


def test_fuzzed_files_produce_only_worded_error_kinds():
    """The error types that mutated scene files (tests/scene/test_scene_fuzz.py) provoke: all of them
    have a branch of their own (a new kind would read as pydantic's message)."""
    rng = random.Random(20260510)
    good, bad = sources()
    seen, unworded = set(), []
    for _ in range(600):
        try:
            raw = tomllib.loads(mutate(rng.choice(good if rng.random() < 0.7 else bad), rng).decode("utf-8"))
            SceneFile.model_validate(raw)
        except (UnicodeDecodeError, tomllib.TOMLDecodeError, RecursionError):
            continue
        except ValidationError as exc:
            for e in exc.errors():
                seen.add(e["type"])
                if e["type"] not in MESSAGE_KINDS and not isinstance((e.get("ctx") or {}).get("error"), DomainError):
                    unworded.append(e)
    assert not unworded, unworded[:5]
    assert len(seen) >= 10, seen


def test_show_value_is_short_and_safe_for_any_value():
    deep = 1.0
    for _ in range(5000):
        deep = [deep]
    huge = 10 ** 5000  # Python's repr refuses integers of more than 4300 digits
    for x in (deep, huge, -huge, "x" * 1000, list(range(1000)), {str(i): i for i in range(100)}):
        s = show_value(x)
        assert 0 < len(s) <= 60, s
    assert show_value(deep) == "[[[[...]]]]" and show_value("filmic") == "'filmic'" and show_value([0, 1.5, 2]) == "[0, 1.5, 2]"


def test_values_nested_thousands_deep_are_clean_errors():
    """A value nested 5000 deep (camera.fov = [[[[...]]]]) through parse_scene and --set
    (with_overrides): a SceneError that shows it elided, not a RecursionError."""
    deep = 1.0
    for _ in range(5000):
        deep = [deep]
    with pytest.raises(SceneError, match=r"camera\.fov: expected a number, got \[\[\[\[\.\.\.\]\]\]\]; allowed"):
        parse_scene(_set(_base(), "camera.fov", deep), "<s>")
    scene = load_scene("default")
    with pytest.raises(SceneError, match=r"title: expected a string, got \[\[\["):
        scene.with_overrides(title=deep)
    table = {}
    for _ in range(5000):
        table = {"a": table}
    with pytest.raises(SceneError, match=r"medium\.zzz: unknown key"):
        scene.with_overrides(**{"medium.zzz": table})
    with pytest.raises(SceneError, match=r"camera\.fov: <an integer of \d+ bits> is too large"):
        scene.with_overrides(**{"camera.fov": 10 ** 5000})


def test_an_exception_in_a_validator_is_an_internal_error_not_a_user_message(monkeypatch, tmp_path, capsys):
    """A ValueError that is not a DomainError, raised inside a validator, is a bug: it propagates
    (the CLI reports an internal error, exit 1) instead of reading as a fault of the file."""
    def broken(*args, **kwargs):
        raise ValueError("cannot convert float NaN to integer")

    monkeypatch.setattr(schema_module, "check_float32", broken)  # called by LightTable's validator for a rect
    with pytest.raises(ValueError, match="cannot convert") as info:
        load_scene("default")
    assert not isinstance(info.value, SceneError)
    rc = main(["render", "default", "-o", str(tmp_path / "x.npy")])
    err = capsys.readouterr().err
    assert rc == 1 and "internal error: ValueError: cannot convert float NaN" in err, err


# --------------------------------------------------------------------------- geometry

SHAPES = {  # polygon -> the start of check_polygon's message (None: a valid shape)
    "square": ([[-1, 0, -1], [-1, 0, 1], [1, 0, 1], [1, 0, -1]], None),
    "collinear": ([[0, 0, 0], [1, 0, 0], [2, 0, 0]], "polygon has zero area"),
    "nonplanar": ([[-1, 0, -1], [1, 0, -1], [1, 0.2, 1], [-1, 0, 1]][::-1], "polygon is not planar"),
    "nonconvex": ([[0, 0, 0], [1, 0, -1], [0.2, 0, 0], [1, 0, 1]][::-1], "polygon is not convex"),
    "bowtie": ([[-1, 0, -1], [1, 0, 1], [1, 0, -1], [-1, 0, 1]], "polygon is self-intersecting"),
    "pentagram": ([[0.0, 0.0, 1.0], [0.5878, 0.0, -0.809], [-0.9511, 0.0, 0.309], [0.9511, 0.0, 0.309],
                   [-0.5878, 0.0, -0.809]][::-1], "polygon is self-intersecting (its outline winds around 2"),
    "repeated": ([[-1, 0, 1], [1, 0, 1], [1, 0, 1], [1, 0, -1], [-1, 0, -1]], "repeated vertex"),
}


@pytest.mark.parametrize("name", SHAPES)
@pytest.mark.parametrize("scale", [1e-300, 1e-150, 1e-20, 1e-3, 1.0, 1e5])
def test_polygon_shape_checks_are_scale_invariant(name, scale):
    """The same verdict at every size (no NaN, no absolute floor); a valid shape too small for
    float32 is refused by the float32 check, by name."""
    verts, expected = SHAPES[name]
    P = (np.array(verts, dtype=float) * scale).tolist()
    try:
        check_polygon(P)
        message = None
    except DomainError as exc:
        message = str(exc)
    if expected is None and scale >= 1e-20:
        assert message is None, message
    elif expected is None:  # 1e-150: float32 rounds it to a point; 1e-300: its area underflows in float64
        assert message is not None and ("too small for float32" in message or "area underflows to 0" in message), message
    else:
        assert message is not None and message.startswith(expected), message


def test_camera_clearance_refuses_a_nan_distance():
    """`not d > tol`: a distance that came out NaN does not let the camera through."""
    sphere = types.SimpleNamespace(type="sphere", params={"center": np.full(3, np.nan), "radius": 1.0})
    with pytest.raises(DomainError, match="lies on objects"):
        check_camera_clearance([0.0, 1.0, 5.0], [], [sphere])
