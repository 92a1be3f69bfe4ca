"""Headless OpenGL >= 4.3 core contexts (EGL first, then whatever glcontext offers)."""

from __future__ import annotations

import moderngl

REQUIRED_GL = 430

_MISSING_HELP = (
    "could not create an OpenGL {req_major}.{req_minor} core context.\n"
    "Tried: {tried}.\n"
    "Headless rendering needs EGL with a Mesa driver; on Debian/Ubuntu install:\n"
    "    apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri\n"
    "(Mesa's llvmpipe software rasterizer provides GL 4.5 without a GPU.)"
)


class GLContextError(RuntimeError):
    """No OpenGL context of the required version could be created."""


def create_context(require: int = REQUIRED_GL) -> moderngl.Context:
    """Create a standalone (offscreen) GL context of at least version `require` (e.g. 430)."""
    attempts = [dict(backend="egl"), dict()]  # EGL, then the platform default (GLX/WGL/CGL)
    tried = []
    for kwargs in attempts:
        label = kwargs.get("backend", "default backend")
        try:
            ctx = moderngl.create_standalone_context(require=require, **kwargs)
        except Exception as exc:  # glcontext raises plain Exceptions with driver text
            tried.append(f"{label} ({str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__})")
            continue
        if ctx.version_code < require:
            tried.append(f"{label} (got GL {ctx.version_code})")
            ctx.release()
            continue
        return ctx
    raise GLContextError(
        _MISSING_HELP.format(req_major=require // 100, req_minor=(require // 10) % 10, tried="; ".join(tried))
    )


def describe(ctx: moderngl.Context) -> dict:
    """Renderer facts worth printing: vendor, renderer, version string and limits."""
    info = ctx.info
    return {
        "vendor": info.get("GL_VENDOR", "?"),
        "renderer": info.get("GL_RENDERER", "?"),
        "version": info.get("GL_VERSION", "?"),
        "version_code": ctx.version_code,
        "max_texture_size": info.get("GL_MAX_TEXTURE_SIZE"),
        "max_viewport_dims": info.get("GL_MAX_VIEWPORT_DIMS"),
    }
