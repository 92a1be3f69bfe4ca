"""`ltsd compare`, `ltsd accuracy`, `ltsd ground-truth`, `ltsd bench --equal-time`, `ltsd export-mitsuba`:
thin CLI layers over ltsd.studies and ltsd.reference (error measurements against the deterministic
references and Monte Carlo, SPEC §6)."""

from __future__ import annotations

import json
import time
from pathlib import Path

from ltsd.cli.options import add_scene_options, scene_from_args
from ltsd.gpu.context import describe
from ltsd.gpu.renderer import default_renderer
from ltsd.image import atomic_write, save_image
from ltsd.reference.deterministic import Orders
from ltsd.reference.mitsuba_export import export_scene
from ltsd.scene import shipped_scenes
from ltsd.studies.mc_comparison import COMPARE_SIZE, compare_scene, compare_shadows, table_meta, write_shadow_comparison
from ltsd.studies.equal_time import equal_time_study, plot_equal_time
from ltsd.studies.reference_accuracy import (
    DEFAULT_MC_DIR, DEFAULT_REF_DIR, DEFAULT_SHADOWED_MC_DIR, DEFAULT_SHADOWED_REF_DIR, MC,
    SHADOWED_SCENES, SIZE, accuracy_markdown, accuracy_table, refinement_error, write_mc_reference,
    write_reference
)
from ltsd.studies.metrics import relative_error_map, save_comparison_png


def cmd_compare_shadows(args) -> int:
    """`ltsd compare SCENE --shadows ratio`: the ratio estimator (raw and denoised, --ratio-spp) and
    the unshadowed LTSD against the converged shadowed MC reference (cached like `ltsd compare`)."""
    scene = _sized_scene(args)
    spp = int(getattr(args, "ratio_spp", None) or 16)
    fig, imgs = compare_shadows(default_renderer(), scene, spp=args.spp, batches=args.batches, ratio_spp=spp,
                                use_cache=not args.no_cache)
    print(f"{Path(scene.source).name}: {scene.width}x{scene.height}, against shadowed MC ({args.spp} spp, {args.batches} batches)")
    print(f"{'':32s} {'rel.RMSE':>9s} {'debiased':>9s} {'mean rel':>9s} {'p99 rel':>9s} {'ref noise':>9s}")
    for k, e in fig["errors"].items():
        label = k if k == "ltsd_unshadowed" else f"{k} ({spp} spp)"
        print(f"{label:32s} {e['rel_rmse']:9.2%} {e['rel_rmse_debiased']:9.2%} {e['mean_rel_error']:9.2%} "
              f"{e['p99_rel_error']:9.2%} {e['reference_noise_rel_rmse']:9.2%}")
    out = Path(args.out or f"compare_{Path(scene.source).stem}_shadows")
    write_shadow_comparison(out, scene, fig, imgs)
    print(f"wrote {out}/compare.png, compare.json and the linear images (.npy)")
    return 0


def _sized_scene(args, default=COMPARE_SIZE):
    scene = scene_from_args(args)
    w = args.width or default[0]
    h = args.height or (default[1] if not args.width else max(1, round(w * scene.height / scene.width)))
    return scene.with_overrides(width=w, height=h)


