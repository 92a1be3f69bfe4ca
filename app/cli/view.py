"""`ltsd view`: the interactive viewer (ltsd.viewer)."""

from __future__ import annotations

from ltsd.cli.options import SCENE_OPTIONS, add_scene_options, parse_set
from ltsd.errors import UserError
from ltsd.scene import SceneError
from ltsd.viewer.controls import CONTROLS, DISPLAY_MODES, SCRIPT_HELP
from ltsd.viewer.window import Viewer


# ====================================================================== CLI
def cmd_view(args) -> int:
    overrides = parse_set(args.set)
    for name in SCENE_OPTIONS:
        value = getattr(args, name, None)
        if value is not None:
            overrides[name] = value
    size = None
    if args.size:
        try:
            size = tuple(int(x) for x in args.size.lower().split("x"))
            assert len(size) == 2 and min(size) > 0
        except (ValueError, AssertionError):
            raise UserError(f"--size {args.size!r}: expected WIDTHxHEIGHT, e.g. 1280x720") from None
    try:
        import glfw  # noqa: F401
        import imgui_bundle  # noqa: F401
    except ImportError as exc:
        raise UserError(f"ltsd view needs the viewer extra ({exc.name} is missing): pip install 'ltsd[viewer]'") from None

    try:
        v = Viewer(args.scene, overrides=overrides, size=size, scale=args.scale, panel=not args.no_panel,
                   display=args.display, script=args.script, out_dir=args.out_dir, save_path=args.save_to,
                   shadows=args.shadows)
    except SceneError as exc:
        raise UserError(str(exc)) from None
    return v.run()


def register(sub):
    p = sub.add_parser("view", help="interactive viewer window (glfw + imgui): tweak N, g and the scene live",
                       description="Interactive viewer. Keys: " + "; ".join(f"{k}: {w}" for k, w in CONTROLS),
                       epilog=SCRIPT_HELP, formatter_class=__import__("argparse").RawDescriptionHelpFormatter)
    add_scene_options(p)
    p.add_argument("--size", help="window size WIDTHxHEIGHT in pixels")
    p.add_argument("--scale", type=float, help="render scale (default: 1, or automatic on a software rasterizer)")
    p.add_argument("--display", choices=DISPLAY_MODES, default="ltsd", help="start in LTSD, Monte Carlo or split view")
    p.add_argument("--no-panel", action="store_true", help="start with the panel hidden (Tab shows it)")
    p.add_argument("--shadows", default="none", choices=("none", "analytic", "ratio"),
                   help="analytic: the LTSD display with analytic shadows (the visible part of each light; a toggle "
                        "in the panel); ratio: the Monte Carlo display shows the shadow ratio estimator (LTSD x MC "
                        "shadowed/unshadowed)")
    p.add_argument("--out-dir", default=".", help="where screenshots go (default: the current directory)")
    p.add_argument("--save-to", help="TOML path for Ctrl+S (default OUT_DIR/SCENE-view.toml)")
    p.add_argument("--script", help="run viewer commands from this file ('-' = stdin), see below")
    p.set_defaults(func=cmd_view)
