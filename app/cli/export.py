"""`ltsd export-tables`: the tables and the standalone in-scatter GLSL for engines (ltsd.web.export)."""

from __future__ import annotations

from pathlib import Path

from ltsd.cli.options import check_output_folder
from ltsd.errors import UserError
from ltsd.web.export import export_tables


def cmd_export_tables(args) -> int:
    check_output_folder(args.output)
    try:
        paths = export_tables(Path(args.output))
    except OSError as exc:
        raise UserError(f"{args.output}: cannot write the tables there ({exc.strerror or exc})") from None
    print(f"wrote {len(paths)} files into {args.output}/: " + ", ".join(p.name for p in paths))
    return 0


def register(sub):
    p = sub.add_parser("export-tables", help="write every lookup table (.bin + JSON manifest, .exr) and ltsd_inscatter.glsl for engines")
    p.add_argument("-o", "--output", required=True, help="folder to write into")
    p.set_defaults(func=cmd_export_tables)
