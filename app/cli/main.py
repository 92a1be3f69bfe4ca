"""The `ltsd` command: a thin layer over the Python API.

Exit codes: 0 success, 2 bad input (a clear message, no traceback), 1 internal error.
`--debug` shows the traceback of any failure.
"""

from __future__ import annotations

import argparse
import platform
import sys

import ltsd.cli.export
import ltsd.cli.reference
import ltsd.cli.render
import ltsd.cli.schema
import ltsd.cli.view
import ltsd.cli.web
import ltsd.fit_tables.fit_ltc
import ltsd.fit_tables.fit_ltsd
from ltsd.errors import UserError  # noqa: F401  (re-exported: subcommand modules raise it)
from ltsd.gpu.context import GLContextError
from ltsd.gpu.renderer import LoopBudgetError
from ltsd.maths.tables import TableError
from ltsd.scene import SceneError
from ltsd import __version__
from ltsd.gpu.context import create_context, describe
from ltsd.scene import GClampWarning


def cmd_info(args) -> int:
    import moderngl
    import numpy

    print(f"ltsd {__version__}")
    print(f"python {platform.python_version()} ({sys.executable})")
    print(f"numpy {numpy.__version__}, moderngl {moderngl.__version__}")
    ctx = create_context()
    d = describe(ctx)
    print(f"GL renderer: {d['renderer']}")
    print(f"GL vendor: {d['vendor']}")
    print(f"GL version: {d['version']} (core {d['version_code'] // 100}.{(d['version_code'] // 10) % 10})")
    print(f"GL max texture size: {d['max_texture_size']}")
    ctx.release()
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="ltsd", description="LTSD single scattering: fog lit by polygonal area lights.")
    p.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    s = sub.add_parser("info", help="versions of Python, moderngl and the OpenGL renderer in use")
    s.set_defaults(func=cmd_info)
    for register in _registrars():
        register(sub)
    return p


def _registrars():
    """Each subcommand's module registers its parser (keeps this file thin)."""
    cli, fit = ltsd.cli, ltsd.fit_tables
    return [cli.render.register, cli.reference.register, fit.fit_ltsd.register, fit.fit_ltc.register, cli.view.register,
            cli.web.register, cli.export.register, cli.schema.register]


def _show_warning(message, category, filename, lineno, file=None, line=None, _default=None):
    """Warnings about the user's input (ltsd.scene.GClampWarning, ...) as one plain line."""
    if issubclass(category, GClampWarning):
        print(f"ltsd: warning: {message}", file=sys.stderr if file is None else file)
    else:
        _default(message, category, filename, lineno, file, line)


def main(argv=None) -> int:
    import functools
    import warnings

    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with warnings.catch_warnings():  # issue 8: input warnings print as "ltsd: warning: ..."
            if not args.debug:
                warnings.showwarning = functools.partial(_show_warning, _default=warnings.showwarning)
            return int(args.func(args) or 0)
    except KeyboardInterrupt:
        return 130
    except Exception as exc:
        if args.debug:
            raise
        if isinstance(exc, (UserError, SceneError, TableError)):  # bad input: exit 2
            print(f"ltsd: error: {exc}", file=sys.stderr)
            return 2
        if isinstance(exc, (GLContextError, LoopBudgetError)):  # the GL driver's limits, not a bug
            print(f"ltsd: error: {exc}", file=sys.stderr)
            return 1
        print(f"ltsd: internal error: {type(exc).__name__}: {exc} (rerun with --debug for the traceback)",
              file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