def cmd_compare(args) -> int:
    if getattr(args, "shadows", "none") == "ratio":  # issue 9: the ratio estimator vs shadowed MC
        return cmd_compare_shadows(args)

    scene = _sized_scene(args)
    r = default_renderer()
    res = compare_scene(r, scene, spp=args.spp, batches=args.batches, use_cache=not args.no_cache, progress=True)
    fig, imgs = res["figures"], res["images"]
    fig.update(table_meta())
    print(f"{Path(scene.source).name}: {scene.width}x{scene.height}, LTSD N={scene.N} (nodes {scene.nodes}, "
          f"T(A) {scene.light_T}, peak lobes {scene.peak}), MC {args.spp} spp "
          f"({args.batches} batches); LTSD table {fig['ltsd_table']}")
    print(f"{'LTSD against':38s} {'rel.RMSE':>9s} {'debiased':>9s} {'mean rel':>9s} {'p99 rel':>9s} {'ref noise':>9s}")
    for key, e in fig["errors"].items():
        print(f"{e['against']:38s} {e['rel_rmse']:9.2%} {e['rel_rmse_debiased']:9.2%} {e['mean_rel_error']:9.2%} "
              f"{e['p99_rel_error']:9.2%} {e['reference_noise_rel_rmse']:9.2%}")
    er = fig["errors"]
    if "phase_fit_and_quadrature" in er:  # issue 10: the part of the error the light transmittance T(A) adds
        fig["T_attributable_rel_rmse"] = {k: er["plus_centroid_transmittance"][k] - er["phase_fit_and_quadrature"][k]
                                          for k in ("rel_rmse", "rel_rmse_debiased")}
        d = fig["T_attributable_rel_rmse"]
        print(f"{'T(A)-attributable (exact-T minus T(A) MC)':38s} {d['rel_rmse']:9.2%} {d['rel_rmse_debiased']:9.2%}")
    out = Path(args.out or f"compare_{Path(scene.source).stem}")
    out.mkdir(parents=True, exist_ok=True)

    main_ref = imgs["plus_centroid_transmittance"]
    panels = [(f"LTSD N={scene.N}", imgs["ltsd"]), (f"MC unshadowed, exact T ({args.spp} spp)", main_ref)]
    if "plus_missing_shadows" in imgs:
        panels.append(("MC shadowed", imgs["plus_missing_shadows"]))
    e = fig["errors"]["plus_centroid_transmittance"]
    save_comparison_png(out / "compare.png", panels, relative_error_map(imgs["ltsd"], main_ref),
                        exposure=scene.exposure, tone=scene.tone,
                        title=f"{Path(scene.source).stem}: rel. RMSE {e['rel_rmse']:.2%}, mean rel. {e['mean_rel_error']:.2%}, "
                              f"p99 {e['p99_rel_error']:.1%} (vs unshadowed exact-T MC)")
    for k, img in imgs.items():
        save_image(img, out / f"{k}.npy")
    atomic_write(out / "compare.json", lambda p: Path(p).write_text(json.dumps(fig, indent=1)))
    print(f"wrote {out}/compare.png, compare.json and the linear images (.npy)")
    return 0


def cmd_ground_truth(args) -> int:
    """`ltsd ground-truth`: render the deterministic references (or, --check, measure their error
    against a run with every order doubled, at the brightest and at random pixels); --shadows:
    the shadowed ones (of SHADOWED_SCENES by default, in their own folders)."""
    from tqdm import tqdm

    shadows = bool(args.shadows)
    refs = args.refs or str(DEFAULT_SHADOWED_REF_DIR if shadows else DEFAULT_REF_DIR)
    mc_dir = args.mc_dir or str(DEFAULT_SHADOWED_MC_DIR if shadows else DEFAULT_MC_DIR)
    names = args.scenes or (list(SHADOWED_SCENES) if shadows else shipped_scenes())
    label = " (shadowed)" if shadows else ""
    if args.mc:
        for name in names:
            t = time.perf_counter()
            write_mc_reference(default_renderer(), name, mc_dir, shadows=shadows)
            print(f"{name:18s} MC{label} {MC['spp']} spp in {MC['batches']} batches: {time.perf_counter() - t:.0f} s "
                  f"-> {Path(mc_dir) / (name + '.npz')}", flush=True)
        return 0
    if args.check:
        doc = {"generated_by": "ltsd ground-truth --check" + (" --shadows" if shadows else "")
               + (" --orders default" if args.orders == "default" else ""),
               "pixels_per_scene": args.pixels, "scenes": {}}
        if args.write and Path(args.write).is_file():  # scene by scene: keep the other scenes' figures
            doc["scenes"] = json.loads(Path(args.write).read_text()).get("scenes", {})
        for name in names:
            t = time.perf_counter()
            e = refinement_error(name, refs, args.pixels, args.workers, shadows=shadows,
                                 base_orders=Orders() if args.orders == "default" else None)
            doc["scenes"][name] = e
            surf = f", surfaces {e['surface']:.5%}" if "surface" in e else ""
            what = "Orders() refined vs Orders()" if args.orders == "default" else "refined vs committed"
            print(f"{name:18s} {what}{label} at {e['pixels']} pixels: air {e['air']:.5%}{surf}, whole "
                  f"image {e['total']:.5%} ({time.perf_counter() - t:.0f} s)", flush=True)
            for g, f in e.get("groups", {}).items():
                print(f"{'':18s}   {g:8s} ({len(f['pixels'])} pixels): air {f['air']:.5%}, surfaces {f['surface']:.5%}, "
                      f"whole image {f['total']:.5%}", flush=True)
            if args.write:
                doc["scenes"] = dict(sorted(doc["scenes"].items()))
                atomic_write(args.write, lambda p: Path(p).write_text(json.dumps(doc, indent=1) + "\n"))
        if args.write:
            print(f"wrote {args.write}")
        return 0
    for name in names:
        bar = tqdm(total=SIZE[0] * SIZE[1], desc=name, unit="px", leave=False)
        seconds = write_reference(name, refs, workers=args.workers, progress=bar.update, shadows=shadows)
        bar.close()
        print(f"{name:18s}{label} {seconds:.0f} s -> {Path(refs) / (name + '.npz')}", flush=True)
    return 0


