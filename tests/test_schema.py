"""`ltsd schema`: the scene format as a JSON Schema (from the pydantic models of ltsd.scene.schema).

The schema, as a JSON Schema validator sees it, accepts every shipped scene and rejects the bad
scenes whose fault is a type, range, choice, unknown key or missing key. The loader and the
schema agree: every shipped scene loads, and no file that the schema rejects loads."""

from __future__ import annotations

import json
import random
import tomllib
from pathlib import Path

import jsonschema
import pytest

from ltsd.cli import main
from ltsd.scene import SceneError, load_scene, scenes_dir
from ltsd.scene.schema import SceneFile
from test_scene_fuzz import mutate, sources

BAD = Path(__file__).parent / "bad_scenes"
SHIPPED = sorted(scenes_dir().glob("*.toml"))

# Bad scenes whose fault JSON Schema can express: a type, a range, a choice, a count, an unknown
# or a missing key (and the two either/or rules the schema states: vertices xor rect, a box's
# min with max).
SCHEMA_FAULTS = [
    "N_float", "N_too_large", "N_zero", "airlight_scale_three", "box_min_without_max", "camera_position_too_far",
    "fov_huge_integer", "fov_out_of_range", "fov_wrong_type", "form_typo", "g_minus_one", "g_one",
    "light_intensity_negative", "light_rect_and_vertices", "light_rect_zero_size", "light_too_many_vertices",
    "light_two_sided_string", "light_vertex_inf", "lights_not_array", "material_albedo_above_one",
    "materials_not_table", "max_distance_zero", "medium_sigma_and_density", "missing_camera_position",
    "missing_lights", "mode_wrong_type", "object_missing_type", "object_unknown_type", "sigma_a_negative_component",
    "sigma_s_inf", "sigma_s_negative", "sphere_negative_radius", "title_not_string", "tone_unknown",
    "too_many_lights", "too_many_objects", "unknown_key_typo", "unknown_top_level_table", "width_negative",
]
# Faults JSON Schema cannot express, which only the loader finds: the geometry of a light
# polygon (planar, convex, simple, float32-safe), the camera's clearance from lights and
# surfaces and its view (look_at != position, up not parallel), a box's max > min, a material
# name that must be defined. And NaN: JSON has none, and a NaN compares false against every
# bound, so "minimum"/"maximum" let it through.
DOMAIN_FAULTS = [
    "light_nonconvex", "light_pentagram", "light_nonplanar", "light_tiny_far_from_origin", "camera_on_light",
    "camera_look_at_equals_position", "camera_up_parallel", "medium_box_inverted", "material_undefined", "g_nan",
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
    camera = schema["$defs"]["CameraTable"]["properties"]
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
    """Mutated scene files (as tests/test_scene_fuzz.py makes them): whatever the schema rejects,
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
