"""`ltsd render` and `ltsd bench`: thin layers over the Python API (ltsd.render, Renderer)."""

from __future__ import annotations

import json
import time
from pathlib import Path

from ltsd.cli.options import add_scene_options, scene_from_args
from ltsd.cli.reference import cmd_bench_equal_time
from ltsd.errors import UserError
from ltsd.gpu.context import describe
from ltsd.gpu.renderer import default_renderer
from ltsd.image import atomic_write, save_image
from ltsd.maths.tables import load_ltsd
from ltsd.reference.shadows import render_shadowed
from ltsd.scene import shipped_scenes
from ltsd.studies.performance import (
    against, airlight_scale_study, cost_model, node_rule_study, objects_scene, pass_ms, shadow_cost_study
)
import ltsd
from ltsd import render_with_method


def check_output_path(p) -> None:
    """UserError unless image `p` can be written: not a directory, its folder writable (or
    creatable), and .exr only with the OpenEXR package. Checked before rendering."""
    import os

    path = Path(p)
    if path.is_dir():
        raise UserError(f"{p}: is a directory; give an image file name")
    parent = path.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise UserError(f"{p}: cannot write there ({parent} is not a writable folder)")
    if path.suffix.lower() == ".exr":
        try:
            import OpenEXR  # noqa: F401
        except ImportError:
            raise UserError(f"{p}: writing .exr needs the OpenEXR package: pip install 'ltsd[exr]' (or write .npy)") from None


def cmd_render(args) -> int:
    scene = scene_from_args(args)
    outs = [p for p in (args.output, args.exr) if p]
    if not outs:
        outs = ["render.png"]
    for p in outs:
        if Path(p).suffix.lower() not in (".png", ".exr", ".npy"):
            raise UserError(f"{p}: output must end in .png (tone-mapped), .exr or .npy (linear)")
        check_output_path(p)  # issue 8: fail before rendering, not after
    if args.method == "ltsd":  # issue 8: a missing or broken table fails here, before any GL work

        load_ltsd(scene.form)
    t = time.perf_counter()
    shadows = getattr(args, "shadows", None) or (scene.shadows if args.method == "ltsd" else "none")
    if shadows in ("ratio", "analytic") and args.method != "ltsd":
        raise UserError(f"--shadows {shadows} works with --method ltsd; for shadowed Monte Carlo use --method mc --shadows rays")
    if shadows == "rays" and args.method != "mc":
        raise UserError("--shadows rays works with --method mc; for LTSD use --shadows analytic (or ratio)")
    scene = scene.with_overrides(shadows=shadows) if shadows in ("none", "analytic", "ratio") else scene
    if shadows == "ratio":  # issue 9: LTSD x (MC shadowed / MC unshadowed), see ltsd.reference.shadows

        default_renderer().check_size(scene, scene.width, scene.height)
        img = render_shadowed(default_renderer(), scene, spp=args.spp or 16, denoise=not args.no_denoise)
    else:
        img = render_with_method(scene, args.method, args.spp, **({"shadows": True} if shadows == "rays" else {}))
    dt = time.perf_counter() - t
    for p in outs:
        try:
            save_image(img, p, exposure=scene.exposure, curve=scene.tone)
        except RuntimeError as exc:
            raise UserError(str(exc)) from None
        except OSError as exc:  # disk full, permissions, ...: atomic_write has left nothing behind
            raise UserError(f"{p}: cannot write ({exc.strerror or exc})") from None
        print(f"wrote {p} ({scene.width}x{scene.height}, {args.method}, N={scene.N}, g={scene.g:g}, {dt:.2f} s)")
    return 0


