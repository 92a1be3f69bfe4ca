"""Error figures of an image against a reference, on luminance Y = 0.2126 R + 0.7152 G + 0.0722 B:
rel. RMSE = sqrt(mean((Y - Y_ref)^2)) / mean(Y_ref), "debiased" subtracting the reference's own
noise (mean of its squared standard errors) inside the root; per-pixel relative error
|Y - Y_ref| / (Y_ref + 0.01 mean(Y_ref)), its mean and 99th percentile; comparison figures."""

from __future__ import annotations

import numpy as np

from ltsd.errors import UserError
from ltsd.image import atomic_write, srgb_encode, tone_map
from ltsd.reference.converged import LUMA


def error_metrics(img, ref, se_y=None) -> dict:
    Y = np.asarray(img, np.float64) @ LUMA
    Yr = np.asarray(ref, np.float64) @ LUMA
    m = float(Yr.mean())
    if m <= 0:
        raise UserError("the reference image is black; nothing to compare")
    mse = float(np.mean((Y - Yr) ** 2))
    e = np.abs(Y - Yr) / (Yr + 0.01 * m)
    out = {"rel_rmse": float(np.sqrt(mse) / m), "mean_rel_error": float(e.mean()),
           "p99_rel_error": float(np.percentile(e, 99))}
    if se_y is not None:
        noise = float(np.mean(np.asarray(se_y, np.float64) ** 2))
        out["rel_rmse_debiased"] = float(np.sqrt(max(mse - noise, 0.0)) / m)
        out["reference_noise_rel_rmse"] = float(np.sqrt(noise) / m)
    return out


def relative_error_map(img, ref) -> np.ndarray:
    Y, Yr = np.asarray(img, np.float64) @ LUMA, np.asarray(ref, np.float64) @ LUMA
    return np.abs(Y - Yr) / (Yr + 0.01 * Yr.mean())


def save_comparison_png(path, panels, err, *, exposure, tone, title, err_max=0.5):
    """Tone-mapped images side by side, then the false-colour relative error map."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    h, w = err.shape
    n = len(panels) + 1
    fig, axes = plt.subplots(1, n, figsize=(3.2 * n, 3.2 * h / w + 0.7), dpi=150, squeeze=False)
    for ax, (label, img) in zip(axes[0], panels):
        ax.imshow(srgb_encode(tone_map(img, exposure, tone)), interpolation="nearest")
        ax.set_title(label, fontsize=8)
        ax.axis("off")
    ax = axes[0, -1]
    im = ax.imshow(np.clip(err, 0, err_max), cmap="inferno", vmin=0, vmax=err_max, interpolation="nearest")
    ax.set_title(f"relative error (clipped at {err_max:.0%})", fontsize=8)
    ax.axis("off")
    fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    atomic_write(path, lambda p: fig.savefig(p, format="png"))
    plt.close(fig)
