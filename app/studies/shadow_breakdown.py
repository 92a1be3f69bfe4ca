"""Where the shadowed pass's time goes: the analytic-shadow pass with its parts taken out one by one.

    python -m ltsd.studies.shadow_breakdown [--scenes shafts default] [--mode airlight] [--rounds 7]

Each stage is glsl/ with the edits of every stage before it and its own (STAGES: exact text
replacements in a copy of the sources; the images are wrong, only the times count), built by a
Renderer of its own and timed against the others interleaved, round by round (320x180, N = 16 by
default). The last line is the unshadowed pass. A part's cost is the difference between the
stage before its removal and the stage after. On llvmpipe no block is skipped
(ltsd.studies.branch_costs), so removing code is the only way to see what it costs.
docs/performance.md has a run.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
from importlib import resources
from pathlib import Path

import numpy as np

from ltsd.gpu.renderer import Renderer
from ltsd.gpu.shaders import glsl_sources
from ltsd.scene import MODES, SceneError, load_scene
from ltsd.studies.bench_worker import calibration_ns
from ltsd.studies.performance import pass_ms

# (what the stage takes out, [(file, text, replacement)]), cumulative
STAGES = [
    ("nothing: the analytic-shadow pass", []),
    ("the boundary walk (visible_boundary)", [
        ("visibility.glsl", "    PieceSums acc = PieceSums(0.0, 0.0, 0.0, 0.0, 0.0, 0.0);\n",
         "    PieceSums acc = PieceSums(0.0, 0.0, 0.0, 0.0, 0.0, 0.0);\n    if (count >= 0) return acc;\n")]),
    ("storing the occluders' edges (store_occluder)", [
        ("visibility.glsl", "    occ_ne[s] = o.any ? o.ne : 0;\n", "    occ_ne[s] = 0;\n    return;\n")]),
    ("building and classifying the cones (scene_occluders)", [
        ("shadows.glsl", "    return scene_occluders(l, x, F, near, n_near, P, n, sgn);",
         "    return n_near > SHADOW_CANDIDATES ? 1 : 0;")]),
    ("the nodes' loop of their own (every node in the unshadowed loop)", [
        ("airlight.glsl", "            if (skip > 0) {", "            if (false) {"),
        ("airlight.glsl", "            skip = max(s_last - s_first + 1, 0);",
         "            skip = 0;\n            sum.x += 1e-30 * float(s_first + s_last);")]),
    ("the pre-pass over the nodes (s_first, s_last)", [
        ("airlight.glsl", "            sum.x += 1e-30 * float(s_first + s_last);\n", "")]),
]
# (in --mode full also the surface term's candidates and cones: the per-node stages are the air-light's)
UNSHADOWED = "the rest: candidates, spans, the gauss cut (render.shadows = \"none\")"


def stage_sources(root: Path) -> list[Path]:
    """One directory per stage under root: a copy of glsl/ with the stage's edits and all before."""
    src = Path(str(resources.files("ltsd.glsl")))
    dirs = []
    for i, (_, edits) in enumerate(STAGES):
        d = root / f"stage{i}"
        shutil.copytree(dirs[-1] if dirs else src, d)
        for name, old, new in edits:
            path = d / name
            text = path.read_text(encoding="utf-8")
            if text.count(old) != 1:
                raise SystemExit(f"shadow_breakdown: stage {i} expects this text once in glsl/{name}; "
                                 f"update STAGES to the sources:\n{old}")
            path.write_text(text.replace(old, new), encoding="utf-8")
        dirs.append(d)
    return dirs


def breakdown(shadowed, rounds: int) -> list[float]:
    """Median ms of each stage's pass for the scene `shadowed` (render.shadows = "analytic") and of
    its unshadowed pass, interleaved over `rounds`."""
    plain = shadowed.with_overrides(shadows="none")
    with tempfile.TemporaryDirectory() as tmp:
        dirs = stage_sources(Path(tmp))
        runs = []
        for d in dirs:
            r = Renderer()
            with glsl_sources(d):
                r.ltsd_program(shadowed)  # built here, from the stage's sources
            runs.append((r, shadowed))
        runs.append((Renderer(), plain))
        ms = [[] for _ in runs]
        for _ in range(rounds):
            for i, (r, s) in enumerate(runs):
                ms[i].append(pass_ms(r, s, 1))
    return [float(np.median(m)) for m in ms]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ltsd.studies.shadow_breakdown", description=__doc__.split("\n")[0])
    ap.add_argument("--scenes", nargs="+", default=["shafts", "default"])
    ap.add_argument("--mode", default="airlight", choices=MODES)
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--height", type=int, default=180)
    ap.add_argument("--N", type=int, default=16)
    a = ap.parse_args(argv)
    if a.rounds < 1:
        ap.error(f"--rounds {a.rounds}: at least 1")
    try:  # every scene checked before the first one is timed
        scenes = [load_scene(name).with_overrides(width=a.width, height=a.height, N=a.N, shadows="analytic",
                                                  mode=a.mode) for name in a.scenes]
    except SceneError as exc:
        ap.error(str(exc))
    unit = calibration_ns(Renderer().ctx)  # SPEC §9's kernel unit, in ns

    def units(ms):  # kernel units per pixel
        return ms * 1e6 / (a.width * a.height * unit)

    for name, scene in zip(a.scenes, scenes):
        ms = breakdown(scene, a.rounds)
        full = ms[0]
        print(f"{name} ({a.mode} pass, {a.width}x{a.height}, N = {a.N}, median of {a.rounds} interleaved rounds): "
              f"{full:.0f} ms = {units(full):.0f} units per pixel shadowed, {ms[-1]:.0f} ms = {units(ms[-1]):.0f} "
              f"unshadowed ({full / ms[-1]:.2f}x)")
        labels = [label for label, _ in STAGES[1:]] + [UNSHADOWED]
        for label, before, after in zip(labels, ms, ms[1:]):
            print(f"  {label:72s} {before - after:7.0f} ms {units(before - after):7.0f} units  "
                  f"{100 * (before - after) / full:5.1f} %")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
