"""Pinned accuracy of LTSD (N = 32) against the unshadowed, exact-transmittance Monte Carlo
reference, on every shipped scene (issue 6). Figures and references were made by

    ltsd accuracy --write docs/accuracy.json

which renders, per scene, the MC reference at the "pin" size (96x54, 256 spp in 8 batches,
fixed seeds) into docs/accuracy_refs/SCENE.npz and records LTSD's error figures against it (and
the README table at a larger size). The MC estimator itself is validated independently
(tests/test_mc_validation.py against brute-force quadrature; tests/test_mc_mitsuba.py against
Mitsuba 3). Here only LTSD is rendered and measured against the committed reference: the
figures reproduce exactly on the machine that recorded them, so the tolerance (10% of the
recorded figure) only absorbs rasterizer/driver differences. A regression (error grows) fails;
so does a large improvement, so that the recorded table is re-measured rather than left stale —
in both cases rerun the command above once the change is intended. A changed scene file fails
too (its reference no longer matches).
"""

import json
from pathlib import Path

import pytest

from ltsd.studies.accuracy import pinned_figures, shipped_scenes
from ltsd.gpu.renderer import default_renderer

ACCURACY_JSON = Path(__file__).resolve().parent.parent / "docs" / "accuracy.json"
DOC = json.loads(ACCURACY_JSON.read_text()) if ACCURACY_JSON.is_file() else None
REL_TOL = 0.10
HOW = "re-measure with `ltsd accuracy --write docs/accuracy.json` if the change is intended"


def test_every_shipped_scene_has_recorded_figures():
    assert DOC is not None, f"{ACCURACY_JSON} is missing; {HOW}"
    missing = sorted(set(shipped_scenes()) - set(DOC["scenes"]))
    assert not missing, f"no accuracy figures for {missing}; {HOW}"


@pytest.mark.parametrize("name", shipped_scenes())
def test_ltsd_accuracy_is_pinned(name):
    if DOC is None or name not in DOC["scenes"]:
        pytest.fail(f"no recorded figures for {name}; {HOW}")
    rec = DOC["scenes"][name]["pin"]["errors"]["plus_centroid_transmittance"]
    got = pinned_figures(default_renderer(), name, DOC, ACCURACY_JSON)
    print(f"\n{name}: rel. RMSE {got['rel_rmse']:.4f} (recorded {rec['rel_rmse']:.4f}), "
          f"p99 {got['p99_rel_error']:.4f} (recorded {rec['p99_rel_error']:.4f}); reference noise {rec['reference_noise_rel_rmse']:.4f}")
    for key in ("rel_rmse", "p99_rel_error"):
        tol = REL_TOL * rec[key]
        assert got[key] <= rec[key] + tol, f"{name}: {key} regressed: {got[key]:.4f} > recorded {rec[key]:.4f} + {tol:.4f}; {HOW}"
        assert got[key] >= rec[key] - tol, f"{name}: {key} improved to {got[key]:.4f} from {rec[key]:.4f}; {HOW}"
