"""Scenes: the TOML format as pydantic models and its JSON Schema (schema), its validation
(validate: the key-path messages; checks: the domain checks; geometry: the shapes they derive),
the immutable scene model (model), and the std140 packing of the shader's uniform block (pack).
`ltsd.scene` re-exports the model's names."""

from ltsd.scene.limits import (
    MAX_LIGHTS, MAX_LIGHT_VERTS, MAX_OBJECTS, N_MAX, COORD_MAX, SIZE_MAX, MAX_IMAGE_DIM,
    CAMERA_CLEARANCE, F32_AREA_TOL, MODES, FORMS, NODES, LIGHT_TRANSMITTANCE, PEAK_LOBES,
    ACCURACY_DEFAULTS, AIRLIGHT_SCALES, TONE_CURVES, OBJECT_TYPES,
)
from ltsd.scene.validate import (
    SceneError, GClampWarning,
)
from ltsd.scene.checks import (
    check_image_size, check_g_range,
)
from ltsd.scene.model import (
    scenes_dir, shipped_scenes, default_scene_path, resolve_scene_path, Camera, Medium, Light, Material,
    Object, Scene, SHORTHANDS, set_dotted, load_scene, parse_scene, accuracy_options,
    uses_peak_table,
)

__all__ = [
    "MAX_LIGHTS", "MAX_LIGHT_VERTS", "MAX_OBJECTS", "N_MAX", "COORD_MAX", "SIZE_MAX",
    "MAX_IMAGE_DIM", "CAMERA_CLEARANCE", "F32_AREA_TOL", "MODES", "FORMS", "NODES",
    "LIGHT_TRANSMITTANCE", "PEAK_LOBES", "ACCURACY_DEFAULTS", "AIRLIGHT_SCALES", "TONE_CURVES",
    "OBJECT_TYPES", "SceneError", "GClampWarning", "check_image_size", "check_g_range",
    "scenes_dir", "shipped_scenes", "default_scene_path", "resolve_scene_path", "Camera", "Medium", "Light",
    "Material", "Object", "Scene", "SHORTHANDS", "set_dotted", "load_scene", "parse_scene",
    "accuracy_options", "uses_peak_table",
]
