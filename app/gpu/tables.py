"""The lookup tables on the GPU: each table's texels (ltsd.maths.tables: texture_arrays) as
float textures, as every pass and compute kernel samples them."""

from __future__ import annotations

import moderngl
import numpy as np


def table_textures(ctx, arrays: dict[str, np.ndarray]) -> dict:
    """Sampler uniform name -> float32 texture of each (height, width, channels) array, nearest
    filtering and clamped: the shaders read texels with texelFetch and interpolate in float."""
    out = {}
    for name, texels in arrays.items():
        h, w, c = texels.shape
        tex = ctx.texture((w, h), c, np.ascontiguousarray(texels, np.float32).tobytes(), dtype="f4")
        tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        tex.repeat_x = tex.repeat_y = False
        out[name] = tex
    return out
