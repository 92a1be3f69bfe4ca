"""The viewer's fixed texts and sizes: display modes, keys and mouse, script commands."""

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
  wait-refined [SECONDS]   wait until the full-resolution frame is on screen (default: at most 300 s)
  wait-refining [SECONDS]  wait until a refinement is in progress (some bands drawn, not complete)
  refine on|off            rest refinement to full resolution (on by default)
  watch on|off             print each change of the state with its time (for latency figures)
  screenshot PATH [PATH2]  write what the screenshot key writes, to these paths (.png / .exr / .npy)
  save PATH                save the state as a TOML scene
  grab PATH [image]        the window's pixels as PNG (or only the image rectangle)
  reload | print | quit    (print: the state as JSON, with the image on screen: size, scale, N, refined)
"""
