"""`ltsd compare`, `ltsd accuracy`, `ltsd bench --equal-time`, `ltsd export-mitsuba`: the error
measurements against the Monte Carlo reference (SPEC §6, issue 6).

Error figures (on luminance Y = 0.2126 R + 0.7152 G + 0.0722 B of the linear images):
- rel. RMSE = sqrt(mean((Y - Y_ref)^2)) / mean(Y_ref); "debiased" subtracts the reference's
  own noise (mean of its squared standard errors, from independent batches) inside the root;
- per-pixel relative error e = |Y - Y_ref| / (Y_ref + 0.01 mean(Y_ref)) (the floor keeps black
  pixels from dominating); reported: its mean and its 99th percentile.
Converged references are cached on disk (LTSD_CACHE or ~/.cache/ltsd/references), keyed by a
hash of the scene's content, the size, the estimator settings, spp, seed and the MC shader source.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from pathlib import Path

import numpy as np

from ltsd.cli.main import UserError

LUMA = np.array([0.2126, 0.7152, 0.0722])
COMPARE_SIZE = (160, 90)
REF_SEED = 1_000  # references use seeds far from the ones the baselines use
DECOMPOSITION = [
    ("phase_fit_and_quadrature", "unshadowed MC with centroid T(A)", dict(shadows=False, centroid_transmittance=True)),
    ("plus_centroid_transmittance", "unshadowed MC, exact transmittance", dict(shadows=False, centroid_transmittance=False)),
    ("plus_missing_shadows", "shadowed MC, exact transmittance", dict(shadows=True, centroid_transmittance=False)),
]


# --------------------------------------------------------------------------- references

def cache_dir() -> Path:
    return Path(os.environ.get("LTSD_CACHE") or Path.home() / ".cache" / "ltsd" / "references")


def shader_digest() -> str:
    from ltsd.gpu.shaders import compose, read_glsl

    return hashlib.sha256(compose(read_glsl("mc_main.frag"), main_name="mc_main.frag").text.encode()).hexdigest()[:16]


LTSD_ONLY_KEYS = ("nodes", "light_T", "peak")  # render.* accuracy switches of the LTSD pass (issue 10)


def mc_raw(scene) -> dict:
    """The scene's TOML data without the LTSD-only accuracy switches, which the Monte Carlo
    reference ignores: `ltsd compare --light-T ...` reuses the cached reference (and the keys
    of scenes without those switches are unchanged)."""
    r = scene.raw.get("render")
    if not isinstance(r, dict) or not any(k in r for k in LTSD_ONLY_KEYS):
        return scene.raw
    return {**scene.raw, "render": {k: v for k, v in r.items() if k not in LTSD_ONLY_KEYS}}


def reference_key(scene, settings, spp: int, batches: int, seed: int) -> str:
    doc = {"scene": mc_raw(scene), "width": scene.width, "height": scene.height, "mode": scene.mode,
           "settings": settings.key(), "spp": spp, "batches": batches, "seed": seed, "shader": shader_digest()}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()[:24]


def converged_reference(renderer, scene, settings, spp: int = 1024, batches: int = 8, seed: int = REF_SEED,
                        use_cache: bool = True, progress: bool = False):
    """(mean image, per-pixel luminance standard error, info) of the MC estimate, from the cache
    when an identical one was rendered before."""
    from ltsd.reference.mc import render_mc_batches

    key = reference_key(scene, settings, spp, batches, seed)
    path = cache_dir() / f"{key}.npz"
    if use_cache and path.is_file():
        with np.load(path) as z:
            return z["mean"], z["se_y"], {"cached": True, "path": str(path), "seconds": float(z["seconds"])}
    t = time.perf_counter()
    mean, _, B = render_mc_batches(renderer, scene, spp, batches=batches, seed=seed, settings=settings, progress=progress)
    secs = time.perf_counter() - t
    Y = B @ LUMA
    se_y = (Y.std(axis=0, ddof=1) / np.sqrt(batches)).astype(np.float32)
    if use_cache:
        from ltsd.image import atomic_write

        atomic_write(path, lambda p: np.savez_compressed(open(p, "wb"), mean=mean, se_y=se_y, seconds=secs))
    return mean, se_y, {"cached": False, "path": str(path) if use_cache else None, "seconds": secs}


def error_metrics(img, ref, se_y=None) -> dict:
    Y = np.asarray(img, np.float64) @ LUMA
    Yr = np.asarray(ref, np.float64) @ LUMA
    m = float(Yr.mean())
    if m <= 0:
        raise UserError("the reference image is black; nothing to compare")
    mse = float(np.mean((Y - Yr) ** 2))
    e = np.abs(Y - Yr) / (Yr + 0.01 * m)
    out = {"rel_rmse": float(np.sqrt(mse) / m), "mean_rel_error": float(e.mean()),
           "p99_rel_error": float(np.percentile(e, 99))}
    if se_y is not None:
        noise = float(np.mean(np.asarray(se_y, np.float64) ** 2))
        out["rel_rmse_debiased"] = float(np.sqrt(max(mse - noise, 0.0)) / m)
        out["reference_noise_rel_rmse"] = float(np.sqrt(noise) / m)
    return out


def relative_error_map(img, ref) -> np.ndarray:
    Y, Yr = np.asarray(img, np.float64) @ LUMA, np.asarray(ref, np.float64) @ LUMA
    return np.abs(Y - Yr) / (Yr + 0.01 * Yr.mean())


def save_comparison_png(path, panels, err, *, exposure, tone, title, err_max=0.5):
    """Tone-mapped images side by side, then the false-colour relative error map."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ltsd.image import atomic_write, srgb_encode, tone_map

    h, w = err.shape
    n = len(panels) + 1
    fig, axes = plt.subplots(1, n, figsize=(3.2 * n, 3.2 * h / w + 0.7), dpi=150, squeeze=False)
    for ax, (label, img) in zip(axes[0], panels):
        ax.imshow(srgb_encode(tone_map(img, exposure, tone)), interpolation="nearest")
        ax.set_title(label, fontsize=8)
        ax.axis("off")
    ax = axes[0, -1]
    im = ax.imshow(np.clip(err, 0, err_max), cmap="inferno", vmin=0, vmax=err_max, interpolation="nearest")
    ax.set_title(f"relative error (clipped at {err_max:.0%})", fontsize=8)
    ax.axis("off")
    fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    atomic_write(path, lambda p: fig.savefig(p, format="png"))
    plt.close(fig)


