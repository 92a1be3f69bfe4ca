"""`ltsd web` (issue 17): the LTSD pass in a real browser.

Debian's chromium-headless-shell (WebGL2 in software through SwiftShader), driven by Playwright
(ltsd.web.browser: it launches the system binary), loads the written page from a server on
127.0.0.1. The embed view of default and halo at 160x90 is compared with
`ltsd render SCENE --width 160 --height 90` (8-bit sRGB): mean |difference| <= 2/255, 99th
percentile <= 10/255; the browser's log has no WebGL error; a changed g changes the image (to
the CLI's image at that g). Both tone-map through glsl/tonemap.glsl / its numpy twin."""

from __future__ import annotations

import time

import numpy as np
import pytest
from PIL import Image

from ltsd.cli import main
from ltsd.scene import load_scene
from ltsd.web import write_site
from ltsd.web.browser import browser as open_browser
from ltsd.web.browser import chromium_path, open_page, screenshot, served

W, H = 160, 90


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    root = tmp_path_factory.mktemp("site")
    for name in ("default", "halo"):
        write_site(load_scene(name), root / name)
    with served(root) as url:
        yield url


@pytest.fixture(scope="module")
def browser():
    if not chromium_path():
        pytest.fail("no headless Chromium: README command 2 installs Debian's chromium-headless-shell "
                    "(sh tools/system-packages.sh test), or set LTSD_CHROMIUM")
    with open_browser() as b:
        yield b


def shoot(b, url):
    page, log = open_page(b, url, W, H)
    img = screenshot(page, clip={"x": 0, "y": 0, "width": W, "height": H})
    page.close()
    return img, log


def cli_png(name, tmp_path, *extra):
    out = tmp_path / f"{name}.png"
    assert main(["render", name, "--width", str(W), "--height", str(H), *extra, "-o", str(out)]) == 0
    return np.asarray(Image.open(out).convert("RGB"))


def webgl_errors(log):
    return [m for m in log if m[0] in ("error", "pageerror") or "GL_INVALID" in m[1] or "WebGL: " in m[1]
            or "CONTEXT_LOST" in m[1]]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["default", "halo"])
def test_embed_view_matches_cli_render(site, browser, tmp_path, name):
    img, log = shoot(browser, f"{site}/{name}/index.html?embed=1&width={W}&height={H}")
    ref = cli_png(name, tmp_path)
    d = np.abs(img.astype(int) - ref.astype(int))
    mean, p99 = d.mean(), np.percentile(d, 99)
    print(f"\n{name}: browser vs ltsd render, mean |diff| {mean:.3f}/255, 99th pct {p99:.1f}/255, max {d.max()}/255; log {log}")
    assert not webgl_errors(log), log
    assert mean <= 2.0 and p99 <= 10.0


@pytest.mark.slow
def test_changed_g_changes_the_image(site, browser, tmp_path):
    a, _ = shoot(browser, f"{site}/default/index.html?embed=1&width={W}&height={H}")
    b, log = shoot(browser, f"{site}/default/index.html?embed=1&width={W}&height={H}&g=0.9")
    ref = cli_png("default", tmp_path, "--g", "0.9")
    assert not webgl_errors(log), log
    assert np.abs(a.astype(int) - b.astype(int)).mean() > 1.0
    assert np.abs(b.astype(int) - ref.astype(int)).mean() <= 2.0  # and it is the g = 0.9 image


def error_message(browser, url, size, timeout_ms):
    """The page at url must end in ltsd:error: the message it shows."""
    page = browser.new_page(viewport={"width": size[0], "height": size[1]})
    page.goto(url)
    page.wait_for_function("document.title === 'ltsd:ready' || document.title === 'ltsd:error'", timeout=timeout_ms)
    assert page.title() == "ltsd:error"
    text = page.locator("#error").inner_text()
    page.close()
    return text


@pytest.mark.slow
def test_analytic_shadows_on_software_webgl_are_refused(site, browser):
    """?shadows=analytic in software WebGL (SwiftShader: it lost its context after 379 s compiling
    the shadowed pass) ends in a clear message, not a hung tab; the panel offers no shadows select."""
    url = f"{site}/default/index.html?embed=1&width={W}&height={H}&shadows=analytic"
    assert "needs a GPU" in error_message(browser, url, (W, H), 120_000)


@pytest.mark.slow
def test_full_page_draws_with_its_panel(site, browser):
    """The page without embed: the panel's controls are there and the frame time is shown."""
    page, log = open_page(browser, f"{site}/default/index.html", 960, 400)
    # selects: nodes, T(A), peak lobes, tone curve (no shadows select in software WebGL)
    assert page.locator("#panel input[type=range]").count() >= 8 and page.locator("#panel select").count() == 4
    assert "ms" in page.locator("#frame").inner_text()
    page.close()
    assert not webgl_errors(log), log