def checkout_of_package(rev: str) -> Path:
    """The git checkout to take `rev` from: the one this `ltsd` runs from (an editable install),
    else the one around the current directory; a UserError if there is none or `rev` is not in
    it (issue 22: an unknown revision was a CalledProcessError)."""
    import subprocess

    def toplevel(d: Path):
        r = subprocess.run(["git", "-C", str(d), "rev-parse", "--show-toplevel"], capture_output=True, text=True)
        return Path(r.stdout.strip()) if r.returncode == 0 else None

    here = Path(ltsd.__file__).resolve().parent.parent  # app/ -> the checkout, for an editable install
    repo = (here if (here / ".git").exists() else None) or toplevel(Path.cwd())
    if repo is None:
        raise UserError(f"--against {rev}: neither this ltsd ({here}) nor the current directory is in a git "
                        "checkout; run it in the checkout")
    ok = subprocess.run(["git", "-C", str(repo), "rev-parse", "--verify", "--quiet", f"{rev}^{{commit}}"],
                        capture_output=True).returncode == 0
    if not ok:
        raise UserError(f"--against {rev}: no such revision in {repo} (a commit, tag or branch, e.g. HEAD~3)")
    return repo


def cmd_bench(args) -> int:
    if getattr(args, "equal_time", None):
        return cmd_bench_equal_time(args)

    w, h = args.width or 640, args.height or 360
    if args.airlight_study:
        names = args.scenes or shipped_scenes()
        print(f"render.airlight_scale 2 and 4 vs 1: {w}x{h}, N = {args.Ns[0]}, each scene's own accuracy switches")
        results = {"width": w, "height": h, "N": args.Ns[0],
                   "scenes": airlight_scale_study(default_renderer(), names, w, h, args.Ns[0], args.frames)}
    elif args.node_rules:
        names = args.scenes or shipped_scenes()
        Ns = (min(args.Ns), max(args.Ns)) if len(args.Ns) > 1 else (8, 32)
        print(f"node rules, air-light pass: {w}x{h}, cost per node = slope of the frame time between N = {Ns[0]} and {Ns[1]}")
        results = {"width": w, "height": h, "N": list(Ns),
                   "scenes": node_rule_study(default_renderer(), names, w, h, Ns, frames=args.frames)}
    elif args.shadow_study:
        Ns = (min(args.Ns), max(args.Ns)) if len(args.Ns) > 1 else (8, 16)
        names = args.scenes or ["shafts", "default"]
        print(f"analytic shadows against none, interleaved: {w}x{h}, frame at N = {Ns[1]}, cost per node x light x "
              f"candidate from the slope between N = {Ns[0]} and {Ns[1]}")
        results = {"width": w, "height": h, "N": list(Ns), "scenes": shadow_cost_study(default_renderer(), names, w, h, Ns, args.frames),
                   "objects": shadow_cost_study(default_renderer(), [objects_scene(k, w, h) for k in (1, 4, 16, 32)],
                                                w, h, Ns, args.frames)}
    elif args.against:
        scenes = args.scenes or [args.scene or "default"]
        repo = checkout_of_package(args.against)  # a bad revision fails here, before any timing
        print(f"interleaved: this checkout vs {args.against}; {w}x{h}, {args.frames} frames x {args.rounds} rounds, "
              f"each scene's own accuracy switches, shadows {args.shadows or 'as each scene sets'}")
        results = against(args.against, scenes, w, h, args.Ns, args.frames, args.rounds, repo, shadows=args.shadows)
    else:
        scene = scene_from_args(args).with_overrides(width=w, height=h)
        if args.shadows:
            scene = scene.with_overrides(shadows=args.shadows)
        r = default_renderer()
        results = {"renderer": describe(r.ctx)["renderer"], "width": w, "height": h, "scene": scene.source,
                   "frames": args.frames, "N": {}}
        print(f"GL renderer: {results['renderer']}; {w}x{h}, {len(scene.lights)} lights, {args.frames} frames after 1 warm-up")
        for N in args.Ns:
            med = pass_ms(r, scene.with_overrides(N=N), args.frames)
            results["N"][str(N)] = {"median_ms": med}
            print(f"N = {N:3d}: median {med:9.1f} ms/frame")
        if not args.no_cost:
            c = results["cost"] = cost_model(r, scene, Ns=args.Ns, frames=args.frames)
            u = c["kernel_unit_ns"]
            print(f"calibration kernel (SPEC §9): 1 unit = {u:.2f} ns")
            print(f"one in-scatter evaluation (slope in N): {c['in_scatter']['ns']:7.1f} ns = {c['in_scatter']['units']:5.1f} units"
                  f"  (fit R^2 {c['in_scatter']['fit_vs_N']['r2']:.4f})")
            print(f"surface pixel x light:                  {c['surface']['ns_per_pixel_light']:7.1f} ns = {c['surface']['units']:5.1f} units")
            print(f"ray cast + medium interval per pixel:   {c['ray_cast']['ns_per_pixel']:7.1f} ns = {c['ray_cast']['units']:5.1f} units")
            fl = c["lights_scaling"]["fit"]
            print(f"frame vs lights (N = {c['N']}): {fl['intercept_ms']:.1f} ms + {fl['slope_ms']:.1f} ms per light (R^2 {fl['r2']:.4f}); "
                  + ", ".join(f"{k}: {v:.0f} ms" for k, v in c["lights_scaling"]["frame_ms_by_lights"].items()))
    if args.json:
        atomic_write(args.json, lambda p: Path(p).write_text(json.dumps(results, indent=1)))
        print(f"wrote {args.json}")
    return 0


