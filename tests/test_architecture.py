"""Issue 15: the package's shape. Every import of an ltsd module, at module level or inside a
function, is an edge; the graph has no cycle, and the subpackages import one way only
(SPEC §7: cli / viewer / studies / web -> reference -> gpu -> maths, scene). No module is over
500 lines."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import numpy as np

import ltsd
import ltsd.fit_tables

PKG = Path(ltsd.__file__).parent
FIT = Path(ltsd.fit_tables.__file__).parent  # inside the package once installed, beside it in a checkout
LAYER = {"errors": 0, "image": 0, "scene": 1, "maths": 1, "gpu": 2, "reference": 3,
         "studies": 4, "viewer": 4, "web": 4, "cli": 5, "fit_tables": 4, "__init__": 6}


def modules() -> dict[str, Path]:
    out = {}
    for p in PKG.rglob("*.py"):
        rel = p.relative_to(PKG).with_suffix("")
        parts = ["ltsd", *rel.parts]
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    for p in FIT.glob("*.py"):
        out["ltsd.fit_tables" + ("" if p.stem == "__init__" else "." + p.stem)] = p
    return out


def imports(name: str, path: Path, known: set[str]) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    pkg = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = pkg.split(".")
                anchor = anchor[: len(anchor) - (node.level - 1)]
                base = ".".join(anchor + ([base] if base else []))
            targets = [base] + [f"{base}.{a.name}" for a in node.names]
        else:
            continue
        for t in targets:
            while t and t not in known:
                t = t.rpartition(".")[0]
            if t and t != name and t != "ltsd":
                out.add(t)
    return out


def graph():
    mods = modules()
    return {m: imports(m, p, set(mods)) for m, p in mods.items()}


def layer(mod: str) -> int:
    parts = mod.split(".")
    return LAYER[parts[1] if len(parts) > 1 else "__init__"]


def test_no_import_cycles():
    g = graph()
    seen, stack, cycles = set(), [], []

    def visit(m):
        if m in stack:
            cycles.append(stack[stack.index(m):] + [m])
            return
        if m in seen:
            return
        seen.add(m)
        stack.append(m)
        for n in sorted(g.get(m, ())):
            if n.startswith("ltsd.") and not n.startswith("ltsd.glsl") and not n.startswith("ltsd.scenes"):
                visit(n)
        stack.pop()

    for m in sorted(g):
        visit(m)
    assert not cycles, "\n".join(" -> ".join(c) for c in cycles)


def test_imports_run_one_way():
    bad = []
    for m, deps in graph().items():
        for d in deps:
            if d in ("ltsd.glsl", "ltsd.scenes", "ltsd.data") or m.startswith("ltsd.fit_tables") and d.startswith("ltsd.fit_tables"):
                continue
            if layer(d) > layer(m) or (layer(d) == layer(m) and d.split(".")[1] != m.split(".")[1] and layer(m) not in (1, 4)):
                bad.append(f"{m} -> {d}")
    assert not bad, "\n".join(sorted(bad))


def test_no_module_over_500_lines():
    long = {m: len(p.read_text().splitlines()) for m, p in modules().items()}
    assert not {m: n for m, n in long.items() if n > 500}


def test_renderer_makes_its_context_current():
    """A second standalone context becomes current when it is created; the renderer's next
    render must still be its own (the same image as before)."""
    import moderngl

    from ltsd.gpu.renderer import default_renderer
    from ltsd.scene import load_scene

    r = default_renderer()
    scene = load_scene("default").with_overrides(width=32, height=18, N=4)
    before = r.render(scene)
    other = moderngl.create_standalone_context(backend="egl", require=430)
    try:
        after = r.render(scene)
    finally:
        other.release()
        r.make_current()
    assert np.array_equal(before, after)


def test_every_path_a_glsl_header_names_exists():
    """The GLSL files and the page's ltsd.js name their numpy twins and neighbours by repository
    path (app/maths/polygon.py, tests/..., docs/...): each must exist in this checkout."""
    root = Path(__file__).resolve().parent.parent
    path = re.compile(r"[A-Za-z0-9_./-]+/[A-Za-z0-9_.-]+\.(?:py|glsl|js|json|npz|md|toml)\b")
    files = sorted((root / "glsl").glob("*.glsl")) + [root / "app" / "web" / "page" / "ltsd.js"]
    assert len(files) > 20 and files[-1].is_file()
    missing = [(f.name, m) for f in files for m in path.findall(f.read_text()) if not (root / m).exists()]
    assert not missing, missing
