"""Drive the page in a real headless browser: Debian's chromium-headless-shell (WebGL2 in
software through SwiftShader) under Playwright, which launches the system binary and downloads
no browser of its own. Used by the tests and by `python -m ltsd.web.browser` (the README's
screenshot and the page's frame time)."""

from __future__ import annotations

import argparse
import functools
import http.server
import io
import os
import shutil
import threading
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from ltsd.scene import load_scene
from ltsd.web import write_site

CHROMIUM_ARGS = ["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--no-sandbox", "--disable-gpu-sandbox",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run"]


def chromium_path() -> str | None:
    return os.environ.get("LTSD_CHROMIUM") or shutil.which("chromium-headless-shell") or shutil.which("chromium")


@contextmanager
def served(folder: Path):
    """Serve `folder` on 127.0.0.1 (a free port) in a thread; yields the base URL."""
    class Quiet(http.server.SimpleHTTPRequestHandler):
        def log_message(self, *args):
            pass

    handler = functools.partial(Quiet, directory=str(folder))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}"
    finally:
        server.shutdown()
        server.server_close()


@contextmanager
def browser():
    from playwright.sync_api import sync_playwright

    path = chromium_path()
    if not path:
        raise RuntimeError("no headless Chromium: install Debian's chromium-headless-shell "
                           "(sh tools/system-packages.sh test), or set LTSD_CHROMIUM")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=path, args=CHROMIUM_ARGS)
        try:
            yield b
        finally:
            b.close()


def open_page(b, url: str, width: int, height: int, timeout_s: float = 240.0):
    """(page, console log) once the page's first complete frame is drawn (title ltsd:ready)."""
    page = b.new_page(viewport={"width": width, "height": height})
    log = []
    page.on("console", lambda m: log.append((m.type, m.text)))
    page.on("pageerror", lambda e: log.append(("pageerror", str(e))))
    page.goto(url)
    page.wait_for_function("document.title === 'ltsd:ready' || document.title === 'ltsd:error'", timeout=timeout_s * 1000)
    if page.title() != "ltsd:ready":
        raise RuntimeError(f"the page reported an error: {log}")
    return page, log


def screenshot(page, clip=None) -> np.ndarray:
    from PIL import Image

    png = page.screenshot(clip=clip) if clip else page.screenshot()
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))


def frame_ms(page, frames: int = 3) -> float:
    """Median time of `frames` full frames, the page's own measurement: the sum of the full
    frame's tiles (GPU timer query where the browser has one, else wall time to completion)."""
    times = []
    for _ in range(frames):
        page.evaluate("""() => new Promise((done) => { const before = document.title;
            window.ltsdRedraw(); const wait = () => window.ltsdPending() ? requestAnimationFrame(wait) : done();
            requestAnimationFrame(wait); })""")
        times.append(page.evaluate("window.ltsdLastFrameMs"))
    return float(np.median(times))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ltsd.web.browser",
                                 description="screenshot the page with its panel, and time its frames, in headless Chromium")
    ap.add_argument("scene", nargs="?", default="default")
    ap.add_argument("--screenshot", help="PNG of the whole page (panel visible)")
    ap.add_argument("--time", nargs=2, type=int, metavar=("W", "H"), help="median frame time of the embed view at W x H")
    ap.add_argument("--N", type=int, default=None)
    ap.add_argument("--frames", type=int, default=3)
    args = ap.parse_args(argv)
    import tempfile

    from PIL import Image

    with tempfile.TemporaryDirectory() as tmp:
        site = write_site(load_scene(args.scene), Path(tmp) / "site")
        with served(site) as url, browser() as b:
            if args.screenshot:
                page, _ = open_page(b, f"{url}/index.html", 960, 400)
                Image.fromarray(screenshot(page)).save(args.screenshot)
                print(f"wrote {args.screenshot}")
                page.close()
            if args.time:
                w, h = args.time
                n = f"&N={args.N}" if args.N else ""
                page, _ = open_page(b, f"{url}/index.html?embed=1&width={w}&height={h}{n}", w, h)
                ms = frame_ms(page, args.frames)
                shown = page.evaluate("document.getElementById('frame').textContent")
                print(f"{args.scene} {w}x{h}{' N = ' + str(args.N) if args.N else ''}: median frame {ms:.1f} ms "
                      f"in headless Chromium ({shown})")
                page.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