# --------------------------------------------------------------------------- compare

def _sized_scene(args, default=COMPARE_SIZE):
    from ltsd.cli.render import scene_from_args

    scene = scene_from_args(args)
    w = args.width or default[0]
    h = args.height or (default[1] if not args.width else max(1, round(w * scene.height / scene.width)))
    return scene.with_overrides(width=w, height=h)


def compare_scene(renderer, scene, *, spp: int = 1024, batches: int = 8, use_cache: bool = True,
                  decomposition: bool = True, progress: bool = False) -> dict:
    """LTSD (scene.N) against the MC references; returns figures and images."""
    from ltsd.reference.mc import MCSettings

    t = time.perf_counter()
    ltsd_img = renderer.render(scene)
    t_ltsd = time.perf_counter() - t
    rows = DECOMPOSITION if decomposition else DECOMPOSITION[1:2]
    out = {"scene": scene.source, "width": scene.width, "height": scene.height, "N": scene.N, "g": scene.g,
           "nodes": scene.nodes, "light_T": scene.light_T, "peak": scene.peak, "spp": spp, "batches": batches, "ltsd_seconds": t_ltsd, "errors": {}, "references": {}}
    images = {"ltsd": ltsd_img}
    for key, label, kw in rows:
        ref, se_y, info = converged_reference(renderer, scene, MCSettings(**kw), spp, batches, use_cache=use_cache,
                                              progress=progress)
        out["errors"][key] = {"against": label, **error_metrics(ltsd_img, ref, se_y)}
        out["references"][key] = info
        images[key] = ref
    return {"figures": out, "images": images}


