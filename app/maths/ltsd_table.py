"""numpy twin of glsl/ltsd_table.glsl: the LTSD integral of a world-oriented light polygon with
its parameters looked up in the shipped table as the shader does (ltsd_fetch's twin is
ltsd.maths.tables.LTSDTable.params; with the two-lobe peak table, ltsd_peak.glsl's)."""

from __future__ import annotations

from ltsd.maths.ltsd import ltsd_integral
from ltsd.maths.ltsd_peak import ltsd_integral_peak_local
from ltsd.maths.polygon import to_local
from ltsd.maths.tables import load_ltsd, load_peak
from ltsd.scene import ACCURACY_DEFAULTS, PEAK_LOBES


def analytic_in_scatter(P_world, wo, g, form: str = "affine", peak: str | None = None) -> float:
    """Closed-form integral_A p over a light polygon (relative to the medium point, world
    orientation; wo the unit direction toward the camera), the parameters looked up in the shipped
    table exactly as the shader does: the twin of glsl analytic_in_scatter (ltsd_table.glsl), or
    with peak="two" and the affine form of analytic_in_scatter_peak (ltsd_peak.glsl).
    peak=None: the renderer's default (render.peak). With explicit parameters in the wo-frame:
    ltsd.maths.ltsd.ltsd_integral."""
    peak = ACCURACY_DEFAULTS["peak"] if peak is None else peak
    if peak not in PEAK_LOBES:
        raise ValueError(f"peak must be one of {PEAK_LOBES}, got {peak!r}")
    if peak == "two" and form == "affine":
        rows, lobe2 = load_peak().params(g)
        return ltsd_integral_peak_local(to_local(P_world, wo), rows, lobe2)

    params = load_ltsd(form).params(g)
    # table rows are affine (paper-form tables store their affine equivalents), as in the shader
    return ltsd_integral(to_local(P_world, wo), params)
