"""The package's shape. Every import of an ltsd module, at module level or inside a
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
from paths import REPO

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
    render must still be its own (the same image as before), and so must the first render of a
    renderer made before that context: its program, tables and target are made then, and were
    once made in the other context (a finite, wrong image)."""
    import moderngl

    from ltsd.gpu.renderer import Renderer, default_renderer
    from ltsd.scene import load_scene

    r = default_renderer()
    scene = load_scene("default").with_overrides(width=32, height=18, N=4)
    before = r.render(scene)
    unused = Renderer()  # a context of its own, current now; nothing made in it yet
    other = moderngl.create_standalone_context(backend="egl", require=430)
    try:
        after = r.render(scene)
        first = unused.render(scene)
    finally:
        other.release()
        unused.ctx.release()
        r.make_current()
    assert np.array_equal(before, after)
    assert np.array_equal(before, first)


def test_every_path_a_glsl_header_names_exists():
    """The GLSL files and the page's ltsd.js name their numpy twins and neighbours by repository
    path (app/maths/polygon.py, tests/..., docs/...): each must exist in this checkout."""
    root = REPO
    path = re.compile(r"[A-Za-z0-9_./-]+/[A-Za-z0-9_.-]+\.(?:py|glsl|js|json|npz|md|toml)\b")
    files = sorted((root / "glsl").glob("*.glsl")) + sorted((root / "glsl").glob("*.frag")) + [root / "app" / "web" / "page" / "ltsd.js"]
    assert len(files) > 20 and files[-1].is_file()
    missing = [(f.name, m) for f in files for m in path.findall(f.read_text()) if not (root / m).exists()]
    assert not missing, missing


# GLSL files whose numpy twin is not maths/<same name>.py: where it lives instead, or why there is none
TWIN_ELSEWHERE = {
    "scene.glsl": "app/maths/raycast.py",     # the ray cast against the scene's primitives
    "medium.glsl": "app/maths/raycast.py",    # the medium interval and transmittances along a ray
    "tonemap.glsl": "app/image.py",           # the tone curves beside the PNG writer
    "mc_light.glsl": None,                    # the MC's samplers: checked against Mitsuba 3 and the
    "mc_phase.glsl": None,                    #   deterministic references, and each sampler against its
    "mc_rng.glsl": None,                      #   own pdf (tests/reference/test_mc_samplers.py)
    "ltsd_main.frag": "app/maths/airlight.py",  # the whole pixel (airlight.pixel)
    "mc_main.frag": None, "viewer_blit.frag": "app/image.py", "fullscreen.vert": None,
}
# maths modules that twin no GLSL file of their own name
NOT_A_TWIN = {"tables": "the table files behind one cache (the GLSL samples their textures)",
              "raycast": "the twin of scene.glsl and medium.glsl (TWIN_ELSEWHERE)"}


def test_every_maths_twin_has_its_glsl_file_and_the_reverse():
    """SPEC §7: maths/X.py is the twin of glsl/X.glsl (or X.frag), name for name; a GLSL file
    without maths/<name>.py says in TWIN_ELSEWHERE where its twin is (and its header names it)."""
    root = REPO
    glsl = {p.name: p for p in (root / "glsl").iterdir() if p.suffix in (".glsl", ".frag", ".vert")}
    stems = {Path(n).stem for n in glsl}
    maths = {p.stem for p in (root / "app" / "maths").glob("*.py") if p.stem != "__init__"}
    assert not {m for m in maths - stems if m not in NOT_A_TWIN}, "maths modules without a GLSL file"
    unpaired = {n for n, p in glsl.items() if p.stem not in maths and n not in TWIN_ELSEWHERE}
    assert not unpaired, f"GLSL files with no maths twin and no entry in TWIN_ELSEWHERE: {sorted(unpaired)}"
    for n, twin in TWIN_ELSEWHERE.items():
        assert n in glsl, f"TWIN_ELSEWHERE names {n}, which does not exist"
        if twin is not None and n.endswith(".glsl"):
            assert (root / twin).is_file() and (twin in glsl[n].read_text() or Path(twin).name in glsl[n].read_text()), (n, twin)
    for m in maths & stems:  # the twin's header names its GLSL file, the GLSL file's header its twin
        src = next(p for n, p in glsl.items() if Path(n).stem == m)
        assert f"{m}." in (root / "app" / "maths" / f"{m}.py").read_text().split('"""')[1], m
        assert f"app/maths/{m}.py" in src.read_text(), f"{src.name}'s header does not name app/maths/{m}.py"


# the same name at module level in two modules, each its own fact (not one fact written twice)
OWN_PER_MODULE = {"GENERATOR", "GENERATOR_VERSION"}  # each fitter's name and version in its table's metadata


def test_no_module_defines_a_constant_another_module_defines():
    """One owner per fact (issue 22): an UPPER_CASE module-level name is assigned in one module
    only (the others import it)."""
    owners: dict[str, set[str]] = {}
    for m, p in modules().items():
        for node in ast.parse(p.read_text(encoding="utf-8")).body:
            targets = node.targets if isinstance(node, ast.Assign) else [node.target] if isinstance(node, ast.AnnAssign) else []
            for t in targets:
                for x in ast.walk(t):
                    if isinstance(x, ast.Name) and x.id.lstrip("_").isupper() and len(x.id.lstrip("_")) > 1:
                        owners.setdefault(x.id, set()).add(m)
    twice = {k: sorted(v) for k, v in owners.items() if len(v) > 1 and k not in OWN_PER_MODULE}
    assert not twice, twice


def test_tests_mirror_the_package():
    """SPEC §7: a test file lives in the folder of the subpackage it tests (tests/maths/ for
    ltsd.maths, ...); only package-wide checks and shared helpers sit at the top of tests/."""
    tests = REPO / "tests"
    folders = {p.name for p in tests.iterdir() if p.is_dir() and p.name not in ("bad_scenes", "golden", "__pycache__")}
    subpackages = {p.parent.name for p in PKG.glob("*/__init__.py")}
    assert folders <= subpackages, f"test folders that name no subpackage: {sorted(folders - subpackages)}"
    assert {p.name for p in tests.glob("test_*.py")} == {"test_architecture.py"}
    for folder in folders:
        assert any((tests / folder).glob("test_*.py")), folder