def _table_meta() -> dict:
    from ltsd.maths.ltsd_peak import PEAK_FILE
    from ltsd.scene.model import ACCURACY_DEFAULTS
    from ltsd.maths.tables import load_ltsd

    t = load_ltsd("affine")
    raw = t.path.read_bytes() if t.path else b""
    import subprocess

    from ltsd.gpu.shaders import read_glsl

    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=10,
                              cwd=Path(__file__).resolve().parent).stdout.strip() or None
    except OSError:
        head = None
    return {"ltsd_table": str(t.path.name if t.path else None), "ltsd_table_sha256": hashlib.sha256(raw).hexdigest()[:16],
            "ltsd_table_placeholder": bool(t.meta.get("placeholder", False)),
            "surface_ltc": '#include "ltc.glsl"' in read_glsl("surface.glsl"), "git_head": head,
            "accuracy_defaults": dict(ACCURACY_DEFAULTS), "peak_table": PEAK_FILE}


def cmd_compare(args) -> int:
    from ltsd.gpu.renderer import default_renderer

    if getattr(args, "shadows", "none") == "ratio":  # issue 9: the ratio estimator vs shadowed MC
        from ltsd.reference.shadows import cmd_compare_shadows

        return cmd_compare_shadows(args)

    scene = _sized_scene(args)
    r = default_renderer()
    res = compare_scene(r, scene, spp=args.spp, batches=args.batches, use_cache=not args.no_cache, progress=True)
    fig, imgs = res["figures"], res["images"]
    fig.update(_table_meta())
    print(f"{Path(scene.source).name}: {scene.width}x{scene.height}, LTSD N={scene.N} (nodes {scene.nodes}, "
          f"T(A) {scene.light_T}, peak lobes {scene.peak}), MC {args.spp} spp "
          f"({args.batches} batches); LTSD table {fig['ltsd_table']}{' (PLACEHOLDER)' if fig['ltsd_table_placeholder'] else ''}")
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
    from ltsd.image import atomic_write, save_image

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


# --------------------------------------------------------------------------- accuracy table

PIN = dict(width=96, height=54, spp=256, batches=8)     # the committed references tests/test_mc_accuracy.py uses
TABLE = dict(width=128, height=72, spp=512, batches=8)   # the README table


def shipped_scenes() -> list[str]:
    from ltsd.scene.model import scenes_dir

    return sorted(p.stem for p in scenes_dir().glob("*.toml"))


def measure_accuracy(renderer, name: str, width: int, height: int, spp: int, batches: int,
                     decomposition: bool, use_cache=True, keep_reference=False) -> dict:
    from ltsd.reference.mc import MCSettings
    from ltsd.scene.model import load_scene

    scene = load_scene(name).with_overrides(width=width, height=height, N=32)
    res = compare_scene(renderer, scene, spp=spp, batches=batches, use_cache=use_cache, decomposition=decomposition)
    f = res["figures"]
    out = {k: f[k] for k in ("width", "height", "N", "g", "spp", "batches")} | {"errors": f["errors"]}
    if keep_reference:  # the reference image itself (mean, luminance s.e.) for the pinned test
        ref, se_y, _ = converged_reference(renderer, scene, MCSettings(), spp, batches, use_cache=use_cache)
        out["_reference"] = (ref, se_y, scene_hash(scene))
    return out


def scene_hash(scene) -> str:
    """Hash of what a reference image depends on in the scene: its TOML content and size."""
    doc = {"scene": mc_raw(scene), "width": scene.width, "height": scene.height, "mode": scene.mode}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()[:24]


