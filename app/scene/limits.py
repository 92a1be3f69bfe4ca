"""What a scene may hold: the shader's fixed sizes, numeric bounds and the allowed choices of
the [render] keys (the first value of each accuracy switch is the paper's rule)."""

from __future__ import annotations

from ltsd.image import TONE_CURVES  # noqa: F401  (render.tone; one owner: ltsd.image)


MAX_LIGHTS = 8


MAX_LIGHT_VERTS = 8  # the shader's POLY_MAX - 1 (clipping adds one vertex)


MAX_OBJECTS = 32


N_MAX = 1024


COORD_MAX = 1e6  # |coordinate| bound for positions and vertices (float32: ~0.06 units of rounding there)


SIZE_MAX = 1e6   # bound for sizes and radii


MAX_IMAGE_DIM = 65536  # static bound; the GL implementation's limits are checked by check_image_size


CAMERA_CLEARANCE = 1e-5  # relative distance a camera keeps from lights and surfaces


F32_AREA_TOL = 1e-3  # relative change of a light's area under float32 rounding of its vertices


F32_HALF_EXTENT_MIN = 2.0 ** -63  # smallest half-extent of a rectangle or box: its square is float32's smallest normal


MODES = ("full", "airlight", "surface")


FORMS = ("affine", "paper")


# accuracy switches (issue 10; docs/accuracy.md): the first value of each is the paper's rule
NODES = ("uniform", "equiangular", "mis", "gauss")            # render.nodes


LIGHT_TRANSMITTANCE = ("centroid", "mean-direction", "fan-rule")  # render.light_T


PEAK_LOBES = ("one", "two")                                   # render.peak (affine form only)


ACCURACY_DEFAULTS = {"nodes": "gauss", "light_T": "fan-rule", "peak": "two"}  # docs/accuracy.md
PAPER = {"nodes": "uniform", "light_T": "centroid", "peak": "one"}  # Algorithm 1 as published


SHADOWS = ("none", "analytic", "ratio")  # render.shadows: unshadowed (Algorithm 1), the visible part of
                                         # each light in the pass (SPEC §10), LTSD x an MC shadow ratio


SHADOW_CANDIDATES_MAX = 33  # render.shadows = "analytic": occluders (objects, other lights) any light can have


AIRLIGHT_SCALES = (1, 2, 4)  # render.airlight_scale: the air-light at 1/s resolution (docs/performance.md)




OBJECT_TYPES = ("plane", "rectangle", "box", "sphere")
