"""One entry point for every rendering method (LTSD or the Monte Carlo reference), used by
the CLI, the viewer, the Python API and the tests."""

from __future__ import annotations

from ltsd.errors import UserError
from ltsd.gpu.renderer import default_renderer
from ltsd.reference.mc import render_mc


def render_with_method(scene, method: str, spp: int | None, **kw):
    """The one entry point of the CLI, the viewer and the tests for any method."""
    r = default_renderer()
    r.check_size(scene, scene.width, scene.height)  # issue 8: GL limits, before any allocation
    if method == "ltsd":
        return r.render(scene)
    if method == "mc":
        return render_mc(r, scene, spp=spp, **kw)
    raise UserError(f"--method {method!r}: choose ltsd or mc")