def pinned_reference_path(json_path, name) -> Path:
    return Path(json_path).with_name(Path(json_path).stem + "_refs") / f"{name}.npz"


def pinned_figures(renderer, name: str, doc: dict, json_path, **options) -> dict:
    """LTSD (N = 32) at the pin size against the committed MC reference of `name`; options:
    scene overrides that the reference does not depend on (the accuracy switches render.nodes,
    .light_T, .peak)."""
    from ltsd.scene.model import load_scene

    pin = doc["pin"]
    scene = load_scene(name).with_overrides(width=pin["width"], height=pin["height"], N=32, **options)
    with np.load(pinned_reference_path(json_path, name)) as z:
        ref, se_y, h = z["mean"], z["se_y"], str(z["scene_hash"])
    if h != scene_hash(scene):
        raise UserError(f"{name}: the committed reference was rendered for another version of the scene; "
                        "regenerate with `ltsd accuracy --write docs/accuracy.json`")
    return error_metrics(renderer.render(scene), ref, se_y)


def cmd_accuracy(args) -> int:
    from ltsd.gpu.renderer import default_renderer

    r = default_renderer()
    names = args.scenes or shipped_scenes()
    doc = {"generated_by": "ltsd accuracy --write", "metric_definitions": __doc__.split("\n\n")[1], **_table_meta(),
           "pin": PIN, "table": TABLE, "scenes": {}}
    old = {}
    if args.pin_only and args.write and Path(args.write).is_file():  # keep the table figures already there
        old = json.loads(Path(args.write).read_text()).get("scenes", {})
    for name in names:
        t = time.perf_counter()
        entry = {"pin": measure_accuracy(r, name, PIN["width"], PIN["height"], PIN["spp"], PIN["batches"], False,
                                         not args.no_cache, keep_reference=bool(args.write))}
        if args.write:
            from ltsd.image import atomic_write

            ref, se_y, h = entry["pin"].pop("_reference")
            path = pinned_reference_path(args.write, name)
            atomic_write(path, lambda p: np.savez_compressed(open(p, "wb"), mean=ref, se_y=se_y, scene_hash=h))
        if args.pin_only and "table" in old.get(name, {}):
            entry["table"] = old[name]["table"]
        if not args.pin_only:
            entry["table"] = measure_accuracy(r, name, TABLE["width"], TABLE["height"], TABLE["spp"], TABLE["batches"],
                                              not args.no_decomposition, not args.no_cache)
        doc["scenes"][name] = entry
        e = entry.get("table", entry["pin"])["errors"]["plus_centroid_transmittance"]
        print(f"{name:20s} rel.RMSE {e['rel_rmse']:7.2%}  p99 {e['p99_rel_error']:7.2%}  ({time.perf_counter() - t:.0f} s)",
              flush=True)
    print()
    print(accuracy_markdown(doc))
    if args.write:
        from ltsd.image import atomic_write

        atomic_write(args.write, lambda p: Path(p).write_text(json.dumps(doc, indent=1) + "\n"))
        print(f"\nwrote {args.write}")
    return 0


def accuracy_markdown(doc) -> str:
    lines = ["| scene | g | rel. RMSE | (debiased) | mean rel. err. | 99th pct. rel. err. | vs T(A) MC: rel. RMSE | vs shadowed MC: rel. RMSE |",
             "|---|---|---|---|---|---|---|---|"]
    for name, entry in doc["scenes"].items():
        t = entry.get("table", entry["pin"])
        e = t["errors"]
        m = e["plus_centroid_transmittance"]
        a = e.get("phase_fit_and_quadrature", {}).get("rel_rmse")
        s = e.get("plus_missing_shadows", {}).get("rel_rmse")
        fmt = lambda v: "—" if v is None else f"{v:.1%}"  # noqa: E731
        lines.append(f"| {name} | {t['g']:g} | {m['rel_rmse']:.1%} | {m['rel_rmse_debiased']:.1%} | {m['mean_rel_error']:.1%} | "
                     f"{m['p99_rel_error']:.1%} | {fmt(a)} | {fmt(s)} |")
    return "\n".join(lines)


