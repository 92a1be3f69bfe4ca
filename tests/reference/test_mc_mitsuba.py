"""Cross-check of our Monte Carlo reference with Mitsuba 3 (optional: marker `mitsuba`).

Runs when the `mitsuba` package imports in this interpreter, or when LTSD_MITSUBA_PYTHON names
another Python that has it (e.g. a separate venv: `python -m venv /tmp/mi && /tmp/mi/bin/pip
install mitsuba numpy`); skipped otherwise. Select or deselect with `-m mitsuba` / `-m "not mitsuba"`.

Same scene both sides, as ltsd.reference.mitsuba_export writes it: volpath max_depth 2 (single scattering +
direct lighting), shadows (Mitsuba always traces them), diffuse surfaces, box pixel filter.
Both renderers are unbiased estimators of the same pixel values, so with independent batches of
each: the image means agree within 3 combined standard errors, and the per-pixel z-scores have
mean square consistent with pure noise (for t-statistics with 7 degrees of freedom E[z^2] = 1.4,
s.d. of the mean over 576 pixels ~0.12; bound 1.9).
"""

import os

import numpy as np
import pytest

import ltsd
from ltsd.image import LUMA
from ltsd.reference.mc import render_mc_batches
from ltsd.reference.mitsuba_export import export_scene, have_mitsuba, render_mitsuba, render_mitsuba_subprocess
from ltsd.gpu.renderer import default_renderer

pytestmark = pytest.mark.mitsuba
BATCHES = 8


def _mitsuba_batches(xml, spp, tmp_path):
    if have_mitsuba():
        return np.stack([render_mitsuba(xml, spp, seed=b) for b in range(BATCHES)])
    py = os.environ.get("LTSD_MITSUBA_PYTHON")
    if not py:
        pytest.skip("mitsuba not installed (pip install mitsuba, or set LTSD_MITSUBA_PYTHON)")
    return np.stack([render_mitsuba_subprocess(py, xml, spp, tmp_path / f"b{b}.npy", seed=b) for b in range(BATCHES)])


@pytest.mark.parametrize("name", ["default", "halo"])
def test_mc_agrees_with_mitsuba(name, tmp_path):
    scene = ltsd.load_scene(name).with_overrides(width=32, height=18)
    xml = export_scene(scene, tmp_path / "scene", spp=512)
    Mi = _mitsuba_batches(xml, 512, tmp_path) @ LUMA
    _, _, B = render_mc_batches(default_renderer(), scene, spp=BATCHES * 1024, batches=BATCHES, seed=3,
                                shadows=True, diffuse_only=True, pixel_filter="box")
    Ours = B @ LUMA
    mm, mo = Mi.mean(0), Ours.mean(0)
    se2 = Mi.var(0, ddof=1) / BATCHES + Ours.var(0, ddof=1) / BATCHES
    z = (mm - mo) / np.sqrt(se2)
    gm, go = Mi.mean(axis=(1, 2)), Ours.mean(axis=(1, 2))
    g_se = np.sqrt(gm.var(ddof=1) / BATCHES + go.var(ddof=1) / BATCHES)
    mse = np.mean((mm - mo) ** 2)
    print(f"\n{name}: image mean Mitsuba {gm.mean():.6g}, ours {go.mean():.6g} (ratio {gm.mean() / go.mean():.4f}, "
          f"{(gm.mean() - go.mean()) / g_se:+.2f} s.e.); rel. RMSE {np.sqrt(mse) / mo.mean():.2%} "
          f"(noise {np.sqrt(se2.mean()) / mo.mean():.2%}, debiased {np.sqrt(max(mse - se2.mean(), 0)) / mo.mean():.2%}); "
          f"mean z^2 {np.mean(z ** 2):.2f}, max |z| {np.abs(z).max():.1f}")
    assert abs(gm.mean() - go.mean()) < 3 * g_se
    assert np.mean(z ** 2) < 1.9
