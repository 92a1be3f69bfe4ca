"""`ltsd schema`: the scene file format as a JSON Schema (ltsd.scene.schema), for editors.

A TOML editor that reads taplo's directive validates and completes a scene file against it:
write it with `ltsd schema -o ltsd-scene.schema.json`, then start the scene file with
`#:schema PATH`, PATH relative to the scene file (`#:schema ../ltsd-scene.schema.json` for a
scene in scenes/ with the schema at the repository root)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ltsd.errors import UserError
from ltsd.scene.schema import scene_json_schema


def cmd_schema(args) -> int:
    text = json.dumps(scene_json_schema(), indent=2) + "\n"
    if args.output is None:
        sys.stdout.write(text)
        return 0
    try:
        Path(args.output).write_text(text, encoding="utf-8")
    except OSError as exc:
        raise UserError(f"{args.output}: cannot write ({exc.strerror})") from None
    print(f"wrote the scene file JSON Schema to {args.output}")
    return 0


def register(sub):
    p = sub.add_parser("schema", help="print the JSON Schema of the scene file format (editor completion and validation)")
    p.add_argument("-o", "--output", metavar="FILE", help="write it to FILE instead of standard output")
    p.set_defaults(func=cmd_schema)
