"""The gauss rule's cut at the far end of the candidates' spans (shadow_spans; airlight.glsl,
GAUSS_CUTS): does it beat the uncut rule everywhere? (issue 23; the guide: a new rule must win
on every scene and N)

Two renders per scene and N, with analytic shadows: GAUSS_CUTS = 1 (what the renderer uses) and
GAUSS_CUTS = 0 (the pieces of issue 21 only), the air-light's rel. RMSE of each against
  - the shipped scenes with a shadowed reference: the whole 96 x 54 reference
    (docs/accuracy_refs/deterministic_shadowed/);
  - the stress scenes of scenes/shadow_stress/ (rays past a gap between occluders, an occluder
    touching its light, a triangle and an octagon light, rays skimming a light, a camera inside
    a shadow): the shadowed deterministic reference at 96 pixels of the 96 x 54 image, the 48
    where the two renders differ most at N = 16 and 48 at random (seed 0), written once to
    docs/accuracy_refs/shadow_stress/<scene>.npz (SHADOW_ORDERS; --check adds 8 of the
    pixels at the orders doubled, to show the reference's own error).
Beside it, each rule's node error: its rel. RMSE against its own render at N = 96 (N_SETTLED),
the part of the error that the node rule controls. The converged LTSD has errors of its own (the
fits, T(A)), which a rule's node error can cancel in part: judge a rule by its node error, and
read the error against the reference for what a user gets.

    python -m ltsd.studies.shadow_cuts [SCENE ...] [--check]
"""

from __future__ import annotations

import argparse
import hashlib

import numpy as np

from ltsd.gpu.renderer import Renderer
from ltsd.reference.deterministic import SHADOW_ORDERS, load_reference, reference_pixels
from ltsd.scene import load_scene
from ltsd.scene.model import scenes_dir
from ltsd.studies.reference_accuracy import (DEFAULT_SHADOWED_REF_DIR, SHADOWED_SCENES, SIZE, reference_path,
                                             reference_scene, rel_rmse)

CUT_NS = (8, 16, 32)
N_SETTLED = 96  # llvmpipe keeps its loop budget to N = 96 with analytic shadows on every scene here (docs/accuracy.md)
STRESS_DIR = scenes_dir() / "shadow_stress"
STRESS_REF_DIR = DEFAULT_SHADOWED_REF_DIR.parent / "shadow_stress"
PIXELS_WORST, PIXELS_RANDOM, PIXELS_CHECK = 48, 48, 8


class UncutRenderer(Renderer):
    """The renderer with the gauss rule's shadow cut compiled out (GAUSS_CUTS = 0)."""

    def ltsd_defines(self, scene, *args, **kwargs) -> dict:
        return {**super().ltsd_defines(scene, *args, **kwargs), "GAUSS_CUTS": 0}


def stress_scenes() -> list[str]:
    return sorted(p.stem for p in STRESS_DIR.glob("*.toml"))


def stress_scene(name: str):
    """The stress scene at the references' size, its air-light alone (what the reference computes)."""
    return load_scene(STRESS_DIR / f"{name}.toml").with_overrides(width=SIZE[0], height=SIZE[1], mode="airlight")


def airlights(renderers, scene, N: int) -> list[np.ndarray]:
    return [r.render(scene.with_overrides(N=N, mode="airlight", shadows="analytic")).astype(np.float64) for r in renderers]


def stress_reference(name: str, renderers, check: bool = False) -> dict:
    """The stress scene's reference pixels (computed and saved unless saved for this scene file)."""
    path = STRESS_REF_DIR / f"{name}.npz"
    digest = hashlib.sha256((STRESS_DIR / f"{name}.toml").read_bytes()).hexdigest()
    if path.is_file():
        saved = dict(np.load(path))
        if str(saved["scene_sha256"]) == digest and (not check or "check_air" in saved):
            return saved
    scene = stress_scene(name)
    cut, uncut = airlights(renderers, scene, 16)
    diff = np.abs(cut - uncut).sum(2).ravel()
    worst = np.argsort(-diff)[:PIXELS_WORST]
    rest = np.setdiff1d(np.arange(diff.size), worst)
    pick = np.concatenate([worst, np.random.default_rng(0).choice(rest, PIXELS_RANDOM, replace=False)])
    pixels = np.stack([pick % scene.width, pick // scene.width], 1)
    out = {"scene_sha256": np.array(digest), "pixels": pixels,
           "air": reference_pixels(scene, pixels, SHADOW_ORDERS, shadows=True)["air"]}
    if check:
        out["check_air"] = reference_pixels(scene, pixels[:PIXELS_CHECK], SHADOW_ORDERS.refined(), shadows=True)["air"]
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, **out)
    return out


def compare(name: str, renderers, check: bool = False) -> dict:
    """The air-light's rel. RMSE with the cut and without, {N: (cut, uncut)}, against the
    reference ("N") and against each rule's own N_SETTLED render ("node"), and what the
    reference was."""
    if name in SHADOWED_SCENES:
        scene = reference_scene(name, shadows="analytic")
        ref = load_reference(reference_path(DEFAULT_SHADOWED_REF_DIR, name), scene, shadows=True)["air"]
        pick, kind = (slice(None), slice(None)), "whole image"
    else:
        scene = stress_scene(name)
        saved = stress_reference(name, renderers, check)
        px, py = saved["pixels"].T
        ref, pick, kind = saved["air"], (py, px), f"{len(px)} pixels"
        if check:
            kind += f", reference's own error {rel_rmse(saved['air'][:PIXELS_CHECK], saved['check_air']):.1e}"
    converged = airlights(renderers, scene, N_SETTLED)
    kind += f", N = {N_SETTLED}: {rel_rmse(converged[0][pick], ref):.3%}"
    out = {"scene": name, "reference": kind, "N": {}, "node": {}}
    for N in CUT_NS:
        imgs = airlights(renderers, scene, N)
        out["N"][N] = tuple(rel_rmse(img[pick], ref) for img in imgs)
        out["node"][N] = tuple(rel_rmse(img[pick], c[pick]) for img, c in zip(imgs, converged))
    return out


def markdown(rows) -> str:
    lines = [f"| scene | reference (its own error; LTSD's at N = {N_SETTLED}) | error | " + " | ".join(f"N = {N}: cut / uncut" for N in CUT_NS) + " |",
             "|---|---|---|" + "---|" * len(CUT_NS)]
    for r in rows:
        for key, what in (("N", "vs reference"), ("node", "node error")):
            cells = [f"{c:.3%} / {u:.3%}" + (" **(loss)**" if c > u * (1 + 1e-4) else "") for c, u in r[key].values()]
            lines.append(f"| {r['scene']} | {r['reference']} | {what} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ltsd.studies.shadow_cuts", description=__doc__.split("\n")[0])
    ap.add_argument("scenes", nargs="*", help="default: the shadowed shipped scenes and scenes/shadow_stress/")
    ap.add_argument("--check", action="store_true", help="also the stress references at the orders doubled (8 pixels)")
    args = ap.parse_args(argv)
    known = [*SHADOWED_SCENES, *stress_scenes()]
    unknown = [n for n in args.scenes if n not in known]
    if unknown:
        ap.error(f"{', '.join(unknown)}: not a scene of this study; the scenes are {', '.join(known)}")
    cut = Renderer()
    renderers = (cut, UncutRenderer(cut.ctx))
    names = args.scenes or known
    rows = []
    for name in names:
        rows.append(compare(name, renderers, args.check))
        print("\n".join(markdown(rows[-1:]).splitlines()[-2:]), flush=True)
    print(markdown(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
