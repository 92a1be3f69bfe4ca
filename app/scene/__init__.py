"""Scenes: the TOML schema and its validation, loading, and packing into the shader's uniform
block. `ltsd.scene` re-exports the scene model (ltsd.scene.model); the std140 packing is
ltsd.scene.pack, the render settings' option rules ltsd.scene.settings."""

from ltsd.scene.model import (  # noqa: F401
    MAX_LIGHTS, MAX_LIGHT_VERTS, MAX_OBJECTS, N_MAX, COORD_MAX, SIZE_MAX, MAX_IMAGE_DIM,
    CAMERA_CLEARANCE, F32_AREA_TOL, MODES, FORMS, NODES, LIGHT_TRANSMITTANCE, PEAK_LOBES,
    ACCURACY_DEFAULTS, AIRLIGHT_SCALES, TONE_CURVES, OBJECT_TYPES, SceneError, GClampWarning,
    scenes_dir, default_scene_path, resolve_scene_path, Camera, Medium, Light, Material,
    Object, Scene, SHORTHANDS, set_dotted, load_scene, parse_scene, check_image_size,
    check_g_range,
)
