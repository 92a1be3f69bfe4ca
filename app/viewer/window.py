"""`ltsd view [SCENE]`: an interactive window (glfw + Dear ImGui via imgui-bundle) over the same
Renderer as the CLI.

The scene is drawn by `Renderer.draw_ltsd` (the LTSD pass) into the renderer's float target at
`render scale` x the scene's resolution, copied to a display texture, and tone-mapped into the
window by a small blit (glsl/viewer_blit.frag, whose tone curve is the GLSL twin of
ltsd.image.to_png8). The scene is re-rendered only when something that changes the image
changed; exposure and tone curve are display-only. While the view changes, auto scale (on a
software rasterizer) keeps that frame within `target_ms`, with N halved (never below 4) while the
budget binds; once nothing has changed for `rest_s`, the full-resolution frame at the scene's N
is drawn in bands within half the budget per frame (ltsd.viewer.refine), over the coarse one. The Monte Carlo mode accumulates batches of
`ltsd.reference.mc.render_mc` while nothing changes. Screenshots render at the scene's full resolution
through `Renderer.render` (or `render_mc` with the accumulated spp) and are written by
`ltsd.image.save_image`, with the state as a TOML scene beside them — exactly what
`ltsd render SHOT.toml -o SHOT.png` writes.

`--script FILE` drives the viewer without a person (tests, docs): one command per line, see
SCRIPT_HELP.
"""

from __future__ import annotations

import ctypes
import dataclasses
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from ltsd.errors import UserError
from ltsd.gpu.renderer import LoopBudgetError, Renderer
from ltsd.image import atomic_write, save_image
from ltsd.reference.mc import render_mc
from ltsd.reference.progress import MCProgress, ShadowProgress
from ltsd.reference.shadows import render_shadowed
from ltsd.viewer.controls import PANEL_W
from ltsd.viewer.display import Blit, upload
from ltsd.viewer.input import ViewerInput
from ltsd.viewer.panel import ViewerPanel
from ltsd.viewer.refine import ViewerRefinement
from ltsd.viewer.script import Script
from ltsd.viewer.state import ViewerState


def _software(ctx) -> bool:
    r = ctx.info.get("GL_RENDERER", "").lower()
    return any(k in r for k in ("llvmpipe", "softpipe", "swrast", "software"))


