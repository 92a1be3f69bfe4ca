"""GLSL source composition: a tiny `#include "file.glsl"` preprocessor with #line bookkeeping.

Every file in glsl/ is included at most once per program (include guards are implicit). Each
file gets a GLSL source-string number, and `#line` directives keep line numbers true, so a
compiler message `3:17(2): error` can be rewritten as `airlight.glsl:17: error`.

The `#version` line and precision qualifiers come from a prelude injected here, so the same
sources can later be built for GLSL ES 3.00 (WebGL2).
"""

from __future__ import annotations

import pathlib
import re
from contextlib import contextmanager
from dataclasses import dataclass, field
from importlib import resources

import moderngl

_INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"\s*$')

PRELUDES = {
    "430": "#version 430 core\n",
    "es300": "#version 300 es\nprecision highp float;\nprecision highp int;\nprecision highp sampler2D;\n",
    "none": "",  # a file to paste after someone else's #version line (ltsd export-tables)
}


class ShaderError(RuntimeError):
    """A shader failed to preprocess, compile or link; the message names real files and lines."""


_SOURCES_OVERRIDE: list = []  # glsl_sources: a directory to read instead of ltsd/glsl while set


def glsl_dir():
    return _SOURCES_OVERRIDE[-1] if _SOURCES_OVERRIDE else resources.files("ltsd.glsl")


@contextmanager
def glsl_sources(path):
    """Read the GLSL files from directory `path` instead of ltsd/glsl while inside (a study of
    variants of the pass: ltsd.studies.shadow_breakdown). A Renderer keeps the programs it built."""
    _SOURCES_OVERRIDE.append(pathlib.Path(path))
    try:
        yield
    finally:
        _SOURCES_OVERRIDE.pop()


def read_glsl(name: str) -> str:
    path = glsl_dir() / name
    if not path.is_file():
        raise ShaderError(f"GLSL include not found: {name!r} (looked in {glsl_dir()})")
    return path.read_text(encoding="utf-8")


@dataclass
class Source:
    """A composed shader: the text and the source-string number of each file."""

    text: str
    files: list[str] = field(default_factory=list)

    def explain(self, log: str) -> str:
        """Rewrite driver messages `N:LINE(COL)` / `N(LINE)` to `file.glsl:LINE`."""

        def sub(m: re.Match) -> str:
            idx, line = int(m.group(1)), m.group(2)
            name = self.files[idx] if 0 <= idx < len(self.files) else f"<string {idx}>"
            return f"{name}:{line}"

        log = re.sub(r"\b(\d+):(\d+)\(\d+\)", sub, log)  # Mesa
        log = re.sub(r"\b(\d+)\((\d+)\)", sub, log)  # NVIDIA
        return log


def compose(main: str, *, defines: dict[str, object] | None = None, prelude: str = "430",
            main_name: str = "<main>", line_directives: bool = True) -> Source:
    """Compose `main` (GLSL text, may #include files from glsl/) into one source string.
    line_directives=False marks each file with a comment instead of #line (standalone files)."""
    files = [main_name]
    seen: set[str] = set()

    def expand(text: str, file_index: int, stack: tuple[str, ...]) -> list[str]:
        out = [f"#line 1 {file_index}" if line_directives else f"// ---- {files[file_index]}"]
        for lineno, line in enumerate(text.splitlines(), start=1):
            m = _INCLUDE.match(line)
            if not m:
                out.append(line)
                continue
            name = m.group(1)
            if name in stack:
                raise ShaderError(f"{files[file_index]}:{lineno}: circular #include of {name!r}")
            if name not in seen:
                seen.add(name)
                files.append(name)
                out.extend(expand(read_glsl(name), len(files) - 1, stack + (name,)))
            if line_directives:
                out.append(f"#line {lineno + 1} {file_index}")
        return out

    head = [PRELUDES[prelude].rstrip("\n")] if PRELUDES[prelude] else []
    for key, value in (defines or {}).items():
        head.append(f"#define {key} {value}")
    body = expand(main, 0, (main_name,))
    return Source("\n".join(head + body) + "\n", files)


def build_program(ctx: moderngl.Context, *, vertex: Source | None = None, fragment: Source | None = None,
                  compute: Source | None = None):
    """Compile a program from composed sources, turning driver errors into ShaderError."""
    try:
        if compute is not None:
            return ctx.compute_shader(compute.text)
        return ctx.program(vertex_shader=vertex.text, fragment_shader=fragment.text)
    except moderngl.Error as exc:
        srcs = [s for s in (compute, vertex, fragment) if s is not None]
        msg = str(exc)
        for s in srcs:
            msg = s.explain(msg)
        raise ShaderError(msg) from None
