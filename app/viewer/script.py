"""`ltsd view --script FILE`: drive the viewer without a person (tests, docs): one command per
line (SCRIPT_HELP), fed through the same GLFW input path as a person's keys and mouse."""

from __future__ import annotations

import json
import shlex
import sys
import time
import tomllib
from pathlib import Path

from ltsd.errors import UserError
from ltsd.viewer.controls import DISPLAY_MODES, SCRIPT_HELP


# ====================================================================== scripting
class Script:
    """Runs SCRIPT_HELP's commands between frames, feeding synthetic input through the same
    GLFW callback path as real input (imgui's GLFW backend -> io -> the viewer's handlers)."""

    def __init__(self, path, viewer):
        text = sys.stdin.read() if str(path) == "-" else Path(path).read_text(encoding="utf-8")
        self.lines = [ln.strip() for ln in text.splitlines() if ln.strip() and not ln.strip().startswith("#")]
        self.v = viewer
        self.wait_frames = 0
        self.wait_spp = 0
        self.wait_refined = None  # deadline (perf_counter) of `wait-refined` / `wait-refining`
        self.until_started = False  # `wait-refining`: until a refinement is in progress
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
        if self.wait_refined is not None:
            if not v._needs_ltsd():
                self.fail("wait-refined: the LTSD display is not on")
            elif not (v._refine is not None and not v._refine.done and v._refine.bands > 0) if self.until_started else not v.refined:
                if time.perf_counter() > self.wait_refined:
                    self.fail("wait-refining: no refinement started in time" if self.until_started
                              else "wait-refined: the full-resolution frame was not complete in time")
                return
            self.wait_refined = None
        while self.lines and not self.pending and not self.wait_frames and not self.wait_spp and self.wait_refined is None:
            line = self.lines.pop(0)
            try:
                self.run(shlex.split(line))
            except (UserError, ValueError, KeyError, IndexError, AttributeError) as exc:
                self.fail(f"{line!r}: {exc}")
        if not self.lines and not self.pending and not self.wait_frames and not self.wait_spp and self.wait_refined is None:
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
            self.light(int(args[0]), args[1], args[2:])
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
        elif cmd in ("wait-refined", "wait-refining"):
            self.wait_refined = time.perf_counter() + (float(args[0]) if args else 300.0)
            self.until_started = cmd == "wait-refining"
        elif cmd in ("refine", "watch"):
            setattr(v, "refine_on" if cmd == "refine" else "watch", args[0] in ("on", "1", "true"))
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
            self.print_state()
        elif cmd == "quit":
            v._should_close = True
        else:
            raise UserError(f"unknown script command {cmd!r}\n{SCRIPT_HELP}")

    def light(self, i, field, values):
        """`light I FIELD VALUES`: one field of light i, as the panel sets it."""
        st = self.v.state
        nums = [float(x) for x in values] if field != "two_sided" else None
        if field in ("position", "rotation", "size"):
            ok = st.light_transform(i, **{field: nums})
        elif field == "color":
            ok = st.set(f"lights.{i}.color", nums)
        elif field == "intensity":
            ok = st.set(f"lights.{i}.intensity", nums[0])
        elif field == "two_sided":
            ok = st.set(f"lights.{i}.two_sided", values[0].lower() in ("1", "true", "on", "yes"))
        else:
            raise UserError(f"light field {field!r}: position, rotation, size, color, intensity or two_sided")
        if not ok:
            raise UserError(st.error)

    def print_state(self):
        """`print`: the viewer's state as one JSON line (what the tests read)."""
        v, st = self.v, self.v.state
        mc = v.mc.spp if v.mc else None
        info = {"frame": v.frame, "display": v.display, "scale": v.scale, "size": v.display_size(),
                "mc_spp": mc, "renders": v.renders, "help": v.show_help, "panel": v.panel, "render_ms": round(v.render_ms, 2),
                "on_screen": v.on_screen(), "refined": v.refined,
                "refine": round(v._refine.fraction, 4) if v._refine else 0.0,
                "refine_ms": round(v._refine.ms, 1) if v._refine else 0.0,
                "g": st.scene.g, "N": st.scene.N, "camera": [list(map(float, st.scene.camera.position)),
                                                            list(map(float, st.scene.camera.look_at))],
                "error": st.error, "mc_error": v.mc_error}
        print("ltsd view: state " + json.dumps(info), flush=True)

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
