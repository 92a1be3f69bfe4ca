"""Keyboard and mouse: camera orbit / pan / dolly / fly, shortcuts. A part of the Viewer
(ltsd.viewer.window), which it is mixed into."""

from __future__ import annotations

from ltsd.viewer.controls import DISPLAY_MODES


class ViewerInput:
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