class Viewer(ViewerInput, ViewerPanel, ViewerRefinement):
    def __init__(self, scene=None, *, overrides=None, size=None, scale=None, panel=True, display="ltsd",
                 script=None, out_dir=".", save_path=None, title="ltsd view", shadows="none"):
        self.state = ViewerState(scene)
        if shadows == "analytic":  # the LTSD display's own shadows: render.shadows, toggled in the panel
            overrides = {"shadows": "analytic", **(overrides or {})}
            shadows = "none"
        for k, v in (overrides or {}).items():
            if not self.state.set(k, v):
                raise UserError(self.state.error)
        self.size, self.panel, self.title = size, panel, title
        self.scale = 1.0 if scale is None else float(scale)
        self.auto_airlight_scale = 1  # auto scale's air-light scale (render.airlight_scale is the floor)
        self.auto_scale = scale is None  # decided once the GL renderer is known
        self.target_ms = 250.0
        self.refine_on = True  # rest refinement (issue 24)
        self.rest_s = 0.25     # the view rests once nothing changed for this long
        self.low_N = False     # N halved while the frame budget binds (auto scale only)
        self.watch = False     # script `watch`: print each change of the state, timed
        self._refine = None
        self._changed_at = 0.0
        self._watched_version = None
        self.display = display
        self.shadows = shadows  # "ratio": the progressive channel is the shadow ratio estimator (issue 9)
        self.split = 0.5
        self.show_help = False
        self.out_dir = Path(out_dir)
        stem = self.state.path.stem
        self.save_path = str(save_path or Path(out_dir) / f"{stem}-view.toml")
        self.shot_count = 0
        self.status = ""
        self.script = Script(script, self) if script else None
        self.mc_max_spp = 4096
        self.expand_all = False  # script `expand`: open every panel section (tests, docs)
        self.frame = 0
        self.gl_errors: list[str] = []
        self.render_ms = 0.0
        self.renders = 0  # LTSD passes drawn (only when something that changes the image changed)
        self.ui_ms = 0.0
        self._rendered_key = None
        self._mc_key = None
        self._drag = {0: False, 1: False, 2: False}
        self._pending_shot = None
        self._grabs = []
        self._should_close = False
        self.exit_code = 0

    # ================================================================== window + GL
    def _open(self):
        import glfw
        import imgui_bundle  # noqa: F401  (first: glfw must load imgui-bundle's libglfw)
        import moderngl
        from imgui_bundle import imgui

        self.imgui, self.glfw = imgui, glfw
        glfw.set_error_callback(lambda code, msg: print(f"ltsd view: GLFW error {code}: {msg.decode(errors='replace') if isinstance(msg, bytes) else msg}", file=sys.stderr))
        if not glfw.init():
            raise UserError("view: could not initialise GLFW (no display? set DISPLAY, or run under xvfb-run)")
        glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 4)
        glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
        glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
        glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
        glfw.window_hint(glfw.SRGB_CAPABLE, False)
        glfw.window_hint(glfw.SAMPLES, 0)
        s = self.state.scene
        if self.size:
            w, h = self.size
        else:
            aw = 960
            w, h = (PANEL_W if self.panel else 0) + aw, max(540, min(900, int(aw * s.height / s.width)))
        self.window = glfw.create_window(int(w), int(h), self.title, None, None)
        if not self.window:
            glfw.terminate()
            raise UserError("view: could not open a window with an OpenGL 4.3 core context")
        glfw.make_context_current(self.window)
        glfw.swap_interval(0 if self.script else 1)
        self.ctx = moderngl.create_context(require=430)
        self.renderer = Renderer(ctx=self.ctx)
        self.blit = Blit(self.ctx)
        self.renderer.ltsd_program(self.state.scene)  # compile now: the first frame time is then a render time
        if self.auto_scale:
            self.auto_scale = _software(self.ctx)
            self.scale = 0.2 if self.auto_scale else 1.0
            self.low_N = self.auto_scale
        self.render_mc, self.mc_error = render_mc, None  # mc: None once a Monte Carlo step has failed
        self.mc = ShadowProgress() if self.shadows == "ratio" else MCProgress(render_mc)
        self.ltsd_tex = self.ltsd_fbo = self.mc_tex = None

        imgui.create_context()
        io = imgui.get_io()
        io.set_ini_filename(None)  # no imgui.ini left in the working directory
        self.win_addr = ctypes.cast(self.window, ctypes.c_void_p).value
        imgui.backends.glfw_init_for_opengl(self.win_addr, True)
        imgui.backends.opengl3_init("#version 430")
        xid = self.x11_window()
        print(f"ltsd view: {self.ctx.info.get('GL_RENDERER', '?')}, GL {self.ctx.version_code}"
              + (f"; x11 window {xid:#x}" if xid else ""), flush=True)

    def x11_window(self) -> int:
        try:
            return int(self.glfw.get_x11_window(self.window))
        except Exception:
            return 0

    def _close(self):
        imgui, glfw = self.imgui, self.glfw
        self.ctx.finish()
        self._check_gl("before shutdown")
        imgui.backends.opengl3_shutdown()
        imgui.backends.glfw_shutdown()
        imgui.destroy_context()
        self._drop_refinement()
        for t in (self.ltsd_fbo, self.ltsd_tex, self.mc_tex):
            if t is not None:
                t.release()
        self.blit.release()
        self._check_gl("shutdown")
        glfw.destroy_window(self.window)
        glfw.terminate()

    def _check_gl(self, where):
        err = self.ctx.error
        if err != "GL_NO_ERROR":
            msg = f"GL error {err} ({where}, frame {self.frame})"
            self.gl_errors.append(msg)
            print(f"ltsd view: {msg}", file=sys.stderr, flush=True)

    # ================================================================== main loop
    def run(self) -> int:
        self._open()
        glfw, imgui = self.glfw, self.imgui
        try:
            last = time.perf_counter()
            while not glfw.window_should_close(self.window) and not self._should_close:
                busy = (self._needs_render() or self._mc_active() or self.script is not None or self._refine_wanted()
                        or self._pending_shot is not None or self._keys_held() or any(self._drag.values()))
                if busy:
                    glfw.poll_events()
                else:
                    glfw.wait_events_timeout(0.1)  # idle: no CPU spent, no re-render
                now = time.perf_counter()
                dt, last = now - last, now
                self._frame(dt)
                self.ui_ms = 0.9 * self.ui_ms + 100.0 * dt if self.frame > 1 else 1000.0 * dt
        finally:
            self._close()
        n = len(self.gl_errors)
        print(f"ltsd view: closed after {self.frame} frames; GL errors: {n}", flush=True)
        if n and not self.exit_code:
            self.exit_code = 1
        return self.exit_code

    def _frame(self, dt):
        imgui, ctx = self.imgui, self.ctx
        if self.script is not None:
            self.script.step()
        imgui.backends.opengl3_new_frame()
        imgui.backends.glfw_new_frame()
        imgui.new_frame()
        self._input(dt)
        if self.watch and self.state.version != self._watched_version:
            self._watched_version = self.state.version
            r = self._refine
            print(f"ltsd view: changed {time.time():.4f} frame {self.frame} refining "
                  f"{r is not None and not r.done} {0.0 if r is None else r.fraction:.3f}", flush=True)
        if self.panel:
            self._panel()
        if self.show_help:
            self._help()
        if self._pending_shot is not None:
            self._overlay_text("Rendering screenshot at full resolution ...")
        imgui.render()

        self._update_images()
        fbw, fbh = self.glfw.get_framebuffer_size(self.window)
        screen = ctx.screen
        screen.use()
        ctx.scissor = None
        ctx.viewport = (0, 0, fbw, fbh)
        ctx.clear(0.09, 0.09, 0.1, 1.0)
        rect = self.image_rect()
        tone = dict(exposure=self.state.scene.exposure, curve=self.state.scene.tone)
        refined = self._refine is not None and self._refine.done
        if self.display == "ltsd" or self.mc is None:
            self.blit.draw(screen, rect, self._refine.tex if refined else self.ltsd_tex, **tone)
            rows = 0 if refined or self._refine is None else self._refine.final_rows
            if rows:  # the finished bands (from the top) over the coarse frame
                x, y, w, h = rect
                top = round(h * rows / self._refine.size[1])
                self.blit.draw(screen, rect, self._refine.tex, scissor=(x, y + h - top, w, top), **tone)
        elif self.display == "mc":
            self.blit.draw(screen, rect, self.mc_tex, **tone)
        else:
            self.blit.draw(screen, rect, self._refine.tex if refined else self.ltsd_tex, self.mc_tex, split=self.split, **tone)
        ctx.viewport = (0, 0, fbw, fbh)
        imgui.backends.opengl3_render_draw_data(imgui.get_draw_data())
        for path, only_image in self._grabs:
            self._grab(path, only_image)
        self._grabs = []
        self.glfw.swap_buffers(self.window)
        self._check_gl("frame")
        self.frame += 1
        if self._pending_shot is not None and self._pending_shot[1] < self.frame:
            paths = self._pending_shot[0]
            self._pending_shot = None
            try:
                self.screenshot(paths)
            except (UserError, LoopBudgetError) as exc:  # the latter: Renderer.render refused the image
                self.status = str(exc)
                print(f"ltsd view: {exc}", file=sys.stderr, flush=True)

    # ================================================================== images
    def display_size(self) -> tuple[int, int]:
        s = self.state.scene
        return max(1, round(s.width * self.scale)), max(1, round(s.height * self.scale))

    def image_rect(self):
        """(x, y, w, h) of the image in framebuffer pixels, y from the bottom."""
        fbw, fbh = self.glfw.get_framebuffer_size(self.window)
        x0 = self._panel_px() if self.panel else 0
        aw, ah = max(1, fbw - x0), max(1, fbh)
        s = self.state.scene
        k = min(aw / s.width, ah / s.height)
        w, h = max(1, round(s.width * k)), max(1, round(s.height * k))
        return x0 + (aw - w) // 2, (ah - h) // 2, w, h

    def _panel_px(self) -> int:
        fbw, _ = self.glfw.get_framebuffer_size(self.window)
        ww, _ = self.glfw.get_window_size(self.window)
        return int(PANEL_W * (fbw / max(1, ww)))

    def _render_key(self):
        raw = json.loads(json.dumps(self.state.scene.raw, default=float))
        r = raw.get("render", {})
        r.pop("exposure", None), r.pop("tone", None)  # display-only: no re-render
        return json.dumps(raw, sort_keys=True), self.display_size(), self.airlight_scale(), self.coarse_N()

    def airlight_scale(self) -> int:
        """The air-light's scale: the scene's render.airlight_scale, raised by auto scale."""
        return max(self.state.scene.airlight_scale, self.auto_airlight_scale)

    def _needs_ltsd(self) -> bool:
        return self.display != "mc" or self.mc is None

    def _needs_render(self) -> bool:
        return self._needs_ltsd() and self._render_key() != self._rendered_key

    def _mc_active(self) -> bool:
        return self.mc is not None and self.display != "ltsd" and self.mc.spp < self.mc_max_spp

    def _update_images(self):
        key = self._render_key()
        dw, dh = key[1]
        scene = dataclasses.replace(self.state.scene, width=dw, height=dh, airlight_scale=self.airlight_scale(),
                                    N=self.coarse_N())
        if key != self._rendered_key and self._needs_ltsd():  # (MC-only display: LTSD waits)
            self._rendered_key = key
            r = self.renderer
            t = time.perf_counter()
            fbo = r.draw_ltsd(scene)  # the CLI's passes (Renderer.render)
            if self.ltsd_tex is None or self.ltsd_tex.size != (dw, dh):
                for x in (self.ltsd_fbo, self.ltsd_tex):
                    if x is not None:
                        x.release()
                self.ltsd_tex = self.ctx.texture((dw, dh), 4, dtype="f4")
                self.ltsd_fbo = self.ctx.framebuffer(color_attachments=[self.ltsd_tex])
            self.ctx.copy_framebuffer(self.ltsd_fbo, fbo)
            self.ctx.finish()
            self.render_ms = 1000 * (time.perf_counter() - t)
            self.renders += 1
            self.ctx.screen.use()
            self._changed_at = time.perf_counter()
            self._drop_refinement()
            self._auto_scale()
        self._refine_step()
        if self.mc is None or self.display == "ltsd":
            return
        if key != self._mc_key:
            self._mc_key = key
            self.mc.reset()
        if self.mc.spp < self.mc_max_spp:
            try:
                img = self.mc.step(self.renderer, scene)
            except Exception as exc:  # the MC module is young: show why, keep the viewer alive
                self.mc_error = f"Monte Carlo failed: {type(exc).__name__}: {exc}"
                print(f"ltsd view: {self.mc_error}", file=sys.stderr)
                self.mc, self.display = None, "ltsd"
                self.ctx.screen.use()
                return
            self.ctx.screen.use()

            self.mc_tex = upload(self.ctx, self.mc_tex, img)

    def _auto_scale(self):
        if not self.auto_scale:
            return
        ms, t = self.render_ms, self.target_ms
        if ms > 2.0 * t and self.auto_airlight_scale < 4:
            # first the air-light at a lower resolution (surfaces stay sharp), then the whole image
            self.auto_airlight_scale *= 2
        elif ms > 2.0 * t or (ms < 0.4 * t and self.scale < 1.0):
            self.scale = float(np.clip(self.scale * math.sqrt(t / max(ms, 1e-3)), 0.05, 1.0))
        elif ms < 0.4 * t and self.auto_airlight_scale > 1:
            self.auto_airlight_scale //= 2
        N = self.state.scene.N
        if self.scale < 1.0 or self.auto_airlight_scale > 1:
            self.low_N = True  # the budget binds: the moving frame takes half of N
        elif self.low_N and ms * N / self.coarse_N() < 0.4 * t:
            self.low_N = False  # the scene's N fits the budget at full scale

    # ================================================================== screenshots / saving
    def next_shot_paths(self) -> list[Path]:
        stem = self.state.path.stem
        while True:
            self.shot_count += 1
            base = self.out_dir / f"{stem}-{self.shot_count:03d}"
            if not base.with_suffix(".png").exists():
                break
        try:
            import OpenEXR  # noqa: F401
            lin = ".exr"
        except ImportError:
            lin = ".npy"
        return [base.with_suffix(".png"), base.with_suffix(lin), base.with_suffix(".toml")]

    def request_screenshot(self, paths=None):
        self._pending_shot = (paths or self.next_shot_paths(), self.frame)

    def screenshot(self, paths) -> list[Path]:
        """Render the current state at the scene's resolution, as `ltsd render` does, and write
        it: .png (tone-mapped), .exr/.npy (linear), .toml (the state). In MC display the image
        is `render_mc` with the accumulated spp (as `ltsd render --method mc --spp S`)."""
        scene = self.state.scene
        paths = [Path(p) for p in paths]
        t = time.perf_counter()
        if self.display == "mc" and self.mc is not None and self.shadows == "ratio":
            spp = max(1, self.mc.spp)
            img = render_shadowed(self.renderer, scene, spp=spp, denoise=True)
            how = f"--shadows ratio --spp {spp}"
        elif self.display == "mc" and self.mc is not None:
            spp = max(1, self.mc.spp)
            img = self.render_mc(self.renderer, scene, spp=spp)
            how = f"--method mc --spp {spp}"
        else:
            img = self.renderer.render(scene)
            how = ""
        self.ctx.screen.use()
        written = []
        for p in paths:
            try:
                if p.suffix.lower() == ".toml":
                    self.state.save(p)
                else:
                    save_image(img, p, exposure=scene.exposure, curve=scene.tone)
            except (RuntimeError, ValueError, OSError) as exc:  # no OpenEXR, bad suffix, unwritable
                raise UserError(f"screenshot {p}: {exc}") from None
            written.append(p)
        toml = next((p for p in paths if p.suffix.lower() == ".toml"), None)
        imgs = [p for p in paths if p.suffix.lower() != ".toml"]
        cli = f"ltsd render {toml} {how} -o {imgs[0]}" if toml and imgs else ""
        self.status = f"wrote {', '.join(str(p) for p in written)} ({scene.width}x{scene.height}, {time.perf_counter() - t:.2f} s)"
        print(f"ltsd view: {self.status}" + (f"; reproduce with: {' '.join(cli.split())}" if cli else ""), flush=True)
        return written

    def save(self, path=None):
        try:
            p = self.state.save(path or self.save_path)
        except OSError as exc:
            self.status = f"could not save {path or self.save_path}: {exc}"
            print(f"ltsd view: {self.status}", file=sys.stderr, flush=True)
            return
        self.status = f"saved {p} (render it: ltsd render {p})"
        print(f"ltsd view: {self.status}", flush=True)

    def reload(self):
        try:
            self.state.reload()
            self.status = f"reloaded {self.state.path}"
        except Exception as exc:
            self.status = f"reload failed: {exc}"
        print(f"ltsd view: {self.status}", flush=True)

    def _grab(self, path, only_image=False):
        from PIL import Image

        fbw, fbh = self.glfw.get_framebuffer_size(self.window)
        vp = self.image_rect() if only_image else (0, 0, fbw, fbh)
        # ctx.screen.read() raises GL_INVALID_OPERATION on the default framebuffer (moderngl
        # selects a colour attachment as read buffer): blit the back buffer to an fbo and read that
        tex = self.ctx.texture((fbw, fbh), 4)
        fbo = self.ctx.framebuffer(color_attachments=[tex])
        try:
            self.ctx.copy_framebuffer(fbo, self.ctx.screen)
            data = np.frombuffer(fbo.read(viewport=vp, components=3), np.uint8)
        finally:
            self.ctx.screen.use()
            fbo.release()
            tex.release()
        img = data.reshape(vp[3], vp[2], 3)[::-1].copy()
        atomic_write(path, lambda p: Image.fromarray(img, "RGB").save(p, format="PNG"))
