"""The driver's loop budget: Mesa llvmpipe stops every loop of a shader invocation once they have
run 65,535 iterations in all, silently (docs/accuracy.md). The LTSD pass flags the pixels where
that happened (ltsd_main.frag's loop_budget_held: alpha 0), and an image with any is refused
(LoopBudgetError), shown magenta in the viewer, and carried through render.airlight_scale's
upsampling.

The flags are checked against an independent sign of lost work: coloured_lights with analytic
shadows at N = 256 runs out of the budget in its costliest pixels, and there its image departs
from the same render at N = 64 (which keeps it) by far more than the quadrature's change
between those N."""

import numpy as np
import pytest

import ltsd
from ltsd.gpu.renderer import LoopBudgetError, budget_ran_out, default_renderer
from ltsd.maths.airlight_upsample import upsample_airlight

W, H = 96, 54


def _llvmpipe():
    from ltsd.gpu.context import describe

    return "llvmpipe" in describe(default_renderer().ctx)["renderer"].lower()


needs_llvmpipe = pytest.mark.skipif("not _llvmpipe()", reason="the loop budget is Mesa llvmpipe's; a GPU has none")


def _scene(N):
    return ltsd.load_scene("coloured_lights").with_overrides(width=W, height=H, N=N, shadows="analytic")


def _rgba(N):
    r = default_renderer()
    return r.read_rgba(r.draw_ltsd(_scene(N)), W, H)


@needs_llvmpipe
def test_the_flags_cover_every_pixel_that_lost_work():
    kept, cut = _rgba(64), _rgba(256)
    assert budget_ran_out(kept) == 0
    flagged = cut[..., 3] == 0.0
    assert np.all((cut[..., 3] == 0.0) | (cut[..., 3] == 1.0))
    rel = np.abs(cut[..., :3] - kept[..., :3]).max(axis=2) / (np.abs(kept[..., :3]).max(axis=2) + 1e-6)
    lost = rel > 0.01
    print(f"\nN = 256: {flagged.sum()} of {W * H} pixels flagged; {lost.sum()} differ from N = 64 by over 1 %; "
          f"unflagged pixels differ by {rel[~flagged].max():.2e} at most")
    assert lost.sum() >= 100  # the case does lose work
    assert np.all(flagged[lost])
    assert rel[~flagged].max() < 0.01


@needs_llvmpipe
def test_render_refuses_an_image_that_lost_work_and_names_N():
    r = default_renderer()
    assert np.all(np.isfinite(r.render(_scene(64))))
    with pytest.raises(LoopBudgetError, match=r"pixels at N = 256 .*lower N"):
        r.render(_scene(256))


@needs_llvmpipe
def test_cli_says_so_and_writes_nothing(tmp_path, capsys):
    from ltsd.cli.main import main

    out = tmp_path / "x.png"
    code = main(["render", "coloured_lights", "--shadows", "analytic", "--N", "256", "--width", str(W),
                 "--height", str(H), "-o", str(out)])
    err = capsys.readouterr().err
    assert code == 1 and err.startswith("ltsd: error: the driver cut the pass's loops short") and "N = 256" in err
    assert not out.exists()


@needs_llvmpipe
def test_viewer_refinement_counts_the_lost_pixels():
    from ltsd.viewer.refine import Refinement

    r = default_renderer()
    job = Refinement(r, _scene(256))
    try:
        while not job.done:
            job.advance(1e9)
        assert job.lost_pixels == budget_ran_out(_rgba(256)) > 0
    finally:
        job.release()


def test_upsampling_keeps_the_flags_as_its_twin():
    """airlight_upsample.frag on the renderer's own intermediate images with flags set by hand
    (a coarse air-light texel, a surface pixel) against upsample_airlight's alpha."""
    r = default_renderer()
    s, w, h = 4, 90, 51
    scene = ltsd.load_scene("default").with_overrides(width=w, height=h, N=8, airlight_scale=s)
    r.render(scene)
    _, (air, air_guide) = r.guided_target("airlight", -(-w // s), -(-h // s))
    _, (surface, guide) = r.guided_target("surface", w, h)

    def tex(t):
        return np.frombuffer(t.read(), np.float32).reshape(t.size[1], t.size[0], 4).copy()

    a, sf = tex(air), tex(surface)
    a[5, 7, 3] = 0.0
    a[0, 0, 3] = 0.0
    sf[30, 60, 3] = 0.0
    air.write(a.tobytes())
    surface.write(sf.tobytes())
    fbo = r.draw(r.program("airlight_upsample.frag"), scene, w, h, {"u_scale": float(s)},
                 textures={"u_air": air, "u_air_guide": air_guide, "u_guide": guide, "u_surface": surface})
    got = r.read_rgba(fbo, w, h)[::-1]  # the shader's row order (bottom-up), as the twin's
    ref = upsample_airlight(a, tex(air_guide)[..., :3], tex(guide), sf, s)
    assert ref.shape == (h, w, 4)
    assert np.array_equal(got[..., 3], ref[..., 3])
    assert 1 < np.count_nonzero(ref[..., 3] == 0.0) < w * h // 10 and ref[30, 60, 3] == 0.0


def test_the_viewer_shows_flagged_pixels_magenta(ctx):
    from ltsd.viewer.display import Blit

    img = np.full((6, 8, 4), 0.5, np.float32)
    img[..., 3] = 1.0
    img[2, 3, 3] = 0.0
    tex = ctx.texture((8, 6), 4, img.tobytes(), dtype="f4")
    out = ctx.texture((8, 6), 4)
    fbo = ctx.framebuffer(color_attachments=[out])
    blit = Blit(ctx)
    try:
        blit.draw(fbo, (0, 0, 8, 6), tex)
        px = np.frombuffer(fbo.read(components=3), np.uint8).reshape(6, 8, 3)
        assert px[2, 3].tolist() == [255, 0, 255]
        others = np.delete(px.reshape(-1, 3), 2 * 8 + 3, axis=0)
        assert np.all(others == others[0]) and others[0].tolist() != [255, 0, 255]
    finally:
        blit.release()
        fbo.release()
        out.release()
        tex.release()
