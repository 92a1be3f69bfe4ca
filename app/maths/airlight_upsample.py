"""numpy twin of glsl/airlight_upsample.frag: the reduced-resolution air-light's joint bilateral
upsampling (render.airlight_scale). Arrays in the shader's row order (bottom-up)."""

from __future__ import annotations

import numpy as np

SIGMA_Z = 0.05
MIN_WEIGHT = 1e-4


def upsample_airlight(air, air_guide, guide, surface, scale: int) -> np.ndarray:
    """(H, W, 3): the coarse air-light (h, w, 3) with its guide (h, w, 3: z, kind, id)
    upsampled to the full guide's (H, W, 4: z, kind, id, 2 where refined) grid, plus `surface`
    (H, W, 3); refined pixels are `surface` as it is (it holds their air-light). With air and
    surface of 4 channels (alpha 0: the pass lost loop trips there), (H, W, 4): alpha is the
    least of the surface pixel's and of the 2 x 2 coarse samples' around it."""
    air, air_guide, guide = (np.asarray(a, np.float64) for a in (air, air_guide, guide))
    rgba = air.shape[-1] == 4 and np.shape(surface)[-1] == 4
    held = np.ones(guide.shape[:2])
    H, W = guide.shape[:2]
    h, w = air.shape[:2]
    y, x = np.mgrid[0:H, 0:W]
    u = np.stack([(x + 0.5) / scale - 0.5, (y + 0.5) / scale - 0.5], axis=-1)
    f0 = np.floor(u)
    f = u - f0
    i0 = f0.astype(int)
    acc = np.zeros((H, W, 3))
    wsum = np.zeros((H, W))
    best = np.full((H, W), np.inf)
    nearest = np.zeros((H, W, 3))
    z = guide[..., 0]
    for ox, oy in ((0, 0), (1, 0), (0, 1), (1, 1)):
        qx = np.clip(i0[..., 0] + ox, 0, w - 1)
        qy = np.clip(i0[..., 1] + oy, 0, h - 1)
        g, a = air_guide[qy, qx], air[qy, qx, :3]
        held = np.minimum(held, air[qy, qx, 3]) if rgba else held
        wb = (f[..., 0] if ox else 1 - f[..., 0]) * (f[..., 1] if oy else 1 - f[..., 1])
        dz = (z - g[..., 0]) / (SIGMA_Z * np.maximum(z, 1e-6))
        same = (g[..., 1] == guide[..., 1]) & (g[..., 2] == guide[..., 2])
        wk = np.where(same, wb * np.exp(-dz * dz), 0.0)
        acc += wk[..., None] * a
        wsum += wk
        dist = np.abs(z - g[..., 0])
        closer = dist < best
        best = np.where(closer, dist, best)
        nearest = np.where(closer[..., None], a, nearest)
    out = np.where((wsum > MIN_WEIGHT)[..., None], acc / np.maximum(wsum, 1e-300)[..., None], nearest)
    S = np.asarray(surface, np.float64)
    rgb = np.where((guide[..., 3] > 1.5)[..., None], S[..., :3], out + S[..., :3])
    return np.concatenate([rgb, np.minimum(held, S[..., 3])[..., None]], axis=-1) if rgba else rgb
