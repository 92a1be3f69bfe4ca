"""Rest refinement (issue 24): once the view rests, the full-resolution frame is drawn a band of
rows at a time, as many bands per viewer frame as fit a time budget, so that the window keeps
answering input while it refines.

The bands come from `Renderer.ltsd_bands`, the generator that `Renderer.draw_ltsd` (and so
`ltsd render`) runs to the end in one go: the finished image is the CLI's, bit for bit. Each
pass starts with a one-row band; its time sets how many rows the next bands of that pass get.
No window is needed: tests/viewer/test_viewer.py runs it headless.
"""

from __future__ import annotations

import time

from ltsd.gpu.renderer import BandProgress, Renderer, budget_ran_out
from ltsd.scene import Scene


class Refinement:
    """The full-resolution LTSD frame of `scene` in a float texture of its own (`tex`, rows
    bottom-up as the renderer draws them), drawn by `advance` within a budget per call."""

    def __init__(self, renderer: Renderer, scene: Scene):
        self.renderer = renderer
        ctx = renderer.ctx
        renderer.check_size(scene, scene.width, scene.height)
        self.size = (scene.width, scene.height)
        self.tex = ctx.texture(self.size, 4, dtype="f4")
        self.fbo = ctx.framebuffer(color_attachments=[self.tex])
        self._bands = renderer.ltsd_bands(scene, self.fbo, purpose="refine ", first_rows=1)
        self.progress: BandProgress | None = None
        self.done = False
        self.ms = 0.0        # drawing time so far (the full frame's time once done)
        self.bands = 0
        self.lost_pixels = None  # once done: pixels whose loops the driver cut short (shown magenta)
        self._ms_per_row = None

    @property
    def fraction(self) -> float:
        return 1.0 if self.done else (self.progress.fraction if self.progress else 0.0)

    @property
    def final_rows(self) -> int:
        """Rows of the finished image done, from the top."""
        return self.size[1] if self.done else (self.progress.final_rows if self.progress else 0)

    def advance(self, budget_ms: float) -> None:
        """Draw bands until `budget_ms` is spent (at least one band per call, so it always
        progresses); the next band is sized from the last one's time per row."""
        ctx = self.renderer.ctx
        t0 = time.perf_counter()
        first = True
        while not self.done:
            left = budget_ms - 1000.0 * (time.perf_counter() - t0)
            if not first and left < (self._ms_per_row or 0.0) + 1e-3:
                break
            rows = max(1, int(left / self._ms_per_row)) if self._ms_per_row else 1
            t = time.perf_counter()
            p = next(self._bands) if self.progress is None else self._bands.send(rows)
            ctx.finish()  # the band's real time (the GPU runs asynchronously otherwise)
            ms = 1000.0 * (time.perf_counter() - t)
            same_pass = self.progress is not None and p.index == self.progress.index
            self._ms_per_row = ms / max(1, p.rows - (self.progress.rows if same_pass else 0))
            self.progress, self.ms, self.bands, first = p, self.ms + ms, self.bands + 1, False
            self.done = p.index == p.passes - 1 and p.rows == p.height
        if self.done and self.lost_pixels is None:  # read once
            self.lost_pixels = budget_ran_out(self.renderer.read_rgba(self.fbo, *self.size))

    def release(self) -> None:
        self._bands.close()
        self.fbo.release()
        self.tex.release()


class ViewerRefinement:
    """The viewer's side of it (mixed into ltsd.viewer.window.Viewer, as its input and panel
    are): which N the moving frame has, when the view rests, what is on screen."""

    def coarse_N(self) -> int:
        """N of the frame drawn while the view changes: the scene's, halved (never below 4)
        while auto scale's budget binds; the rested frame has the scene's N."""
        N = self.state.scene.N
        return max(4, N // 2) if self.auto_scale and self.low_N and N > 4 else N

    def _coarse_is_full(self) -> bool:
        s = self.state.scene
        return (self.display_size() == (s.width, s.height) and self.airlight_scale() == s.airlight_scale
                and self.coarse_N() == s.N)

    def _refine_wanted(self) -> bool:
        """Whether a full-resolution frame is still to be drawn (or to be started once at rest)."""
        return (self.refine_on and self._needs_ltsd() and not self._coarse_is_full()
                and not (self._refine is not None and self._refine.done))

    @property
    def refined(self) -> bool:
        """The full-resolution frame at the scene's N is on screen (or the LTSD frame is it)."""
        if not self._needs_ltsd():
            return False
        return self._coarse_is_full() or (self._refine is not None and self._refine.done)

    def on_screen(self) -> dict:
        """The LTSD image on screen: its size, scale, N and air-light scale."""
        s = self.state.scene
        if self.refined and self._refine is not None:
            return {"size": [s.width, s.height], "scale": 1.0, "N": s.N, "airlight_scale": s.airlight_scale}
        return {"size": list(self.display_size()), "scale": self.scale, "N": self.coarse_N(),
                "airlight_scale": self.airlight_scale()}

    def _moving(self) -> bool:
        return any(self._drag.values()) or self._keys_held()

    def _drop_refinement(self):
        if self._refine is not None:
            self._refine.release()
            self._refine = None

    def _refine_step(self):
        """Start the full-resolution frame once the view has rested, and draw its next bands."""
        if not self.refine_on:
            self._drop_refinement()
        if not self._refine_wanted():
            return
        if self._refine is None:
            if self._moving() or time.perf_counter() - self._changed_at < self.rest_s:
                return
            self._refine = Refinement(self.renderer, self.state.scene)
        self._refine.advance(0.5 * self.target_ms)
        self.ctx.screen.use()