@pytest.mark.slow
def test_without_webgl_the_page_says_so(site, browser):
    """A browser without WebGL: the page shows a clear message (and reports ltsd:error)."""
    from ltsd.web.browser import CHROMIUM_ARGS

    b = browser.browser_type.launch(executable_path=chromium_path(), args=[*CHROMIUM_ARGS, "--disable-webgl", "--disable-3d-apis"])
    assert "WebGL2 is not available" in error_message(b, f"{site}/default/index.html", (960, 400), 60_000)
    b.close()


@pytest.mark.slow
def test_after_a_drag_the_page_refines_to_the_cli_render(site, browser, tmp_path):
    """While a drag is held the page shows the coarse frame (at most half size, half of N
    in software WebGL); after it, the full frame is drawn in tiles and must be `ltsd render` of the
    dragged camera (the embed tolerance above)."""
    page, log = open_page(browser, f"{site}/default/index.html?embed=1&width={W}&height={H}", W, H)
    assert page.evaluate("ltsdStatus()")["refined"]
    page.mouse.move(80, 45)
    page.mouse.down()
    page.mouse.move(110, 35, steps=4)
    page.wait_for_function(f"ltsdStatus().on_screen.size[0] < {W}", timeout=60_000)
    moving = page.evaluate("ltsdStatus()")
    page.mouse.up()
    page.wait_for_function("ltsdStatus().refined", timeout=240_000)
    rested = page.evaluate("ltsdStatus()")
    cam = page.evaluate("ltsdCamera()")
    img = screenshot(page, clip={"x": 0, "y": 0, "width": W, "height": H})
    page.close()
    N = load_scene("default").N
    assert moving["on_screen"]["size"][0] <= W // 2 and moving["on_screen"]["N"] == max(4, N // 2) and not moving["refined"]
    assert rested["on_screen"] == {"size": [W, H], "N": N} and rested["tiles"] >= 1
    pos, at = (",".join(repr(float(x)) for x in cam[k]) for k in ("position", "look_at"))
    ref = cli_png("default", tmp_path, "--set", f"camera.position=[{pos}]", "--set", f"camera.look_at=[{at}]")
    d = np.abs(img.astype(int) - ref.astype(int))
    print(f"\nafter a drag: browser vs ltsd render, mean |diff| {d.mean():.3f}/255, 99th pct {np.percentile(d, 99):.1f}/255; "
          f"full frame {rested['full_ms']:.0f} ms in {rested['tiles']} tiles")
    assert not webgl_errors(log), log
    assert d.mean() <= 2.0 and np.percentile(d, 99) <= 10.0


@pytest.mark.slow
def test_the_page_answers_a_g_change_while_it_refines(site, browser):
    """During the full frame's tiles, moving the g slider must cancel the refinement and
    show a coarse frame at the new g. The time from the input to that frame is printed (a figure,
    not an assertion: SwiftShader on a shared machine)."""
    w, h = 320, 180
    page, log = open_page(browser, f"{site}/default/index.html?width={w}&height={h}&N=16", 960, 400)
    box = page.locator("#view").bounding_box()
    page.mouse.move(box["x"] + 100, box["y"] + 80)
    page.mouse.down()
    page.mouse.move(box["x"] + 140, box["y"] + 70, steps=4)
    page.mouse.up()
    page.wait_for_function("ltsdStatus().refining && ltsdStatus().fraction > 0.1", timeout=240_000)
    before = page.evaluate("ltsdStatus()")
    t = time.perf_counter()
    page.locator("#method input[type=range]").nth(1).fill("0.3")  # the g slider: input + change events
    handled_ms = 1000 * (time.perf_counter() - t)  # the page's main thread took the events
    page.wait_for_function("ltsdStatus().answer_ms !== null", timeout=240_000)
    after = page.evaluate("ltsdStatus()")
    page.wait_for_function("ltsdStatus().refined", timeout=240_000)
    rested = page.evaluate("ltsdStatus()")
    page.close()
    assert not webgl_errors(log), log
    assert before["g"] == 0.5 and after["g"] == 0.3 and not before["refined"]
    assert after["frames"] > before["frames"] and after["fraction"] < before["fraction"] or not after["refining"]
    assert rested["refined"] and rested["g"] == 0.3
    print(f"\ng change during refinement ({100 * before['fraction']:.0f}% done): input handled in {handled_ms:.0f} ms "
          f"(Playwright's fill, round trip); coarse frame at the new g "
          f"after {after['answer_ms']:.0f} ms (tile budget {after['budget_ms']} ms); full frame {rested['full_ms']:.0f} ms "
          f"in {rested['tiles']} tiles")
