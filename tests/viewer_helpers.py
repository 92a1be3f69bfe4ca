"""Helpers of the viewer's window tests (tests/viewer/test_viewer.py, tests/reference/test_ratio_shadows.py): the image
size, the CLI and PNG readers, running `ltsd view --script` under a display, reading its `print`
states, and real X events (XTest keys, WM_DELETE_WINDOW). The Xvfb fixture is in conftest.py."""

from __future__ import annotations

import ctypes
import json
import os
import select
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest

W, H = 96, 54


def cli(*args, cwd=None, timeout=300):
    return subprocess.run([sys.executable, "-m", "ltsd.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout)


def png(path) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB")).astype(np.int16)


def viewer_env(display):
    env = dict(os.environ, DISPLAY=display)
    env.pop("WAYLAND_DISPLAY", None)
    return env


def run_viewer(display, script_text, tmp_path, *args, timeout=240):
    script = tmp_path / "script.txt"
    script.write_text(script_text)
    r = subprocess.run([sys.executable, "-m", "ltsd.cli", "view", *map(str, args), "--script", str(script)],
                       capture_output=True, text=True, cwd=tmp_path, env=viewer_env(display), timeout=timeout)
    return r


def assert_clean_exit(r):
    assert r.returncode == 0, f"rc {r.returncode}\nstdout:\n{r.stdout}\nstderr:\n{r.stderr}"
    assert "GL error" not in r.stderr and "GL errors: 0" in r.stdout, r.stdout + r.stderr
    assert "Traceback" not in r.stderr, r.stderr


def states(stdout):
    return [json.loads(ln.split("state ", 1)[1]) for ln in stdout.splitlines() if ln.startswith("ltsd view: state ")]


class _XClientMessageEvent(ctypes.Structure):
    _fields_ = [("type", ctypes.c_int), ("serial", ctypes.c_ulong), ("send_event", ctypes.c_int),
                ("display", ctypes.c_void_p), ("window", ctypes.c_ulong), ("message_type", ctypes.c_ulong),
                ("format", ctypes.c_int), ("data", ctypes.c_long * 5)]


class _XEvent(ctypes.Union):
    _fields_ = [("xclient", _XClientMessageEvent), ("pad", ctypes.c_long * 24)]


_XErrorHandler = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p)
_ignore_x_errors = _XErrorHandler(lambda d, e: 0)  # Xlib's default handler would exit() pytest


def _x11():
    x = ctypes.CDLL("libX11.so.6")
    x.XSetErrorHandler.argtypes = [_XErrorHandler]
    x.XSetErrorHandler(_ignore_x_errors)
    x.XOpenDisplay.restype, x.XOpenDisplay.argtypes = ctypes.c_void_p, [ctypes.c_char_p]
    x.XInternAtom.restype, x.XInternAtom.argtypes = ctypes.c_ulong, [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int]
    x.XSendEvent.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.c_int, ctypes.c_long, ctypes.POINTER(_XEvent)]
    x.XFlush.argtypes = x.XCloseDisplay.argtypes = [ctypes.c_void_p]
    x.XKeysymToKeycode.restype, x.XKeysymToKeycode.argtypes = ctypes.c_ubyte, [ctypes.c_void_p, ctypes.c_ulong]
    x.XSetInputFocus.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.c_int, ctypes.c_ulong]
    return x


def x_close_window(display, wid):
    """What a window manager's close button sends: WM_PROTOCOLS / WM_DELETE_WINDOW."""
    x = _x11()
    d = x.XOpenDisplay(display.encode())
    ev = _XEvent()
    c = ev.xclient
    c.type, c.window, c.format = 33, wid, 32  # ClientMessage
    c.message_type = x.XInternAtom(d, b"WM_PROTOCOLS", 0)
    c.data[0] = x.XInternAtom(d, b"WM_DELETE_WINDOW", 0)
    assert x.XSendEvent(d, wid, 0, 0, ctypes.byref(ev))
    x.XFlush(d)
    x.XCloseDisplay(d)


def x_keys(display, wid, keysyms):
    """Real key presses through the X server (XTest), keyboard focus on the window. keysyms:
    a list of chords, each a list of X keysyms pressed in order and released in reverse."""
    x = _x11()
    t = ctypes.CDLL("libXtst.so.6")
    t.XTestFakeKeyEvent.argtypes = [ctypes.c_void_p, ctypes.c_uint, ctypes.c_int, ctypes.c_ulong]
    d = x.XOpenDisplay(display.encode())
    x.XSetInputFocus(d, wid, 2, 0)  # RevertToParent, CurrentTime
    for chord in keysyms:
        codes = [x.XKeysymToKeycode(d, k) for k in chord]
        for kc in codes:
            t.XTestFakeKeyEvent(d, kc, 1, 0)
        for kc in reversed(codes):
            t.XTestFakeKeyEvent(d, kc, 0, 20)
        x.XFlush(d)
        time.sleep(0.5)  # a few frames between chords
    x.XCloseDisplay(d)


XK_ESCAPE, XK_CONTROL_L, XK_S = 0xFF1B, 0xFFE3, 0x73
XK_R = 0x72


def start_xvfb():
    """Yields the display of a fresh Xvfb (-displayfd), or skips when there is none."""
    exe = shutil.which("Xvfb")
    if exe is None:
        pytest.skip("Xvfb is not installed (apt-get install xvfb; .ci/run installs it)")
    for mod in ("glfw", "imgui_bundle", "tomli_w"):
        pytest.importorskip(mod, reason=f"the viewer extra is not installed ({mod}): pip install '.[viewer]'")
    r, w = os.pipe()
    proc = subprocess.Popen([exe, "-displayfd", str(w), "-screen", "0", "1024x768x24", "-nolisten", "tcp"],
                            pass_fds=(w,), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    os.close(w)
    num = b""
    t_end = time.time() + 30
    while time.time() < t_end and not num.endswith(b"\n"):
        ready, _, _ = select.select([r], [], [], 0.5)
        if ready:
            chunk = os.read(r, 64)
            if not chunk:
                break
            num += chunk
        elif proc.poll() is not None:
            break
    os.close(r)
    if not num.strip().isdigit():
        proc.kill()
        err = proc.stderr.read().decode(errors="replace")[-500:]
        pytest.skip(f"Xvfb could not start: {err or 'no display number reported'}")
    yield f":{int(num)}"
    proc.terminate()
    proc.wait(timeout=10)