# --------------------------------------------------------------------------- equal time

def _time_ltsd(r, scene, frames: int) -> float:
    prog, uni = r.ltsd_program(scene)
    r.draw(prog, scene, scene.width, scene.height, uni)
    r.ctx.finish()
    times = []
    for _ in range(frames):
        t = time.perf_counter()
        r.draw(prog, scene, scene.width, scene.height, uni)
        r.ctx.finish()
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def equal_time_study(r, scene, *, Ns=(4, 8, 16, 32, 64), ref_spp=2048, batches=8, frames=5, mc_spp_max=256,
                     use_cache=True, progress=False) -> dict:
    from ltsd.reference.mc import MCSettings, render_mc_timed

    s = MCSettings()
    ref, se_y, info = converged_reference(r, scene, s, ref_spp, batches, use_cache=use_cache, progress=progress)
    r.program("mc_main.frag")
    render_mc_timed(r, scene, 1, seed=7, settings=s)  # warm-up
    r.ctx.finish()
    curve = []
    spp = 1
    while spp <= mc_spp_max:
        t = time.perf_counter()
        img, n = render_mc_timed(r, scene, spp, seed=11 + spp, settings=s)
        dt = time.perf_counter() - t
        curve.append({"spp": n, "seconds": dt, **error_metrics(img, ref, se_y)})
        spp *= 2
    # fit rel. RMSE^2 = c / time (the MC variance law) on the debiased figures
    tt = np.array([c["seconds"] for c in curve])
    ee = np.array([c["rel_rmse_debiased"] for c in curve])
    ok = ee > 0
    c_fit = float(np.exp(np.mean(np.log(ee[ok] ** 2 * tt[ok])))) if ok.any() else float("nan")
    rows = []
    for N in Ns:
        sN = scene.with_overrides(N=N)
        t_ltsd = _time_ltsd(r, sN, frames)
        e_ltsd = error_metrics(r.render(sN), ref, se_y)
        t = time.perf_counter()
        img, n = render_mc_timed(r, scene, 100000, seed=101 + N, settings=s, time_budget=t_ltsd)
        t_mc = time.perf_counter() - t
        e_mc = error_metrics(img, ref, se_y)
        target = e_ltsd["rel_rmse_debiased"]
        rows.append({"N": N, "ltsd_seconds": t_ltsd, "ltsd": e_ltsd, "mc_spp": n, "mc_seconds": t_mc, "mc": e_mc,
                     "error_ratio_mc_over_ltsd": e_mc["rel_rmse_debiased"] / max(target, 1e-12),
                     "mc_seconds_to_ltsd_error": c_fit / target ** 2 if target > 0 else float("inf")})
    return {"scene": scene.source, "width": scene.width, "height": scene.height, "g": scene.g,
            "reference": {"spp": ref_spp, "batches": batches, **info,
                          "noise_rel_rmse": error_metrics(ref, ref, se_y)["reference_noise_rel_rmse"]},
            "mc_settings": s.key(), "mc_curve": curve, "mc_fit_c": c_fit, "equal_time": rows}