def cmd_accuracy(args) -> int:
    doc = accuracy_table(default_renderer(), args.scenes or shipped_scenes(), args.refs)
    doc.update(table_meta())
    print()
    print(accuracy_markdown(doc))
    if args.write:
        atomic_write(args.write, lambda p: Path(p).write_text(json.dumps(doc, indent=1) + "\n"))
        print(f"\nwrote {args.write}")
    return 0


def cmd_bench_equal_time(args) -> int:
    scene = _sized_scene(args)
    r = default_renderer()
    Ns = args.Ns if args.Ns != [1, 4, 16, 64] else [4, 8, 16, 32, 64]
    res = equal_time_study(r, scene, Ns=Ns, ref_spp=getattr(args, "ref_spp", None) or 2048,
                           frames=args.frames, mc_spp_max=args.mc_spp_max, progress=True)
    res["renderer"] = describe(r.ctx)["renderer"]
    print(f"{Path(scene.source).stem} {scene.width}x{scene.height}; GL renderer {res['renderer']}; reference "
          f"{res['reference']['spp']} spp (noise {res['reference']['noise_rel_rmse']:.2%})")
    print(f"{'N':>3s} {'LTSD ms':>9s} {'LTSD err':>9s} {'MC spp':>7s} {'MC ms':>8s} {'MC err':>8s} {'ratio':>6s} {'MC s to LTSD err':>17s}")
    for row in res["equal_time"]:
        print(f"{row['N']:3d} {1000 * row['ltsd_seconds']:9.1f} {row['ltsd']['rel_rmse_debiased']:9.2%} {row['mc_spp']:7d} "
              f"{1000 * row['mc_seconds']:8.1f} {row['mc']['rel_rmse_debiased']:8.2%} {row['error_ratio_mc_over_ltsd']:6.2f} "
              f"{row['mc_seconds_to_ltsd_error']:17.3g}")

    stem = Path(args.json).with_suffix("") if args.json and args.json != "bench.json" else Path(f"equal_time_{Path(scene.source).stem}")
    atomic_write(f"{stem}.json", lambda p: Path(p).write_text(json.dumps(res, indent=1)))
    plot_equal_time(res, f"{stem}.png")
    print(f"wrote {stem}.json and {stem}.png")
    return 0


def cmd_export_mitsuba(args) -> int:
    scene = scene_from_args(args)
    out = Path(args.output or f"mitsuba_{Path(scene.source).stem}")
    xml = export_scene(scene, out, spp=args.spp or 256, diffuse_only=True)
    print(f"wrote {xml} (+ light meshes); render with: mitsuba -m scalar_rgb {xml}  (or ltsd.reference.mitsuba_export.render_mitsuba)")
    return 0