def register(sub):
    p = sub.add_parser("render", help="render a scene to PNG (tone-mapped) and/or EXR/.npy (linear)")
    add_scene_options(p)
    p.add_argument("-o", "--output", help="output image (.png, .exr or .npy; default render.png)")
    p.add_argument("--exr", help="also write linear radiance to this .exr (or .npy)")
    p.add_argument("--method", default="ltsd", choices=("ltsd", "mc"), help="LTSD (default) or the Monte Carlo reference")
    p.add_argument("--spp", type=int, help="samples per pixel for --method mc (and for --shadows ratio, default 16)")
    p.add_argument("--shadows", choices=("none", "analytic", "ratio", "rays"),
                   help="shadows (default: the scene's render.shadows): analytic (the visible part of each light, in "
                        "the LTSD pass), ratio (LTSD x MC shadowed/unshadowed ratio) or rays (--method mc with shadow rays)")
    p.add_argument("--no-denoise", action="store_true", help="--shadows ratio: no joint-bilateral filtering of the ratio")
    p.set_defaults(func=cmd_render)

    b = sub.add_parser("bench", help="median frame time of the LTSD pass for several N")
    add_scene_options(b)
    b.add_argument("--Ns", type=int, nargs="+", default=[1, 4, 16, 64])
    b.add_argument("--frames", type=int, default=3)
    b.add_argument("--json", default="bench.json", help="write the figures here (default bench.json)")
    b.add_argument("--no-cost", action="store_true", help="frame times only: skip the SPEC §9 cost model")
    b.add_argument("--against", metavar="REV", help="time this checkout and git revision REV interleaved in one run (speed-up ratios)")
    b.add_argument("--scenes", nargs="+", help="--against / --airlight-study / --node-rules: the scenes "
                                                "(default: SCENE / all shipped)")
    b.add_argument("--airlight-study", action="store_true",
                   help="error and speed-up of render.airlight_scale 2 and 4 on every shipped scene (N = first of --Ns)")
    b.add_argument("--node-rules", action="store_true",
                   help="cost per node of the gauss rule against the equiangular one (air-light pass, every shipped scene)")
    b.add_argument("--shadows", choices=("none", "analytic"), help="the frame with analytic shadows, or without (default: the scene's)")
    b.add_argument("--shadow-study", action="store_true",
                   help="analytic shadows against none (interleaved) on --scenes (default shafts, default), the cost per "
                        "node x light x candidate occluder, and how it grows with 1, 4, 16, 32 boxes")
    b.add_argument("--rounds", type=int, default=3, help="--against: alternations per case (median over them)")
    b.add_argument("--equal-time", action="store_true", help="equal-time study against Monte Carlo (see ltsd compare)")
    b.set_defaults(func=cmd_bench)
