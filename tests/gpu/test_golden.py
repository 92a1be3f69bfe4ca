"""Golden images: regression only (see tests/update_goldens.py to regenerate, explicitly).

Tolerance: llvmpipe is deterministic run to run (identical bits here); 1e-4 of the image's
maximum absolute plus 1e-4 relative per pixel leaves room for other Mesa/LLVM builds only."""

import numpy as np
import pytest

import ltsd
from ltsd.scene import shipped_scenes
from update_goldens import GOLDEN_DIR, golden_scene


@pytest.mark.parametrize("name", shipped_scenes())
def test_golden(name):
    path = GOLDEN_DIR / f"{name}.npy"
    assert path.is_file(), f"no golden for {name}: run `python tests/update_goldens.py` and commit it"
    ref = np.load(path)
    img = ltsd.render(golden_scene(name))
    assert img.shape == ref.shape
    tol = 1e-4 * ref.max() + 1e-4 * np.abs(ref)
    bad = np.abs(img - ref) > tol
    assert not bad.any(), f"{name}: {int(bad.sum())} values differ, max diff {np.abs(img - ref).max():.3g}"