def register(sub):
    c = sub.add_parser("compare", help="LTSD against the converged Monte Carlo reference: error figures, "
                                       "error decomposition, side-by-side PNG with an error map")
    add_scene_options(c)
    c.add_argument("--spp", type=int, default=1024, help="reference samples per pixel (default 1024)")
    c.add_argument("--batches", type=int, default=8, help="independent reference batches (standard errors)")
    c.add_argument("--out", help="output folder (default compare_<scene>)")
    c.add_argument("--no-cache", action="store_true", help="re-render the references even if cached")
    c.add_argument("--shadows", default="none", choices=("none", "ratio"),
                   help="ratio: the shadow ratio estimator (ltsd.reference.shadows) against the shadowed MC reference")
    c.add_argument("--ratio-spp", type=int, default=16, help="--shadows ratio: MC samples per pixel of the ratio estimator")
    c.set_defaults(func=cmd_compare)

    refs = str(DEFAULT_REF_DIR)
    a = sub.add_parser("accuracy", help="the README accuracy table: LTSD at N = 4, 8, 16, 32 against the deterministic "
                                        "references on every shipped scene, with the error split")
    a.add_argument("scenes", nargs="*", help="scene names (default: every shipped scene)")
    a.add_argument("--refs", default=refs, help=f"folder of the references (default {refs})")
    a.add_argument("--write", help="write the figures as JSON here (docs/accuracy.json is what the tests pin)")
    a.set_defaults(func=cmd_accuracy)

    gt = sub.add_parser("ground-truth", help="render the deterministic whole-image references (96x54) of the shipped "
                                             "scenes, or --check their accuracy")
    gt.add_argument("scenes", nargs="*", help="scene names (default: every shipped scene; with --shadows the scenes "
                                              "with a shadowed reference, ltsd.studies.reference_accuracy.SHADOWED_SCENES)")
    gt.add_argument("--shadows", action="store_true", help="the shadowed references (every light direction weighted by "
                                                          f"its visibility; in {DEFAULT_SHADOWED_REF_DIR}, their MC "
                                                          f"images in {DEFAULT_SHADOWED_MC_DIR})")
    gt.add_argument("--refs", help=f"folder of the references (default {refs}, with --shadows {DEFAULT_SHADOWED_REF_DIR})")
    gt.add_argument("--workers", type=int, help="processes rendering pixels (default: one per core)")
    gt.add_argument("--check", action="store_true", help="measure the committed references against a run with every "
                                                        "quadrature order doubled, at --pixels pixels per scene")
    gt.add_argument("--pixels", type=int, default=64, help="--check: pixels per scene (default 64)")
    gt.add_argument("--write", help="--check: write the figures as JSON here (scene by scene, keeping the other "
                                    "scenes' figures of an existing file)")
    gt.add_argument("--orders", choices=("committed", "default"), default="committed",
                    help="--check: refine the orders the reference was rendered at (committed), or the unshadowed "
                         "Orders() rendered afresh at the same pixels (default: what a shadowed reference at "
                         "those orders would miss)")
    gt.add_argument("--mc", action="store_true", help="instead: render the converged MC images the references are "
                                                     "z-tested against (tests/reference/test_deterministic.py)")
    gt.add_argument("--mc-dir", help=f"--mc: their folder (default {DEFAULT_MC_DIR}, with --shadows {DEFAULT_SHADOWED_MC_DIR})")
    gt.set_defaults(func=cmd_ground_truth)

    b = sub.choices.get("bench")  # `ltsd bench --equal-time` (defined in ltsd.cli.render) takes one more option
    if b is not None:
        b.add_argument("--ref-spp", type=int, help="--equal-time: samples per pixel of the converged reference (default 2048)")
        b.add_argument("--mc-spp-max", type=int, default=256, help="--equal-time: longest MC run of the error-time curve (spp)")

    e = sub.add_parser("export-mitsuba", help="write the scene as a Mitsuba 3 XML scene (single scattering)")
    add_scene_options(e)
    e.add_argument("-o", "--output", help="output folder (default mitsuba_<scene>)")
    e.add_argument("--spp", type=int, help="sample count written into the XML (default 256)")
    e.set_defaults(func=cmd_export_mitsuba)
