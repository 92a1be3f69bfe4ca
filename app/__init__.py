"""LTSD single scattering: fog lit by polygonal area lights, in one GLSL 4.3 pass.

After "Linearly Transformed Spherical Distributions for Interactive Single Scattering with
Area Lights" (Aakash KT, Ishaan Shah, P. J. Narayanan, CGF 2025). Conventions: SPEC.md §2.
"""

__version__ = "0.1.0"


def load_scene(path=None):
    """Read and validate a scene file (path or shipped scene name; None = the default scene)."""
    # lazy, as in render: `import ltsd` loads no subpackage (ltsd.scene imports ltsd.errors, and
    # every subpackage imports ltsd, so a module-level import here would be a cycle)
    from ltsd.scene import load_scene as _load

    return _load(path)


def render(scene=None, method="ltsd", spp=None, **overrides):
    """Render a scene (a Scene, a path, or None for the default) -> (H, W, 3) float32 radiance.

    method: "ltsd" (Algorithm 1) or "mc" (the Monte Carlo reference, `spp` samples per pixel).
    overrides: width, height, N, g, exposure, tone, form, mode, or dotted TOML keys as in
    `ltsd render --set` (e.g. **{"medium.sigma_s": 0.2})."""
    from ltsd.scene import Scene  # lazy: see load_scene

    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    if overrides:
        scene = scene.with_overrides(**overrides)
    return render_with_method(scene, method, spp)


def render_with_method(scene, method: str, spp: int | None, **kw):
    """The one entry point of the CLI, the viewer and the tests for any method: "ltsd" (the
    renderer) or "mc" (the Monte Carlo reference, `spp` samples per pixel; kw: its settings)."""
    from ltsd.errors import UserError  # lazy: see load_scene
    from ltsd.gpu.renderer import default_renderer  # lazy: see load_scene
    from ltsd.reference.mc import render_mc  # lazy: see load_scene

    r = default_renderer()
    r.check_size(scene, scene.width, scene.height)  # issue 8: GL limits, before any allocation
    if method == "ltsd":
        return r.render(scene)
    if method == "mc":
        return render_mc(r, scene, spp=spp, **kw)
    raise UserError(f"--method {method!r}: choose ltsd or mc")
