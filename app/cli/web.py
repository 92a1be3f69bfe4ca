"""`ltsd web`: write the WebGL2 page (ltsd.web) and optionally serve it."""

from __future__ import annotations

from pathlib import Path

from ltsd.cli.options import add_scene_options, check_output_folder, scene_from_args
from ltsd.errors import UserError
from ltsd.web import serve, write_site


def cmd_web(args) -> int:
    scene = scene_from_args(args)
    check_output_folder(args.output)
    try:
        out = write_site(scene, Path(args.output))
    except OSError as exc:
        raise UserError(f"{args.output}: cannot write the page there ({exc.strerror or exc})") from None
    print(f"wrote {out}/ (index.html, ltsd.js, shaders/, tables/, scene.json); open it through a web server, "
          f"e.g. (cd {out} && python3 -m http.server)")
    if args.serve is not None:
        serve(out, args.serve)
    return 0


def register(sub):
    p = sub.add_parser("web", help="write a self-contained WebGL2 page of the LTSD pass (and optionally serve it)")
    add_scene_options(p)
    p.add_argument("-o", "--output", required=True, help="folder to write the page into")
    p.add_argument("--serve", nargs="?", type=int, const=8000, default=None, metavar="PORT",
                   help="serve the folder on 127.0.0.1:PORT (default 8000) after writing it")
    p.set_defaults(func=cmd_web)
