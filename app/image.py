"""Image output: tone mapping + sRGB PNG, linear EXR / .npy; all writes are atomic."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

TONE_CURVES = ("linear", "reinhard", "aces")
LUMA = np.array([0.2126, 0.7152, 0.0722])  # Rec. 709 luminance weights


def tone_map(img: np.ndarray, exposure: float = 0.0, curve: str = "aces") -> np.ndarray:
    """Linear radiance (H, W, 3) -> display values in [0, 1] (before sRGB encoding).

    exposure is in stops (x 2^exposure). Curves: linear (clip), reinhard x/(1+x), aces
    (Narkowicz's fit of the ACES filmic curve)."""
    x = np.maximum(np.asarray(img, np.float64), 0.0) * 2.0 ** exposure
    if curve == "linear":
        y = x
    elif curve == "reinhard":
        y = x / (1.0 + x)
    elif curve == "aces":
        y = (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)
    else:
        raise ValueError(f"tone curve must be one of {TONE_CURVES}, got {curve!r}")
    return np.clip(y, 0.0, 1.0)


def srgb_encode(y: np.ndarray) -> np.ndarray:
    return np.where(y <= 0.0031308, 12.92 * y, 1.055 * np.power(y, 1 / 2.4) - 0.055)


def to_png8(img, exposure=0.0, curve="aces") -> np.ndarray:
    return np.round(srgb_encode(tone_map(img, exposure, curve)) * 255.0).astype(np.uint8)


def atomic_write(path, write_fn) -> Path:
    """Call write_fn(tmp_path) then rename over `path`; on failure nothing is left behind."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
    os.close(fd)
    try:
        write_fn(tmp)
        with open(tmp, "rb+") as f:  # the data is on disk before the rename makes it visible
            os.fsync(f.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600 files; outputs get the usual mode
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def save_image(img: np.ndarray, path, *, exposure=0.0, curve="aces") -> Path:
    """PNG: tone-mapped sRGB; .exr / .npy: linear float32 radiance."""
    path = Path(path)
    ext = path.suffix.lower()
    img = np.asarray(img, np.float32)
    if ext == ".png":
        from PIL import Image

        data = to_png8(img, exposure, curve)
        return atomic_write(path, lambda p: Image.fromarray(data, "RGB").save(p, format="PNG"))
    if ext == ".npy":
        return atomic_write(path, lambda p: _write_npy(p, img))
    if ext == ".exr":
        return atomic_write(path, lambda p: _write_exr(p, img))
    raise ValueError(f"{path}: unsupported image type {ext!r}; use .png (tone-mapped), .exr or .npy (linear)")


def _write_npy(path, img):
    with open(path, "wb") as f:
        np.save(f, img)


def _write_exr(path, img):
    try:
        import OpenEXR
    except ImportError:
        raise RuntimeError("writing .exr needs the OpenEXR package: pip install 'ltsd[exr]' (or write .npy)") from None
    key = "RGBA" if img.shape[-1] == 4 else "RGB"  # RGBA: exported tables (ltsd export-tables)
    channels = {key: np.ascontiguousarray(img[..., :len(key)], dtype=np.float32)}
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with OpenEXR.File(header, channels) as f:
        f.write(str(path))


def read_exr(path) -> np.ndarray:
    import OpenEXR

    with OpenEXR.File(str(path)) as f:
        ch = f.channels()
        return np.asarray(ch["RGBA" if "RGBA" in ch else "RGB"].pixels, np.float32)