def plot_equal_time(res, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ltsd.image import atomic_write

    fig, ax = plt.subplots(figsize=(5.5, 4), dpi=140)
    c = res["mc_curve"]
    ax.loglog([p["seconds"] for p in c], [p["rel_rmse_debiased"] for p in c], "o-", color="tab:blue",
              label="Monte Carlo (1, 2, 4, ... spp)")
    tt = np.geomspace(min(p["seconds"] for p in c) / 3, max(p["seconds"] for p in c) * 3, 50)
    ax.loglog(tt, np.sqrt(res["mc_fit_c"] / tt), ":", color="tab:blue", alpha=0.6, label="MC fit  err ∝ t^-1/2")
    rows = res["equal_time"]
    ax.loglog([r["ltsd_seconds"] for r in rows], [r["ltsd"]["rel_rmse_debiased"] for r in rows], "s", color="tab:red",
              label="LTSD N = 4 ... 64")
    for r in rows:
        ax.annotate(f"N={r['N']}", (r["ltsd_seconds"], r["ltsd"]["rel_rmse_debiased"]), fontsize=7,
                    textcoords="offset points", xytext=(4, 4))
    ax.loglog([r["mc_seconds"] for r in rows], [r["mc"]["rel_rmse_debiased"] for r in rows], "^", color="tab:green",
              label="MC given the LTSD frame time")
    ax.axhline(res["reference"]["noise_rel_rmse"], color="grey", lw=0.8, ls="--", label="reference noise")
    ax.set_xlabel("frame time [s] (this machine)")
    ax.set_ylabel("relative RMSE vs converged MC (debiased)")
    ax.set_title(f"{Path(res['scene']).stem}, {res['width']}x{res['height']}", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    atomic_write(path, lambda p: fig.savefig(p, format="png"))
    plt.close(fig)


def cmd_bench_equal_time(args) -> int:
    from ltsd.gpu.context import describe
    from ltsd.gpu.renderer import default_renderer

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
    from ltsd.image import atomic_write

    stem = Path(args.json).with_suffix("") if args.json and args.json != "bench.json" else Path(f"equal_time_{Path(scene.source).stem}")
    atomic_write(f"{stem}.json", lambda p: Path(p).write_text(json.dumps(res, indent=1)))
    plot_equal_time(res, f"{stem}.png")
    print(f"wrote {stem}.json and {stem}.png")
    return 0


# --------------------------------------------------------------------------- Mitsuba

def cmd_export_mitsuba(args) -> int:
    from ltsd.cli.render import scene_from_args
    from ltsd.reference.mitsuba_export import export_scene

    scene = scene_from_args(args)
    out = Path(args.output or f"mitsuba_{Path(scene.source).stem}")
    xml = export_scene(scene, out, spp=args.spp or 256, diffuse_only=True)
    print(f"wrote {xml} (+ light meshes); render with: mitsuba -m scalar_rgb {xml}  (or ltsd.reference.mitsuba_export.render_mitsuba)")
    return 0


def register(sub):
    from ltsd.cli.render import add_scene_options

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

    a = sub.add_parser("accuracy", help="the README accuracy table: LTSD (N=32) vs the MC reference on every shipped scene")
    a.add_argument("scenes", nargs="*", help="scene names (default: every shipped scene)")
    a.add_argument("--write", help="write the figures as JSON here, and the small references next to it in "
                                   "<name>_refs/ (docs/accuracy.json is what the tests pin)")
    a.add_argument("--pin-only", action="store_true", help="only the small figures the tests re-measure")
    a.add_argument("--no-cache", action="store_true")
    a.add_argument("--no-decomposition", action="store_true",
                   help="table: only the unshadowed exact-T reference (a third of the time)")
    a.set_defaults(func=cmd_accuracy)

    b = sub.choices.get("bench")  # `ltsd bench --equal-time` (defined in ltsd.cli.render) takes one more option
    if b is not None:
        b.add_argument("--ref-spp", type=int, help="--equal-time: samples per pixel of the converged reference (default 2048)")
        b.add_argument("--mc-spp-max", type=int, default=256, help="--equal-time: longest MC run of the error-time curve (spp)")

    e = sub.add_parser("export-mitsuba", help="write the scene as a Mitsuba 3 XML scene (single scattering)")
    add_scene_options(e)
    e.add_argument("-o", "--output", help="output folder (default mitsuba_<scene>)")
    e.add_argument("--spp", type=int, help="sample count written into the XML (default 256)")
    e.set_defaults(func=cmd_export_mitsuba)
