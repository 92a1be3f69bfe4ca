"""The viewer's GL pieces that need no window: the tone-mapping display blit (the GLSL twin of
ltsd.image.to_png8, glsl/tonemap.glsl) and the texture upload of an image (the progressive
Monte Carlo accumulation is ltsd.reference.progress).

Both work on any moderngl context, so tests check them headless (EGL) as well as in the window.
"""

from __future__ import annotations

import numpy as np

from ltsd.image import TONE_CURVES
from ltsd.gpu.shaders import Source, build_program, compose, read_glsl


class Blit:
    """Draw linear float textures tone-mapped and sRGB-encoded into the bound framebuffer."""

    def __init__(self, ctx):
        import moderngl

        self.ctx = ctx
        vert = Source(compose(read_glsl("fullscreen.vert"), main_name="fullscreen.vert").text, ["fullscreen.vert"])
        frag = compose(read_glsl("viewer_blit.frag"), main_name="viewer_blit.frag")
        self.prog = build_program(ctx, vertex=vert, fragment=frag)
        self.vao = ctx.vertex_array(self.prog, [])
        self._black = ctx.texture((1, 1), 4, np.array([0, 0, 0, 1], np.float32).tobytes(), dtype="f4")
        self._filter = (moderngl.LINEAR, moderngl.LINEAR)
        self._park_tex = ctx.texture((1, 1), 4)
        self._park = ctx.framebuffer(color_attachments=[self._park_tex])  # a framebuffer to leave bound

    def draw(self, fbo, rect, left, right=None, split: float = 1.0, exposure: float = 0.0, curve: str = "aces",
             scissor=None):
        """rect: (x, y, w, h) in fbo pixels (y from the bottom). left/right: RGBA32F textures
        with rows bottom-up (as the renderer draws them); right shown for x > split * w. Left's
        pixels of alpha < 0.5 (the LTSD pass's lost loop trips) are drawn magenta.
        scissor: only this part of the rect is drawn (the refinement's finished bands)."""
        x, y, w, h = (int(v) for v in rect)
        fbo.use()
        self.ctx.scissor = scissor
        self.ctx.viewport = (x, y, w, h)
        left = left or self._black
        right = right or left
        for tex in (left, right):
            tex.filter = self._filter
        left.use(location=0)
        right.use(location=1)
        p = self.prog
        p["u_left"].value, p["u_right"].value = 0, 1
        p["u_rect"].value = (float(x), float(y), float(w), float(h))
        p["u_split"].value = float(split)
        p["u_exposure"].value = float(exposure)
        p["u_curve"].value = TONE_CURVES.index(curve)
        self.vao.render(vertices=3)
        self.ctx.scissor = None

    def to_png8(self, img: np.ndarray, exposure: float = 0.0, curve: str = "aces") -> np.ndarray:
        """(H, W, 3) linear -> (H, W, 3) uint8 through the GPU blit (the twin of image.to_png8)."""
        h, w = img.shape[:2]
        rgba = np.concatenate([img, np.ones((h, w, 1), np.float32)], axis=2)[::-1]
        tex = self.ctx.texture((w, h), 4, np.ascontiguousarray(rgba, np.float32).tobytes(), dtype="f4")
        out = self.ctx.texture((w, h), 4)
        self._park.use()  # moderngl re-binds the current framebuffer after creating one: keep it valid
        fbo = self.ctx.framebuffer(color_attachments=[out])
        try:
            self.draw(fbo, (0, 0, w, h), tex, exposure=exposure, curve=curve)
            data = np.frombuffer(fbo.read(components=3), np.uint8).reshape(h, w, 3)[::-1].copy()
        finally:
            self._park.use()  # never leave a released framebuffer bound (moderngl rebinds it later)
            fbo.release()
            out.release()
            tex.release()
        return data

    def release(self):
        self.vao.release()
        self.prog.release()
        self._black.release()
        self._park.release()
        self._park_tex.release()


def upload(ctx, tex, img: np.ndarray):
    """Write an (H, W, 3) top-to-bottom image into an RGBA32F texture (created or resized)."""
    h, w = img.shape[:2]
    if tex is None or tex.size != (w, h):
        if tex is not None:
            tex.release()
        tex = ctx.texture((w, h), 4, dtype="f4")
    rgba = np.empty((h, w, 4), np.float32)
    rgba[..., :3] = img[::-1]
    rgba[..., 3] = 1.0
    tex.write(rgba.tobytes())
    return tex
