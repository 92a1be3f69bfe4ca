"""`ltsd export-tables` (issue 17): the exported tables load back bit for bit, and the manifest
describes them. (The standalone ltsd_inscatter.glsl is checked against the numpy twin on
10,000 inputs in tests/maths/test_ltsd_table.py, source "standalone ltsd_inscatter.glsl".)"""

import json

import numpy as np

from ltsd.cli import main
from ltsd.web.export import load_exported, table_manifest
from ltsd.image import read_exr
from ltsd.maths.tables import load_ltc
from ltsd.maths.tables import load_peak
from ltsd.maths.tables import load_ltsd


def test_exported_tables_load_back_bit_for_bit(tmp_path):
    assert main(["export-tables", "-o", str(tmp_path)]) == 0
    back = load_exported(tmp_path)
    ltc = load_ltc().texture_arrays()
    expected = {"ltsd_hg_affine": load_ltsd("affine").texture_data(), "ltsd_hg_paper": load_ltsd("paper").texture_data(),
                "ltsd_hg_peak2": load_peak().texture_data(), "ltc_minv": ltc["u_ltc_minv"], "ltc_amp": ltc["u_ltc_amp"]}
    assert set(back) == set(expected)
    for name, arr in expected.items():
        assert back[name].dtype == np.float32 and np.array_equal(back[name], arr), name
        exr = read_exr(tmp_path / f"{name}.exr")  # RGBA32F, unused channels 0
        assert np.array_equal(exr[..., :arr.shape[2]], arr) and not exr[..., arr.shape[2]:].any(), name
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    for name, m in manifest.items():
        assert m["shape"] == list(expected[name].shape) and m["interpolation"] and m["grid"] and m["channels"]
    glsl = (tmp_path / "ltsd_tables.glsl").read_text()
    assert "LTSD_HG_AFFINE_GRID" in glsl and "LTC_MINV_SIZE" in glsl
    standalone = (tmp_path / "ltsd_inscatter.glsl").read_text()
    directives = {ln.split()[0] for ln in standalone.splitlines() if ln.lstrip().startswith("#")}
    assert not directives & {"#include", "#version", "#line"}, directives
    assert "float analytic_in_scatter(" in standalone and "float analytic_in_scatter_peak(" in standalone
    assert set(table_manifest()) == set(expected)
