"""LTSD's accuracy on every shipped scene against the deterministic references (96 x 54,
docs/accuracy_refs/deterministic; their own accuracy: tests/reference/test_deterministic.py).

- Correctness (issue 16's acceptance): with the default switches, rel. RMSE (RMSE / RMS over
  pixels x channels, linear) at N = 8 <= 2 % and at N = 16 <= 1 %, for the air-light alone and for
  the whole image.
- Regression pins: the figures docs/accuracy.json records (`ltsd accuracy --write
  docs/accuracy.json`; the README table) reproduce to 5 % of themselves + 0.01 %: rendering is
  deterministic, so only driver differences enter. A change that moves them fails, both ways,
  so that the recorded table is re-measured rather than left stale.
"""

import json

import pytest

from ltsd.gpu.renderer import default_renderer
from ltsd.scene import load_scene, shipped_scenes
from ltsd.studies.reference_accuracy import errors_at, smallest_N
from paths import REPO

ROOT = REPO
REFS = ROOT / "docs" / "accuracy_refs" / "deterministic"
DOC = json.loads((ROOT / "docs" / "accuracy.json").read_text())
BOUND = {8: 0.02, 16: 0.01}
HOW = "re-measure with `ltsd accuracy --write docs/accuracy.json` if the change is intended"


@pytest.fixture(scope="module")
def renderer():
    return default_renderer()


def figures(renderer, name, N):
    return errors_at(renderer, name, REFS, (N,))[str(N)]


@pytest.mark.parametrize("N", sorted(BOUND))
@pytest.mark.parametrize("name", shipped_scenes())
def test_default_switches_meet_the_bound(renderer, name, N):
    e = figures(renderer, name, N)
    print(f"\n{name} N = {N}: air-light {e['air']:.3%}, whole image {e['total']:.3%}")
    assert e["air"] <= BOUND[N] and e["total"] <= BOUND[N]


def test_every_shipped_scene_is_recorded():
    assert set(DOC["scenes"]) == set(shipped_scenes()), HOW


@pytest.mark.parametrize("name", shipped_scenes())
def test_recorded_figures_reproduce(renderer, name):
    """Regression pin (the recorded figures are this code's own output)."""
    for N, rec in DOC["scenes"][name]["after"]["N"].items():
        got = figures(renderer, name, int(N))
        for key in ("air", "total"):
            tol = 0.05 * rec[key] + 1e-4
            assert abs(got[key] - rec[key]) <= tol, f"{name} N={N} {key}: {got[key]:.5f} vs recorded {rec[key]:.5f}; {HOW}"


@pytest.mark.parametrize("name", shipped_scenes())
def test_scene_files_set_the_smallest_N_within_1_percent(name):
    """Each shipped scene's render.N is the smallest recorded N whose whole image and
    air-light are within 1% of the reference (the figures the pins above re-measure)."""
    assert load_scene(name).N == smallest_N(DOC["scenes"][name]["after"]["N"])
