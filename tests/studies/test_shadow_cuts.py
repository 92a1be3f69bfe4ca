"""The shadow-cut study's stress references (ltsd.studies.shadow_cuts): one per scene of
scenes/shadow_stress/, written for that scene file, and what the reference code computes."""

import hashlib

import numpy as np
import pytest

from ltsd.reference.deterministic import SHADOW_ORDERS, reference_pixels
from ltsd.studies.shadow_cuts import STRESS_DIR, stress_scene, stress_scenes
from paths import DOCS

REFS = DOCS / "accuracy_refs" / "shadow_stress"


@pytest.mark.parametrize("name", stress_scenes())
def test_stress_reference_is_what_this_code_computes(name):
    saved = np.load(REFS / f"{name}.npz")
    assert str(saved["scene_sha256"]) == hashlib.sha256((STRESS_DIR / f"{name}.toml").read_bytes()).hexdigest()
    pix = saved["pixels"][[0, -1]]  # one where the two rules differ most, one random
    got = reference_pixels(stress_scene(name), pix, SHADOW_ORDERS, workers=1, shadows=True)["air"]
    assert np.allclose(got, saved["air"][[0, -1]], rtol=1e-6, atol=1e-9), (got, saved["air"][[0, -1]])
