"""`ltsd view [SCENE]`: an interactive window (glfw + Dear ImGui via imgui-bundle) over the same
Renderer as the CLI.

The scene is drawn by `Renderer.draw` (the LTSD pass) into the renderer's float target at
`render scale` x the scene's resolution, copied to a display texture, and tone-mapped into the
window by a small blit (glsl/viewer_blit.frag, whose tone curve is the GLSL twin of
ltsd.image.to_png8). The scene is re-rendered only when something that changes the image
changed; exposure and tone curve are display-only. The Monte Carlo mode accumulates batches of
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
import shlex
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

from ltsd.errors import UserError

PANEL_W = 360  # pixels
DISPLAY_MODES = ("ltsd", "mc", "split")
DISPLAY_LABELS = ("LTSD", "Monte Carlo (progressive)", "Split: LTSD | MC")

# (keys, what they do) — the help overlay and the README's list are this table
CONTROLS = [
    ("Left drag", "orbit the camera around its look-at point"),
    ("Right / middle drag, Shift + left drag", "pan"),
    ("Mouse wheel", "dolly toward / away from the look-at point"),
    ("W A S D, Q E (Shift: faster)", "fly forward / left / back / right, down / up"),
    ("R", "reset the view to the scene file's camera"),
    ("M", "Monte Carlo on / off (progressive; accumulates while nothing changes)"),
    ("C", "cycle display: LTSD, Monte Carlo, split screen"),
    ("[ and ]", "render scale down / up"),
    ("P or F12", "screenshot: PNG + EXR (or .npy) + the state as TOML"),
    ("Ctrl + S", "save the state to the TOML path in the panel"),
    ("F5", "reload the scene file from disk (drops edits)"),
    ("Tab", "hide / show the panel"),
    ("F1 or ?", "this help"),
    ("Esc", "quit"),
]

SCRIPT_HELP = """\
Script commands (one per line, # comments):
  set KEY VALUE            scene key or shorthand, VALUE in TOML syntax (set g 0.8; set lights.0.intensity 3)
  light I FIELD X [Y Z]    FIELD: position | rotation | size | color | intensity | two_sided
  scale S | display ltsd|mc|split | panel on|off | help on|off | expand [on|off] (open every panel section)
  key NAME                 press + release a key through the GLFW input path (NAME: glfw KEY_ suffix, e.g. ESCAPE, F1, P)
  char TEXT                type characters (e.g. char ?)
  drag BUTTON X0 Y0 X1 Y1 [STEPS]   mouse drag (BUTTON left|right|middle) in window pixels, through the GLFW input path
  scroll DY                mouse wheel at the current cursor position
  frames N                 let N frames pass
  wait-mc SPP              wait until the Monte Carlo mean has SPP samples per pixel
  screenshot PATH [PATH2]  write what the screenshot key writes, to these paths (.png / .exr / .npy)
  save PATH                save the state as a TOML scene
  grab PATH [image]        the window's pixels as PNG (or only the image rectangle)
  reload | print | quit
"""


def _software(ctx) -> bool:
    r = ctx.info.get("GL_RENDERER", "").lower()
    return any(k in r for k in ("llvmpipe", "softpipe", "swrast", "software"))


class Viewer:
    def __init__(self, scene=None, *, overrides=None, size=None, scale=None, panel=True, display="ltsd",
                 script=None, out_dir=".", save_path=None, title="ltsd view", shadows="none"):
        from ltsd.viewer.state import ViewerState

        self.state = ViewerState(scene)
        for k, v in (overrides or {}).items():
            if not self.state.set(k, v):
                raise UserError(self.state.error)
        self.size, self.panel, self.title = size, panel, title
        self.scale = 1.0 if scale is None else float(scale)
        self.auto_airlight_scale = 1  # auto scale's air-light scale (render.airlight_scale is the floor)
        self.auto_scale = scale is None  # decided once the GL renderer is known
        self.target_ms = 250.0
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
        import imgui_bundle  # noqa: F401  (first: glfw must load imgui-bundle's libglfw)
        from imgui_bundle import imgui
        import glfw
        import moderngl

        from ltsd.gpu.renderer import Renderer
        from ltsd.viewer.display import Blit, MCProgress, load_mc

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
        self.render_mc, self.mc_error = load_mc()
        self.mc = MCProgress(self.render_mc) if self.render_mc else None
        if self.mc is not None and self.shadows == "ratio":
            from ltsd.reference.shadows import ShadowProgress

            self.mc = ShadowProgress()
        if self.mc is None and self.display != "ltsd":
            print(f"ltsd view: {self.mc_error}; showing LTSD", file=sys.stderr)
            self.display = "ltsd"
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
                busy = (self._needs_render() or self._mc_active() or self.script is not None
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
        if self.display == "ltsd" or self.mc is None:
            self.blit.draw(screen, rect, self.ltsd_tex, exposure=self.state.scene.exposure, curve=self.state.scene.tone)
        elif self.display == "mc":
            self.blit.draw(screen, rect, self.mc_tex, exposure=self.state.scene.exposure, curve=self.state.scene.tone)
        else:
            self.blit.draw(screen, rect, self.ltsd_tex, self.mc_tex, split=self.split,
                           exposure=self.state.scene.exposure, curve=self.state.scene.tone)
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
            except UserError as exc:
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
        return json.dumps(raw, sort_keys=True), self.display_size(), self.airlight_scale()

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
        scene = dataclasses.replace(self.state.scene, width=dw, height=dh, airlight_scale=self.airlight_scale())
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
            self._auto_scale()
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
            from ltsd.viewer.display import upload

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
        from ltsd.image import save_image

        scene = self.state.scene
        paths = [Path(p) for p in paths]
        t = time.perf_counter()
        if self.display == "mc" and self.mc is not None and self.shadows == "ratio":
            from ltsd.reference.shadows import render_shadowed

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

        from ltsd.image import atomic_write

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

    # ================================================================== input
    def _keys_held(self) -> bool:
        if not hasattr(self, "imgui"):
            return False
        K = self.imgui.Key
        return any(self.imgui.is_key_down(k) for k in (K.w, K.a, K.s, K.d, K.q, K.e)) and not self.imgui.get_io().key_ctrl

    def _input(self, dt):
        imgui = self.imgui
        io = imgui.get_io()
        K = imgui.Key
        st = self.state
        if not io.want_capture_keyboard:
            pressed = lambda k: imgui.is_key_pressed(k, False)  # noqa: E731
            if pressed(K.escape):
                self._should_close = True
            if pressed(K.f1) or "?" in self._typed(io):
                self.show_help = not self.show_help
            if pressed(K.tab):
                self.panel = not self.panel
            if pressed(K.r) and not io.key_ctrl:
                st.reset_view()
            if pressed(K.f5):
                self.reload()
            if pressed(K.s) and io.key_ctrl:
                self.save()
            if pressed(K.p) or pressed(K.f12):
                self.request_screenshot()
            if pressed(K.m):
                if self.mc is None:
                    self.status = self.mc_error
                else:
                    self.display = "ltsd" if self.display != "ltsd" else "mc"
            if pressed(K.c) and self.mc is not None:
                self.display = DISPLAY_MODES[(DISPLAY_MODES.index(self.display) + 1) % len(DISPLAY_MODES)]
            if pressed(K.left_bracket):
                self.auto_scale, self.scale = False, max(0.05, self.scale / 1.25)
            if pressed(K.right_bracket):
                self.auto_scale, self.scale = False, min(2.0, self.scale * 1.25)
            if not io.key_ctrl:
                v = 0.5 * st.view_distance * dt * (4.0 if io.key_shift else 1.0)
                f = (imgui.is_key_down(K.w) - imgui.is_key_down(K.s)) * v
                r = (imgui.is_key_down(K.d) - imgui.is_key_down(K.a)) * v
                u = (imgui.is_key_down(K.e) - imgui.is_key_down(K.q)) * v
                if f or r or u:
                    st.fly(f, r, u)
        # mouse: only drags that start on the image (not on the panel)
        mx, my = io.mouse_pos.x, io.mouse_pos.y
        x, y, w, h = self._image_rect_window()
        inside = x <= mx < x + w and y <= my < y + h
        for b in (0, 1, 2):
            if imgui.is_mouse_clicked(b) and inside and not io.want_capture_mouse:
                self._drag[b] = True
            if not imgui.is_mouse_down(b):
                self._drag[b] = False
        dx, dy = io.mouse_delta.x, io.mouse_delta.y
        if (dx or dy) and abs(dx) < 1e4:
            if self._drag[0] and not io.key_shift:
                st.orbit(0.3 * dx, -0.3 * dy)
            elif self._drag[1] or self._drag[2] or (self._drag[0] and io.key_shift):
                st.pan(dx / max(h, 1), dy / max(h, 1))
        if io.mouse_wheel and inside and not io.want_capture_mouse:
            st.dolly(io.mouse_wheel)

    @staticmethod
    def _typed(io) -> str:
        """Characters typed this frame (layout-aware: '?' is whatever key makes '?')."""
        q = io.input_queue_characters
        try:
            return "".join(chr(q[i]) for i in range(q.size()))
        except Exception:
            try:
                return "".join(chr(c) for c in q)
            except Exception:
                return ""

    def _image_rect_window(self):
        """The image rectangle in window coordinates (imgui's: points, y from the top)."""
        fbw, fbh = self.glfw.get_framebuffer_size(self.window)
        ww, wh = self.glfw.get_window_size(self.window)
        sx, sy = ww / max(fbw, 1), wh / max(fbh, 1)
        x, y, w, h = self.image_rect()
        return x * sx, (fbh - y - h) * sy, w * sx, h * sy

    # ================================================================== UI
    def _overlay_text(self, text):
        imgui = self.imgui
        dl = imgui.get_foreground_draw_list()
        x, y, w, h = self._image_rect_window()
        dl.add_text(imgui.ImVec2(x + 10, y + 10), imgui.IM_COL32(255, 255, 255, 255), text)

    def _help(self):
        imgui = self.imgui
        vp = imgui.get_main_viewport()
        imgui.set_next_window_pos(imgui.ImVec2(vp.size.x * 0.5, vp.size.y * 0.5), imgui.Cond_.always, imgui.ImVec2(0.5, 0.5))
        imgui.set_next_window_bg_alpha(0.92)
        flags = imgui.WindowFlags_.always_auto_resize | imgui.WindowFlags_.no_collapse | imgui.WindowFlags_.no_saved_settings
        _, keep = imgui.begin("Keyboard and mouse (F1 closes)", True, flags)
        if imgui.begin_table("keys", 2):
            for k, what in CONTROLS:
                imgui.table_next_row()
                imgui.table_next_column()
                imgui.text(k)
                imgui.table_next_column()
                imgui.text(what)
            imgui.end_table()
        imgui.separator()
        imgui.text("Panel: Ctrl + click a slider to type a value.")
        imgui.end()
        if keep is False:
            self.show_help = False

    def _open_next(self):
        if self.expand_all:
            self.imgui.set_next_item_open(True, self.imgui.Cond_.always)

    def _panel(self):
        imgui = self.imgui
        st = self.state
        s = st.scene
        io = imgui.get_io()
        _, fbh = self.glfw.get_framebuffer_size(self.window)
        ww, wh = self.glfw.get_window_size(self.window)
        imgui.set_next_window_pos(imgui.ImVec2(0, 0), imgui.Cond_.always)
        imgui.set_next_window_size(imgui.ImVec2(PANEL_W, wh), imgui.Cond_.always)
        flags = imgui.WindowFlags_.no_move | imgui.WindowFlags_.no_resize | imgui.WindowFlags_.no_collapse | imgui.WindowFlags_.no_saved_settings
        imgui.begin("ltsd view", None, flags)
        imgui.push_item_width(185)
        imgui.text(f"{st.path.name}: {s.raw.get('title', '')}"[:52])
        imgui.text_disabled("F1 or ? : keys and mouse")
        dw, dh = self.display_size()
        imgui.text(f"LTSD render {self.render_ms:7.1f} ms   loop {self.ui_ms:6.1f} ms")
        imgui.text(f"render {dw}x{dh} = {self.scale:.2f} x {s.width}x{s.height}, air-light 1/{self.airlight_scale()}")
        ch, v = imgui.slider_float("render scale", self.scale, 0.05, 1.0, "%.2f", imgui.SliderFlags_.logarithmic)
        if ch:
            self.scale, self.auto_scale = v, False
        _, self.auto_scale = imgui.checkbox(f"auto scale (keep a frame under {self.target_ms:.0f} ms)", self.auto_scale)

        # ---- display / Monte Carlo
        if self.mc is None:
            imgui.text_wrapped(self.mc_error or "")
        else:
            ch, i = imgui.combo("display", DISPLAY_MODES.index(self.display), list(DISPLAY_LABELS))
            if ch:
                self.display = DISPLAY_MODES[i]
            if self.display != "ltsd":
                st_txt = "accumulating" if self._mc_active() else "done"
                imgui.text(f"MC: {self.mc.spp} spp ({st_txt}; batch {self.mc.batch}, {self.mc.last_ms:.0f} ms)")
                _, self.mc_max_spp = imgui.input_int("max spp", self.mc_max_spp, 256, 4096)
                self.mc_max_spp = max(1, self.mc_max_spp)
                if self.display == "split":
                    _, self.split = imgui.slider_float("split", self.split, 0.0, 1.0)

        self._open_next()
        if imgui.collapsing_header("Method", imgui.TreeNodeFlags_.default_open):
            ch, n = imgui.slider_int("N (intervals)", s.N, 1, 256)
            if ch:
                st.set("N", max(1, n))
            ch, g = imgui.slider_float("g (HG)", s.g, -0.99, 0.99, "%.3f")
            if ch:
                st.set("g", round(g, 4))
            from ltsd.scene import FORMS, MODES

            ch, i = imgui.combo("model form", FORMS.index(s.form), list(FORMS))
            if ch:
                st.set("form", FORMS[i])
            ch, i = imgui.combo("mode", MODES.index(s.mode), ["full", "air-light only", "surface only"])
            if ch:
                st.set("mode", MODES[i])
            # the accuracy switches (docs/accuracy.md); the first entry of each is the paper's rule
            from ltsd.scene import LIGHT_TRANSMITTANCE, NODES, PEAK_LOBES

            for key, label, choices in (("nodes", "nodes along the ray", NODES), ("light_T", "light transmittance", LIGHT_TRANSMITTANCE),
                                        ("peak", "lobes on the peak side", PEAK_LOBES)):
                ch, i = imgui.combo(label, choices.index(getattr(s, key)), list(choices))
                if ch:
                    st.set(key, choices[i])

        self._open_next()
        if imgui.collapsing_header("Medium", imgui.TreeNodeFlags_.default_open):
            dens_form = st.sigma_s_form == "density"
            ch, dens_form2 = imgui.checkbox("sigma_s as colour x density", dens_form)
            if ch:
                if dens_form2:
                    st.set_sigma_s_density(*st.medium_colour_density())
                else:
                    st.set_sigma_s_rgb(s.medium.sigma_s)
            if st.sigma_s_form == "density":
                col, d = st.medium_colour_density()
                ch1, col = imgui.color_edit3("colour", col, imgui.ColorEditFlags_.float)
                ch2, d = imgui.drag_float("density", d, 0.002, 0.0, 100.0, "%.4f")
                if ch1 or ch2:
                    st.set_sigma_s_density(col, max(0.0, d))
            else:
                ch, v = imgui.drag_float3("sigma_s", [float(x) for x in s.medium.sigma_s], 0.002, 0.0, 100.0, "%.4f")
                if ch:
                    st.set_sigma_s_rgb([max(0.0, x) for x in v])
            ch, v = imgui.drag_float3("sigma_a", [float(x) for x in s.medium.sigma_a], 0.002, 0.0, 100.0, "%.4f")
            if ch:
                st.set("medium.sigma_a", [max(0.0, x) for x in v])

        self._open_next()
        if imgui.collapsing_header("Lights"):
            for i, e in enumerate(st.lights):
                raw = st.raw["lights"][i]
                self._open_next()
                if imgui.tree_node(f"light {i} ({e.kind})##l{i}"):
                    imgui.push_id(f"light{i}")
                    ch, v = imgui.drag_float3("position", [float(x) for x in e.position], 0.01)
                    if ch:
                        st.light_transform(i, position=v)
                    ch, v = imgui.drag_float3("rotation (deg)", [float(x) for x in e.rotation], 0.5)
                    if ch:
                        st.light_transform(i, rotation=v)
                    if e.kind == "rect":
                        ch, v = imgui.drag_float2("size", [float(x) for x in e.size], 0.01, 1e-3, 1e4)
                        if ch:
                            st.light_transform(i, size=[max(1e-3, x) for x in v])
                    else:
                        ch, v = imgui.drag_float("scale", float(e.size[0]), 0.01, 1e-3, 1e4)
                        if ch:
                            st.light_transform(i, size=[max(1e-3, v)])
                    from ltsd.viewer.state import as_rgb

                    ch, col = imgui.color_edit3("colour", as_rgb(raw.get("color")), imgui.ColorEditFlags_.float)
                    if ch:
                        st.set(f"lights.{i}.color", col)
                    ch, v = imgui.drag_float("intensity", float(raw.get("intensity", 1.0)), 0.05, 0.0, 1e6)
                    if ch:
                        st.set(f"lights.{i}.intensity", max(0.0, v))
                    ch, v = imgui.checkbox("two-sided", bool(raw.get("two_sided", False)))
                    if ch:
                        st.set(f"lights.{i}.two_sided", v)
                    imgui.pop_id()
                    imgui.tree_pop()

        self._open_next()
        if imgui.collapsing_header("Materials"):
            for label, key in st.materials():
                self._open_next()
                if imgui.tree_node(f"{label}##{key}"):
                    imgui.push_id(key)
                    alb, rough = st.material_values(key)
                    ch, alb = imgui.color_edit3("albedo", alb, imgui.ColorEditFlags_.float)
                    if ch:
                        st.set(f"{key}.albedo", [min(1.0, max(0.0, x)) for x in alb])
                    ch, rough = imgui.slider_float("roughness", rough, 0.0, 1.0)
                    if ch:
                        st.set(f"{key}.roughness", rough)
                    imgui.pop_id()
                    imgui.tree_pop()

        self._open_next()
        if imgui.collapsing_header("Camera"):
            c = s.camera
            ch, v = imgui.drag_float3("position", [float(x) for x in c.position], 0.02)
            if ch:
                st.set("camera.position", v)
            ch, v = imgui.drag_float3("look at", [float(x) for x in c.look_at], 0.02)
            if ch:
                st.set("camera.look_at", v)
            ch, v = imgui.slider_float("fov (deg)", float(c.fov), 5.0, 120.0)
            if ch:
                st.set("camera.fov", v)
            if imgui.button("reset view (R)"):
                st.reset_view()

        self._open_next()
        if imgui.collapsing_header("Image and files", imgui.TreeNodeFlags_.default_open):
            from ltsd.image import TONE_CURVES

            ch, v = imgui.slider_float("exposure (stops)", float(s.exposure), -10.0, 10.0, "%.2f")
            if ch:
                st.set("exposure", round(v, 3))
            ch, i = imgui.combo("tone curve", TONE_CURVES.index(s.tone), list(TONE_CURVES))
            if ch:
                st.set("tone", TONE_CURVES[i])
            ch, wh2 = imgui.input_int2("image size", [s.width, s.height])
            if ch and min(wh2) >= 1:
                st.set("width", int(wh2[0]))
                st.set("height", int(wh2[1]))
            if imgui.button("screenshot (P)"):
                self.request_screenshot()
            imgui.same_line()
            if imgui.button("reload (F5)"):
                self.reload()
            _, self.save_path = imgui.input_text("##savepath", self.save_path)
            imgui.same_line()
            if imgui.button("save (Ctrl+S)"):
                self.save()
        if st.error:
            imgui.push_style_color(imgui.Col_.text, imgui.ImVec4(1.0, 0.45, 0.4, 1.0))
            imgui.text_wrapped(st.error)
            imgui.pop_style_color()
        if self.status:
            imgui.text_wrapped(self.status)
        imgui.pop_item_width()
        imgui.end()


# ====================================================================== scripting
class Script:
    """Runs SCRIPT_HELP's commands between frames, feeding synthetic input through the same
    GLFW callback path as real input (imgui's GLFW backend -> io -> the viewer's handlers)."""

    def __init__(self, path, viewer: Viewer):
        text = sys.stdin.read() if str(path) == "-" else Path(path).read_text(encoding="utf-8")
        self.lines = [ln.strip() for ln in text.splitlines() if ln.strip() and not ln.strip().startswith("#")]
        self.v = viewer
        self.wait_frames = 0
        self.wait_spp = 0
        self.pending = []  # callables to run on later frames (key release, drag steps)

    def step(self):
        v = self.v
        if self.pending:
            self.pending.pop(0)()
            return
        if self.wait_frames > 0:
            self.wait_frames -= 1
            return
        if self.wait_spp:
            if v.mc is None or v.display == "ltsd":
                self.fail("wait-mc: the Monte Carlo display is not on")
            if v.mc.spp < self.wait_spp:
                return
            self.wait_spp = 0
        while self.lines and not self.pending and not self.wait_frames and not self.wait_spp:
            line = self.lines.pop(0)
            try:
                self.run(shlex.split(line))
            except (UserError, ValueError, KeyError, IndexError, AttributeError) as exc:
                self.fail(f"{line!r}: {exc}")
        if not self.lines and not self.pending and not self.wait_frames and not self.wait_spp:
            v.script = None  # done: the window stays open for a person (or the test's Esc)

    def fail(self, msg):
        print(f"ltsd view: script error: {msg}", file=sys.stderr, flush=True)
        self.v.exit_code = 2
        self.v._should_close = True
        self.lines, self.pending = [], []

    def run(self, a):
        v, st = self.v, self.v.state
        cmd, args = a[0], a[1:]
        if cmd == "set":
            text = " ".join(args[1:])
            try:
                value = tomllib.loads(f"v = {text}")["v"]
            except tomllib.TOMLDecodeError:
                value = text  # as `ltsd render --set`: a bare word is a string
            if not st.set(args[0], value):
                raise UserError(st.error)
        elif cmd == "light":
            i, field = int(args[0]), args[1]
            nums = [float(x) for x in args[2:]] if field != "two_sided" else None
            if field in ("position", "rotation", "size"):
                ok = st.light_transform(i, **{field: nums})
            elif field == "color":
                ok = st.set(f"lights.{i}.color", nums)
            elif field == "intensity":
                ok = st.set(f"lights.{i}.intensity", nums[0])
            elif field == "two_sided":
                ok = st.set(f"lights.{i}.two_sided", args[2].lower() in ("1", "true", "on", "yes"))
            else:
                raise UserError(f"light field {field!r}: position, rotation, size, color, intensity or two_sided")
            if not ok:
                raise UserError(st.error)
        elif cmd == "scale":
            v.scale, v.auto_scale = float(args[0]), False
        elif cmd == "display":
            if args[0] not in DISPLAY_MODES:
                raise UserError(f"display {args[0]!r}: one of {DISPLAY_MODES}")
            if args[0] != "ltsd" and v.mc is None:
                raise UserError(v.mc_error)
            v.display = args[0]
        elif cmd == "expand":
            v.expand_all = args[0] in ("on", "1", "true") if args else True
        elif cmd in ("panel", "help"):
            on = args[0] in ("on", "1", "true")
            if cmd == "panel":
                v.panel = on
            else:
                v.show_help = on
        elif cmd == "key":
            self.key(args[0])
        elif cmd == "char":
            self.char(args[0])
        elif cmd == "drag":
            self.drag(args[0], *[float(x) for x in args[1:5]], steps=int(args[5]) if len(args) > 5 else 8)
        elif cmd == "scroll":
            dy = float(args[0])
            self.pending += [lambda: v.imgui.backends.glfw_scroll_callback(v.win_addr, 0.0, dy), lambda: None]
        elif cmd == "frames":
            self.wait_frames = int(args[0])
        elif cmd == "wait-mc":
            self.wait_spp = int(args[0])
        elif cmd == "screenshot":
            v.screenshot(args)
        elif cmd == "save":
            v.save(args[0])
        elif cmd == "grab":
            v._grabs.append((args[0], len(args) > 1 and args[1] == "image"))
            self.wait_frames = 1
        elif cmd == "reload":
            v.reload()
        elif cmd == "print":
            mc = v.mc.spp if v.mc else None
            info = {"frame": v.frame, "display": v.display, "scale": v.scale, "size": v.display_size(),
                    "mc_spp": mc, "renders": v.renders, "help": v.show_help, "panel": v.panel, "render_ms": round(v.render_ms, 2),
                    "g": st.scene.g, "N": st.scene.N, "camera": [list(map(float, st.scene.camera.position)),
                                                                list(map(float, st.scene.camera.look_at))],
                    "error": st.error, "mc_error": v.mc_error}
            print("ltsd view: state " + json.dumps(info), flush=True)
        elif cmd == "quit":
            v._should_close = True
        else:
            raise UserError(f"unknown script command {cmd!r}\n{SCRIPT_HELP}")

    def key(self, name):
        """Press and release a key through the GLFW backend's key callback. (No modifiers:
        imgui's GLFW backend reads Shift/Ctrl from the real keyboard state; tests send real
        modified keys with XTest instead.)"""
        v = self.v
        glfw, be = v.glfw, v.imgui.backends
        key = getattr(glfw, f"KEY_{name.upper()}", None)
        if key is None:
            raise UserError(f"key {name!r}: not a GLFW key name (e.g. ESCAPE, F1, P, LEFT_BRACKET)")
        sc = glfw.get_key_scancode(key)
        self.pending += [lambda: be.glfw_key_callback(v.win_addr, key, sc, glfw.PRESS, 0),
                         lambda: be.glfw_key_callback(v.win_addr, key, sc, glfw.RELEASE, 0), lambda: None]

    def char(self, text):
        v = self.v
        self.pending += [lambda: [v.imgui.backends.glfw_char_callback(v.win_addr, ord(c)) for c in text], lambda: None]

    def drag(self, button, x0, y0, x1, y1, steps=8):
        v = self.v
        glfw, be = v.glfw, v.imgui.backends
        b = {"left": glfw.MOUSE_BUTTON_LEFT, "right": glfw.MOUSE_BUTTON_RIGHT, "middle": glfw.MOUSE_BUTTON_MIDDLE}[button]
        a = v.win_addr
        seq = [lambda: (be.glfw_cursor_enter_callback(a, 1), be.glfw_cursor_pos_callback(a, x0, y0)),
               lambda: be.glfw_mouse_button_callback(a, b, glfw.PRESS, 0)]
        for k in range(1, steps + 1):
            t = k / steps
            seq.append(lambda t=t: be.glfw_cursor_pos_callback(a, x0 + t * (x1 - x0), y0 + t * (y1 - y0)))
        seq += [lambda: be.glfw_mouse_button_callback(a, b, glfw.RELEASE, 0), lambda: None]
        self.pending += seq




