"""The panel (Dear ImGui): every control, the help overlay and the overlay text. A part of the
Viewer (ltsd.viewer.window), which it is mixed into."""

from __future__ import annotations

from ltsd.image import TONE_CURVES
from ltsd.scene import FORMS, LIGHT_TRANSMITTANCE, MODES, NODES, PEAK_LOBES
from ltsd.viewer.controls import CONTROLS, DISPLAY_LABELS, DISPLAY_MODES, PANEL_W
from ltsd.viewer.state import as_rgb


class ViewerPanel:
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
        """The panel: a fixed column on the left, one section per part of the scene."""
        imgui = self.imgui
        _, wh = self.glfw.get_window_size(self.window)
        imgui.set_next_window_pos(imgui.ImVec2(0, 0), imgui.Cond_.always)
        imgui.set_next_window_size(imgui.ImVec2(PANEL_W, wh), imgui.Cond_.always)
        flags = imgui.WindowFlags_.no_move | imgui.WindowFlags_.no_resize | imgui.WindowFlags_.no_collapse | imgui.WindowFlags_.no_saved_settings
        imgui.begin("ltsd view", None, flags)
        imgui.push_item_width(185)
        imgui.text(f"{self.state.path.name}: {self.state.scene.raw.get('title', '')}"[:52])
        imgui.text_disabled("F1 or ? : keys and mouse")
        for section in (self._frame_section, self._display_section, self._method_section, self._medium_section,
                        self._lights_section, self._materials_section, self._camera_section, self._image_section,
                        self._messages):
            section()
        imgui.pop_item_width()
        imgui.end()

    def _frame_section(self):
        """Frame times, what is on screen (coarse, refining or refined), the render scale."""
        imgui = self.imgui
        dw, dh = self.display_size()
        imgui.text(f"LTSD render {self.render_ms:7.1f} ms   loop {self.ui_ms:6.1f} ms")
        imgui.text(f"moving: {dw}x{dh} ({self.scale:.2f} x), N {self.coarse_N()}, air-light 1/{self.airlight_scale()}")
        sc = self.on_screen()
        r = self._refine
        if self.refined:
            imgui.text(f"on screen: {sc['size'][0]}x{sc['size'][1]}, N {sc['N']} (full"
                       + (f", {r.ms:.0f} ms)" if r is not None else ")"))
            if r is not None and r.lost_pixels:
                imgui.push_style_color(imgui.Col_.text, imgui.ImVec4(1.0, 0.45, 0.4, 1.0))
                imgui.text_wrapped(f"magenta: {r.lost_pixels} pixels lost loop trips (the driver's loop budget, "
                                   f"Mesa llvmpipe); lower N")
                imgui.pop_style_color()
        elif r is not None:
            imgui.progress_bar(r.fraction, imgui.ImVec2(185, 0), f"refining {100 * r.fraction:.0f}%")
            imgui.same_line()
            imgui.text(f"{sc['size'][0]}x{sc['size'][1]}, N {sc['N']}")
        else:
            imgui.text(f"on screen: {sc['size'][0]}x{sc['size'][1]}, N {sc['N']}"
                       + (" (refines at rest)" if self.refine_on and self._needs_ltsd() else ""))
        _, self.refine_on = imgui.checkbox("refine to full resolution at rest", self.refine_on)
        ch, v = imgui.slider_float("render scale", self.scale, 0.05, 1.0, "%.2f", imgui.SliderFlags_.logarithmic)
        if ch:
            self.scale, self.auto_scale = v, False
        _, self.auto_scale = imgui.checkbox(f"auto scale (keep a frame under {self.target_ms:.0f} ms)", self.auto_scale)

    def _display_section(self):
        """What is displayed: LTSD, the Monte Carlo reference, or a split of the two."""
        imgui = self.imgui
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

    def _method_section(self):
        """N, g, the model form, the mode, shadows and the accuracy switches."""
        imgui = self.imgui
        st = self.state
        s = self.state.scene
        self._open_next()
        if imgui.collapsing_header("Method", imgui.TreeNodeFlags_.default_open):
            ch, n = imgui.slider_int("N (intervals)", s.N, 1, 256)
            if ch:
                st.set("N", max(1, n))
            ch, g = imgui.slider_float("g (HG)", s.g, -0.99, 0.99, "%.3f")
            if ch:
                st.set("g", round(g, 4))

            ch, i = imgui.combo("model form", FORMS.index(s.form), list(FORMS))
            if ch:
                st.set("form", FORMS[i])
            ch, i = imgui.combo("mode", MODES.index(s.mode), ["full", "air-light only", "surface only"])
            if ch:
                st.set("mode", MODES[i])
            # analytic shadows (SPEC §10): the part of each light that each point sees, in the pass
            ch, on = imgui.checkbox("analytic shadows", s.shadows == "analytic")
            if ch:
                st.set("shadows", "analytic" if on else "none")
            # the accuracy switches (docs/accuracy.md); the first entry of each is the paper's rule

            for key, label, choices in (("nodes", "nodes along the ray", NODES), ("light_T", "light transmittance", LIGHT_TRANSMITTANCE),
                                        ("peak", "lobes on the peak side", PEAK_LOBES)):
                ch, i = imgui.combo(label, choices.index(getattr(s, key)), list(choices))
                if ch:
                    st.set(key, choices[i])

    def _medium_section(self):
        """sigma_s (as RGB, or as colour x density) and sigma_a."""
        imgui = self.imgui
        st = self.state
        s = self.state.scene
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

    def _lights_section(self):
        """Each light's placement, colour, intensity and sidedness."""
        imgui = self.imgui
        st = self.state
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

    def _materials_section(self):
        """Each material's albedo and roughness."""
        imgui = self.imgui
        st = self.state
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

    def _camera_section(self):
        """The camera's position, target and field of view."""
        imgui = self.imgui
        st = self.state
        s = self.state.scene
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

    def _image_section(self):
        """Exposure, tone curve, image size, screenshot, reload and save."""
        imgui = self.imgui
        st = self.state
        s = self.state.scene
        self._open_next()
        if imgui.collapsing_header("Image and files", imgui.TreeNodeFlags_.default_open):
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

    def _messages(self):
        """The scene's error, if any, and the last status line."""
        imgui = self.imgui
        st = self.state
        if st.error:
            imgui.push_style_color(imgui.Col_.text, imgui.ImVec4(1.0, 0.45, 0.4, 1.0))
            imgui.text_wrapped(st.error)
            imgui.pop_style_color()
        if self.status:
            imgui.text_wrapped(self.status)
