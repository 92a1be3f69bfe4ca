"""The renderer: one object that turns a validated Scene into a linear float image.

The CLI, the viewer and the tests all render through `Renderer.render` (or `ltsd.render`,
which uses a shared Renderer). The LTSD image is one fullscreen pass (glsl/ltsd_main.frag)
into a float32 target, drawn in tiles so that no single draw runs for long.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ltsd.gpu.context import create_context, describe
from ltsd.gpu.defines import pass_defines
from ltsd.gpu.tables import table_textures
from ltsd.gpu.shaders import build_program, compose, read_glsl, Source
from ltsd.maths.tables import load_ltc, load_ltsd, load_peak
from ltsd.scene import (
    LIGHT_TRANSMITTANCE, MAX_LIGHTS, MAX_OBJECTS, MODES, NODES, PEAK_LOBES, accuracy_options, check_g_range,
    check_image_size, Scene
)
from ltsd.scene.pack import LAYOUT, camera_uniforms, pack_scene_block

TILE = 512


class RenderError(RuntimeError):
    """The GPU produced an unusable image (e.g. non-finite pixels)."""


class LoopBudgetError(RenderError):
    """The driver ended the pass's loops early in some pixels (Mesa llvmpipe's loop budget,
    ltsd_main.frag's loop_budget_held): the image would be silently wrong there."""


def budget_ran_out(rgba: np.ndarray) -> int:
    """Pixels of an LTSD image (H, W, 4, as read back) whose loops were cut short: alpha 0."""
    return int(np.count_nonzero(rgba[..., 3] == 0.0))


def check_loop_budget(rgba: np.ndarray, scene: Scene) -> None:
    """LoopBudgetError naming the scene's N if any pixel of the LTSD image `rgba` lost work."""
    bad = budget_ran_out(rgba)
    if bad:
        raise LoopBudgetError(
            f"the driver cut the pass's loops short in {bad} of {rgba.shape[0] * rgba.shape[1]} pixels at N = {scene.N}"
            f" (shadows {scene.shadows}): Mesa llvmpipe stops every loop of a pixel after 65,535 iterations in all, "
            f"so those pixels would be wrong; lower N (or render on a GPU, which has no such limit)")


class Renderer:
    def __init__(self, ctx=None):
        self.ctx = ctx or create_context()
        self._programs: dict = {}
        self._textures: dict = {}
        self._targets: dict = {}
        self._mrts: dict = {}
        self._ubo = self.ctx.buffer(reserve=len(pack_scene_block_dummy()))
        self._vao = None

    # ------------------------------------------------------------------ resources
    def program(self, frag_name: str, defines: dict | None = None):
        key = (frag_name, tuple(sorted((defines or {}).items())))
        if key not in self._programs:
            self.make_current()  # GL objects belong to the context current when they are made
            d = {"MAX_LIGHTS": MAX_LIGHTS, "MAX_OBJECTS": MAX_OBJECTS, **(defines or {})}
            vert = Source(compose(read_glsl("fullscreen.vert"), main_name="fullscreen.vert").text, ["fullscreen.vert"])
            frag = compose(read_glsl(frag_name), defines=d, main_name=frag_name)
            self._programs[key] = build_program(self.ctx, vertex=vert, fragment=frag)
        return self._programs[key]

    def table_textures(self, form: str) -> tuple[dict, dict]:
        """(sampler name -> texture, other uniforms) for the LTSD table of `form` and the LTC tables."""
        if form not in self._textures:
            self.make_current()
            t, ltc, pk = load_ltsd(form), load_ltc(), load_peak()  # pk: the two-lobe peak table (issue 10)
            self._textures[form] = (table_textures(self.ctx, {**t.texture_arrays(), **ltc.texture_arrays(), **pk.texture_arrays()}),
                                    {**t.uniforms(), **ltc.uniforms(), "u_ltsd_peak_grid": (float(pk.g[0]), float(pk.g[-1]))}, pk)
        return self._textures[form][:2]

    def peak_table(self, form: str):
        """The two-lobe peak table whose texture the pass samples (loaded with the textures)."""
        self.table_textures(form)
        return self._textures[form][2]

    def target(self, width: int, height: int):
        key = (width, height)
        if key not in self._targets:
            self.make_current()
            old = [self._targets.pop(k) for k in list(self._targets)]  # keep one target: images are large
            tex = self.ctx.texture((width, height), 4, dtype="f4")
            fbo = self.ctx.framebuffer(color_attachments=[tex])
            fbo.use()  # bind the new one first: releasing a bound framebuffer is a GL error
            for old_fbo, old_tex in old:
                old_fbo.release()
                old_tex.release()
            self._targets[key] = (fbo, tex)
        return self._targets[key][0]

    def guided_target(self, purpose: str, width: int, height: int):
        """A framebuffer with two float attachments (radiance, guide) for the reduced-resolution
        air-light; one per purpose, reallocated when the size changes."""
        old = self._mrts.get(purpose)
        if old is None or old[1][0].size != (width, height):
            self.make_current()
            texs = [self.ctx.texture((width, height), 4, dtype="f4") for _ in range(2)]
            fbo = self.ctx.framebuffer(color_attachments=texs)
            fbo.use()
            if old is not None:
                old[0].release()
                for t in old[1]:
                    t.release()
            self._mrts[purpose] = (fbo, texs)
        return self._mrts[purpose]

    def check_size(self, scene: Scene, width: int, height: int) -> None:
        """SceneError (bad input, exit 2) for an image beyond this context's
        GL_MAX_TEXTURE_SIZE / GL_MAX_VIEWPORT_DIMS: checked before anything is allocated."""
        if not hasattr(self, "_limits"):
            d = describe(self.ctx)
            self._limits = (d["max_texture_size"], d["max_viewport_dims"])
        check_image_size(scene, *self._limits, width=width, height=height)

    # ------------------------------------------------------------------ drawing
    def _bind(self, prog, scene: Scene, width: int, height: int, extra: dict, textures: dict | None = None):
        """Bind the scene block, the tables, `textures` (sampler name -> texture, on the units after
        the tables') and the uniforms. Done before every band: a caller may draw other things
        (the viewer's display, its panel) between two bands."""
        self._ubo.write(pack_scene_block(scene))
        if "SceneBlock" in prog:
            prog["SceneBlock"].binding = 0
        self._ubo.bind_to_uniform_block(0)
        tables, uniforms = self.table_textures(scene.form)
        unit = 0
        for name, tex in {**tables, **(textures or {})}.items():
            if name in prog:
                tex.use(location=unit)
                prog[name].value = unit
                unit += 1
        for name, value in {**uniforms, **camera_uniforms(scene, width, height), **extra}.items():
            if name in prog:
                prog[name].value = value

    def draw(self, prog, scene: Scene, width: int, height: int, extra: dict, fbo=None, textures: dict | None = None):
        """Draw the fullscreen pass into the float target (or `fbo`, e.g. the Monte Carlo
        accumulation target), tile by tile (no read-back)."""
        self.check_size(scene, width, height)  # issue 8: a clear error before allocating
        fbo = self.target(width, height) if fbo is None else fbo
        for _ in self.draw_bands(prog, scene, width, height, extra, fbo, textures):
            pass
        return fbo

    def draw_bands(self, prog, scene: Scene, width: int, height: int, extra: dict, fbo, textures: dict | None = None,
                   first_rows: int = TILE):
        """`draw`, one band of rows at a time from the top of the image: a generator that draws
        `first_rows` rows, then TILE rows per step or as many as a caller passes to `send` (the
        viewer's refinement fits bands into a frame budget). Yields the rows done. Each band is
        drawn in tiles of at most TILE x TILE pixels, so that no single draw runs for long."""
        self.check_size(scene, width, height)
        done, rows = 0, first_rows
        while done < height:
            n = min(height - done, max(1, int(rows)))
            self.make_current()
            fbo.use()
            self.ctx.viewport = (0, 0, width, height)
            self._bind(prog, scene, width, height, extra, textures)
            if self._vao is None or self._vao.program is not prog:
                self._vao = self.ctx.vertex_array(prog, [])
            y = height - done - n  # GL rows are bottom-up
            for x in range(0, width, TILE):
                for y0 in range(y, y + n, TILE):
                    self.ctx.scissor = (x, y0, min(TILE, width - x), min(TILE, y + n - y0))
                    self._vao.render(vertices=3)
                    self.ctx.finish() if width * height > TILE * TILE else None
            self.ctx.scissor = None
            done += n
            rows = (yield done) or TILE

    def make_current(self) -> None:
        """Make this renderer's GL context current: another context created in the process (a
        second standalone context, a window) becomes current on creation, and draws would then
        run against its state, and programs, textures and targets made then would belong to it.
        Called before each of those is made and before each band."""
        self.ctx.__enter__()

    def read_rgba(self, fbo, width: int, height: int) -> np.ndarray:
        """(H, W, 4) float32 of the target, top row first."""
        self.make_current()
        data = np.frombuffer(fbo.read(components=4, dtype="f4"), dtype=np.float32)
        return data.reshape(height, width, 4)[::-1].copy()  # GL rows are bottom-up

    def read(self, fbo, width: int, height: int, ltsd_scene: Scene | None = None) -> np.ndarray:
        """(H, W, 3) float32 of the target, top row first; RenderError if any pixel is not finite.
        For an LTSD image (ltsd_scene: its scene), LoopBudgetError if any pixel lost loop trips."""
        rgba = self.read_rgba(fbo, width, height)
        if ltsd_scene is not None:
            check_loop_budget(rgba, ltsd_scene)
        img = np.ascontiguousarray(rgba[..., :3])
        if not np.all(np.isfinite(img)):
            bad = int(np.count_nonzero(~np.isfinite(img).all(axis=2)))
            raise RenderError(f"{bad} pixels came out non-finite; this is a bug — please report the scene")
        return img

    def ltsd_uniforms(self, scene: Scene, nodes: str | None = None, light_T: str | None = None,
                      peak: str | None = None) -> dict:
        """Uniforms of the LTSD pass; the accuracy switches (issue 10) default to the scene's
        render.nodes / render.light_T / render.peak."""
        # issue 8: |g| beyond the table's g_max is clamped by ltsd_fetch; say so (GClampWarning)
        check_g_range(scene, load_ltsd(scene.form).g_max)
        nodes, light_T, peak = accuracy_options(scene, nodes, light_T, peak)
        if nodes not in NODES or light_T not in LIGHT_TRANSMITTANCE or peak not in PEAK_LOBES:
            raise ValueError(f"nodes must be one of {NODES}, light_T one of {LIGHT_TRANSMITTANCE} "
                             f"and peak one of {PEAK_LOBES}")
        return {"u_N": int(scene.N), "u_g": float(scene.g), "u_mode": MODES.index(scene.mode), "u_pixel_scale": 1.0}

    def ltsd_defines(self, scene: Scene, nodes: str | None = None, light_T: str | None = None,
                     peak: str | None = None) -> dict:
        """pass_defines with the peak table whose texture this renderer samples."""
        return pass_defines(scene, self.peak_table(scene.form), nodes, light_T, peak)

    def ltsd_program(self, scene: Scene, **options):
        """(program, uniforms) of the LTSD pass for `scene` (options: the accuracy switches),
        the program specialised for the scene by ltsd_defines."""
        uniforms = self.ltsd_uniforms(scene, **options)  # validates the options first
        return self.program("ltsd_main.frag", self.ltsd_defines(scene, **options)), uniforms

    def render(self, scene: Scene, **options) -> np.ndarray:
        """(H, W, 3) float32 linear radiance of `scene` by the LTSD method (Algorithm 1).

        options: nodes ("uniform" trapezoid | "equiangular"), light_T ("centroid" |
        "mean-direction" | "fan-rule"), peak ("one" | "two" lobes on the peak side): the
        accuracy switches of airlight.glsl (issue 10); each defaults to the scene's
        render.nodes / render.light_T / render.peak."""
        return self.read(self.draw_ltsd(scene, **options), scene.width, scene.height, ltsd_scene=scene)

    def draw_ltsd(self, scene: Scene, **options):
        """The LTSD image of `scene` drawn into the float target (no read-back; the viewer
        displays it from there): one pass, or three with render.airlight_scale > 1."""
        self.check_size(scene, scene.width, scene.height)  # before allocating
        fbo = self.target(scene.width, scene.height)
        for _ in self.ltsd_bands(scene, fbo, **options):
            pass
        return fbo

    def ltsd_bands(self, scene: Scene, fbo, purpose: str = "", first_rows: int = TILE, **options):
        """`draw_ltsd` into `fbo` as a generator of row bands (draw_bands: each pass starts with a
        band of `first_rows`, then `send` the rows of the next band). Yields BandProgress after each
        band; the image is complete when the generator ends. `purpose` names the intermediate
        targets of render.airlight_scale > 1, so that a refinement in progress keeps its own."""
        prog, uniforms = self.ltsd_program(scene, **options)
        w, h = scene.width, scene.height
        s = scene.airlight_scale
        if s == 1 or scene.mode == "surface":
            passes = [(prog, w, h, uniforms, fbo, None)]
        else:
            # render.airlight_scale = s: the air-light at the centres of s x s pixel blocks, the
            # surface term and the guides at full resolution (with the air-light of the pixels whose
            # coarse neighbours see something else: AIRLIGHT_REFINE), joined by airlight_upsample.frag
            cw, ch = -(-w // s), -(-h // s)
            coarse, (air, air_guide) = self.guided_target(purpose + "airlight", cw, ch)
            full, (surface, guide) = self.guided_target(purpose + "surface", w, h)
            refine = self.program("ltsd_main.frag", {**self.ltsd_defines(scene, **options), "AIRLIGHT_REFINE": 1})
            passes = [(prog, cw, ch, {**uniforms, "u_mode": MODES.index("airlight"), "u_pixel_scale": float(s),
                                      "u_resolution": (float(w), float(h))}, coarse, None),
                      (refine, w, h, {**uniforms, "u_mode": 3 if scene.mode == "airlight" else MODES.index("surface"),
                                      "u_scale": float(s)}, full, {"u_air_guide": air_guide}),
                      (self.program("airlight_upsample.frag"), w, h, {"u_scale": float(s)}, fbo,
                       {"u_air": air, "u_air_guide": air_guide, "u_guide": guide, "u_surface": surface})]
        work = [pw * ph for _, pw, ph, _, _, _ in passes]
        before = 0
        for k, (p, pw, ph, extra, target, textures) in enumerate(passes):
            bands = self.draw_bands(p, scene, pw, ph, extra, target, textures, first_rows)
            done = next(bands)
            while True:
                rows = yield BandProgress(k, len(passes), done, ph, (before + done * pw) / sum(work))
                try:
                    done = bands.send(rows)
                except StopIteration:
                    break
            before += work[k]


@dataclass(frozen=True)
class BandProgress:
    """Where `Renderer.ltsd_bands` is: pass `index` of `passes` (the last one writes the image),
    `rows` of its `height` done (from the top), `fraction` of all the passes' pixels done."""
    index: int
    passes: int
    rows: int
    height: int
    fraction: float

    @property
    def final_rows(self) -> int:
        """Rows of the finished image done (0 until the last pass)."""
        return self.rows if self.index == self.passes - 1 else 0


def pack_scene_block_dummy() -> bytes:
    return bytes(16 * sum(c for _, c in LAYOUT))


_default: Renderer | None = None


def default_renderer() -> Renderer:
    global _default
    if _default is None:
        _default = Renderer()
    return _default
