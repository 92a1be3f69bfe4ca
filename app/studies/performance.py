"""Frame-time measurement in SPEC §9's units: the calibration kernel, the cost model
(ray cast, surface pixel x light, one in-scatter evaluation) and interleaved A/B timing.

Cost model (SPEC §9): frame = pixels x (ray cast + lights x surface) + pixels x nodes x lights x
(one in-scatter evaluation). Each term is measured on the real pass by switching parts off
through its uniforms (u_mode, u_N) and fitted by least squares; every figure is also given in
units of the calibration kernel run in the same process, so that machine noise cancels.

ltsd.studies.bench_worker is the timing worker `ltsd bench --against REV` starts twice (this
checkout and REV's, one process each, driven alternately): it only uses the API that every
revision has (load_scene, Scene.with_overrides, Renderer.render).
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from ltsd.maths.node_rules import lit_segment
from ltsd.maths.raycast import medium_interval, ray_cast
from ltsd.maths.shadows import shadow_candidates
from ltsd.scene import parse_scene
from ltsd.studies.bench_worker import _median_ms, calibration_ns
from ltsd.maths.camera import camera_ray
import ltsd



def pass_ms(renderer, scene, frames: int, **uniforms) -> float:
    """Median ms of the LTSD pass for `scene` at its size, uniforms overridden (u_N, u_mode)."""
    prog, uni = renderer.ltsd_program(scene)
    uni = {**uni, **uniforms}
    w, h = scene.width, scene.height

    def frame():
        renderer.draw(prog, scene, w, h, uni)
        renderer.ctx.finish()

    return _median_ms(frame, frames)


def with_light_count(scene, k: int):
    """`scene` with k lights: its own lights repeated in order (same cost per light)."""
    from dataclasses import replace

    lights = tuple(scene.lights[i % len(scene.lights)] for i in range(k))
    return replace(scene, lights=lights)


def _fit(x, y) -> dict:
    """Least-squares line y = a + b x, with R^2."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    b, a = np.polyfit(x, y, 1)
    r2 = 1.0 - float(np.sum((a + b * x - y) ** 2)) / max(float(np.sum((y - y.mean()) ** 2)), 1e-30)
    return {"intercept_ms": float(a), "slope_ms": float(b), "r2": r2}


def hit_counts(scene, stride: int = 8) -> dict:
    """Pixels whose camera ray hits a surface / a light / nothing, estimated from the numpy
    ray cast of every `stride`-th pixel in x and y."""
    kinds = [ray_cast(scene, *camera_ray(scene, scene.width, scene.height, x, y)).kind
             for y in range(stride // 2, scene.height, stride) for x in range(stride // 2, scene.width, stride)]
    share = np.bincount(kinds, minlength=3) / len(kinds)
    px = scene.width * scene.height
    return {"none": float(share[0] * px), "surface": float(share[1] * px), "light": float(share[2] * px)}


def cost_model(renderer, scene, Ns=(1, 4, 16, 64), light_counts=(1, 2, 4, 8), frames: int = 3) -> dict:
    """The SPEC §9 cost terms of `scene` at its size, in ns and kernel units (see module doc)."""
    unit = calibration_ns(renderer.ctx)
    px = scene.width * scene.height
    nl = len(scene.lights)
    air, surf = 1, 2  # u_mode
    ray_ms = pass_ms(renderer, scene, frames, u_mode=air, u_N=0)  # ray cast + medium interval only
    by_N = {N: pass_ms(renderer, scene, frames, u_mode=air, u_N=N) for N in Ns}
    nodes_per_N = 1.0  # equiangular / mis: N nodes per light; uniform: N + 1 (the +1 goes to the intercept)
    fitN = _fit(list(by_N), list(by_N.values()))
    eval_ns = fitN["slope_ms"] * 1e6 / (px * nl * nodes_per_N)
    surf_ms = pass_ms(renderer, scene, frames, u_mode=surf)
    hits = hit_counts(scene)
    surf_ns = (surf_ms - ray_ms) * 1e6 / max(hits["surface"] * nl, 1)
    N_full = scene.N
    by_lights = {}
    for k in light_counts:
        s = with_light_count(scene, k)
        by_lights[k] = pass_ms(renderer, s, frames, u_N=N_full)
    fitL = _fit(list(by_lights), list(by_lights.values()))
    full_ms = pass_ms(renderer, scene, frames)
    return {
        "kernel_unit_ns": unit, "pixels": px, "lights": nl, "hits": hits, "N": N_full,
        "frame_ms": full_ms,
        "ray_cast": {"ms": ray_ms, "ns_per_pixel": ray_ms * 1e6 / px, "units": ray_ms * 1e6 / px / unit},
        "in_scatter": {"ns": eval_ns, "units": eval_ns / unit, "fit_vs_N": fitN,
                       "airlight_ms_by_N": {str(k): v for k, v in by_N.items()}},
        "surface": {"ms": surf_ms, "ns_per_pixel_light": surf_ns, "units": surf_ns / unit},
        "lights_scaling": {"fit": fitL, "frame_ms_by_lights": {str(k): v for k, v in by_lights.items()}},
    }


# ----------------------------------------------------------------------------- A/B timing

def export_revision(rev: str, dest: Path, repo: Path) -> Path:
    """The `ltsd` package of git revision `rev` as an importable folder under dest (the
    pyproject's package-dir mapping: app/ -> ltsd, glsl/ scenes/ fit_tables/ inside it)."""
    src = dest / "src"
    src.mkdir(parents=True)
    tar = subprocess.run(["git", "-C", str(repo), "archive", rev, "app", "glsl", "scenes", "fit_tables"],
                         check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(src)], input=tar, check=True)
    site = dest / "site"
    site.mkdir()
    pkg = site / "ltsd"
    (src / "app").rename(pkg)
    for sub in ("glsl", "scenes", "fit_tables"):
        (src / sub).rename(pkg / sub)
    return site


class Worker:
    def __init__(self, label: str, pythonpath: str | None):
        import os

        env = dict(os.environ)
        if pythonpath:
            env["PYTHONPATH"] = pythonpath
        self.label = label
        worker = Path(__file__).resolve().with_name("bench_worker.py")
        self.proc = subprocess.Popen([sys.executable, "-c", f"import runpy; runpy.run_path({str(worker)!r}, run_name='__ltsd_worker__')"],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env, cwd=tempfile.gettempdir())
        hello = self._answer()
        self.package = hello["ltsd"]

    def _answer(self) -> dict:
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"benchmark worker ({self.label}) exited: rc {self.proc.wait()}")
        return json.loads(line)

    def ask(self, **req) -> dict:
        self.proc.stdin.write(json.dumps(req) + "\n")
        self.proc.stdin.flush()
        return self._answer()

    def close(self):
        self.proc.stdin.close()
        self.proc.wait()


def against(rev: str, scenes, width: int, height: int, Ns, frames: int, rounds: int, repo: Path,
            shadows: str | None = None) -> dict:
    """Frame medians of this checkout and of `rev`, interleaved (A B A B ...) in one run; shadows:
    render.shadows for both (default: each scene's own)."""
    with tempfile.TemporaryDirectory(prefix="ltsd-against-") as tmp:
        site = export_revision(rev, Path(tmp), repo)
        head = Worker("this", None)
        base = Worker(rev, str(site))
        out = {"rev": rev, "width": width, "height": height, "frames": frames, "rounds": rounds, "shadows": shadows,
               "this_package": head.package, "rev_package": base.package, "cases": []}
        try:
            for scene in scenes:
                for N in Ns:
                    a, b, ua, ub = [], [], [], []
                    for _ in range(rounds):
                        for w, store, units in ((head, a, ua), (base, b, ub)):
                            units.append(w.ask(calibrate=True)["unit_ns"])
                            extra = {"shadows": shadows} if shadows else {}
                            store.append(w.ask(scene=scene, width=width, height=height, N=N, frames=frames, **extra)["ms"])
                    case = {"scene": scene, "N": N, "this_ms": float(np.median(a)), "rev_ms": float(np.median(b)),
                            "unit_ns": float(np.median(ua + ub))}
                    case["speedup"] = case["rev_ms"] / case["this_ms"]
                    out["cases"].append(case)
                    print(f"{scene:18s} N = {N:3d}: {rev} {case['rev_ms']:9.1f} ms, this {case['this_ms']:8.1f} ms, "
                          f"speed-up {case['speedup']:5.2f}x  (kernel unit {case['unit_ns']:.2f} ns)", flush=True)
        finally:
            head.close()
            base.close()
    return out


def airlight_scale_study(renderer, scenes, width: int, height: int, N: int, frames: int = 3) -> list[dict]:
    """Per scene: the error render.airlight_scale = 2 and 4 add against the full-resolution image
    (rel. RMSE over pixels x channels, linear; whole image and air-light alone) and their speed-up
    (median frame of Renderer.draw_ltsd, interleaved)."""
    from dataclasses import replace

    out = []
    for name in scenes:
        base = ltsd.load_scene(name).with_overrides(width=width, height=height, N=N)
        row = {"scene": name}
        imgs = {}
        for mode in ("full", "airlight"):
            for s in (1, 2, 4):
                imgs[mode, s] = renderer.render(replace(base, airlight_scale=s, mode=mode))
        times = {s: [] for s in (1, 2, 4)}
        for _ in range(frames):
            for s in times:
                sc = replace(base, airlight_scale=s)
                t = time.perf_counter()
                renderer.draw_ltsd(sc)
                renderer.ctx.finish()
                times[s].append(1000 * (time.perf_counter() - t))
        for s in (2, 4):
            for mode in ("full", "airlight"):
                ref = imgs[mode, 1]
                row[f"rel_rmse_{mode}_s{s}"] = float(np.sqrt(np.mean((imgs[mode, s] - ref) ** 2)) / np.mean(imgs["full", 1]))
            row[f"speedup_s{s}"] = float(np.median(times[1]) / np.median(times[s]))
        row["ms_s1"] = float(np.median(times[1]))
        out.append(row)
        print(f"{name:18s} s=2: +{row['rel_rmse_full_s2']:.2%} rel. RMSE (air-light {row['rel_rmse_airlight_s2']:.2%}), "
              f"{row['speedup_s2']:.2f}x;  s=4: +{row['rel_rmse_full_s4']:.2%} ({row['rel_rmse_airlight_s4']:.2%}), "
              f"{row['speedup_s4']:.2f}x  (s=1: {row['ms_s1']:.0f} ms)", flush=True)
    return out


def node_rule_study(renderer, scenes, width: int, height: int, Ns=(8, 32), rules=("equiangular", "gauss"),
                    frames: int = 3) -> list[dict]:
    """Per scene: the air-light pass's median frame with each node rule (interleaved), and the cost
    per node, the slope between the first and the last N, in ms and in kernel units (SPEC §9) per
    pixel, per light; the ratio of each rule's cost per node to the first rule's."""
    unit = calibration_ns(renderer.ctx)
    out = []
    for name in scenes:
        base = ltsd.load_scene(name).with_overrides(width=width, height=height, mode="airlight")
        times = {(rule, N): [] for rule in rules for N in Ns}
        for _ in range(frames):
            for rule, N in times:
                times[rule, N].append(pass_ms(renderer, base.with_overrides(N=N, nodes=rule), 1))
        ms = {k: float(np.median(v)) for k, v in times.items()}
        row = {"scene": name, "lights": len(base.lights), "ms": {f"{r}@{N}": ms[r, N] for r, N in ms}}
        for rule in rules:
            slope = (ms[rule, Ns[-1]] - ms[rule, Ns[0]]) / (Ns[-1] - Ns[0])  # ms per node of every light
            row[f"per_node_ms_{rule}"] = slope
            row[f"per_node_units_{rule}"] = slope * 1e6 / (width * height * len(base.lights)) / unit
        for rule in rules[1:]:
            row[f"per_node_ratio_{rule}"] = row[f"per_node_ms_{rule}"] / row[f"per_node_ms_{rules[0]}"]
        out.append(row)
        print(f"{name:18s} " + "  ".join(f"{r}: {row[f'per_node_units_{r}']:.1f} units/node" for r in rules)
              + "  " + "  ".join(f"{r}/{rules[0]}: {row[f'per_node_ratio_{r}']:.2f}" for r in rules[1:])
              + "  (" + ", ".join(f"{k} {v:.0f} ms" for k, v in row["ms"].items()) + ")", flush=True)
    return out


def candidate_counts(scene, stride: int = 8) -> float:
    """Mean over pixels (every `stride`-th in x and y) of the sum over lights of the shadow
    candidates of the camera ray's lit segment (ltsd.maths.shadows, the pass's per-pixel culling)."""
    counts = []
    for y in range(stride // 2, scene.height, stride):
        for x in range(stride // 2, scene.width, stride):
            o, d = camera_ray(scene, scene.width, scene.height, x, y)
            h = ray_cast(scene, o, d)
            iv = medium_interval(scene, o, d, scene.medium.max_distance if h.kind == 0 else h.t)
            k = 0
            for l, light in enumerate(scene.lights):
                plane = np.array([*light.normal, float(light.normal @ light.centroid)])
                seg = lit_segment(o, d, iv, plane, light.two_sided)
                if seg[1] > seg[0]:
                    k += len(shadow_candidates(scene, l, o + seg[0] * d, o + seg[1] * d))
            counts.append(k)
    return float(np.mean(counts))


def shadow_cost_study(renderer, scenes, width: int, height: int, Ns=(8, 16), frames: int = 3) -> list[dict]:
    """Per scene: the frame (full image) with analytic shadows against the unshadowed one at the
    last N, interleaved (ratio of medians), and the air-light pass's extra cost per node x light x
    candidate occluder: the slope in N of (shadowed - unshadowed) per pixel, divided by the mean
    candidates per pixel summed over the lights (candidate_counts), in ns and kernel units."""
    unit = calibration_ns(renderer.ctx)
    out = []
    for name in scenes:
        base = ltsd.load_scene(name).with_overrides(width=width, height=height) if isinstance(name, str) else name
        label = name if isinstance(name, str) else base.source
        times = {(sh, mode, N): [] for sh in ("none", "analytic") for mode in ("full", "airlight") for N in Ns}
        for _ in range(frames):
            for sh, mode, N in times:
                times[sh, mode, N].append(pass_ms(renderer, base.with_overrides(N=N, shadows=sh, mode=mode), 1))
        ms = {k: float(np.median(v)) for k, v in times.items()}
        cand = candidate_counts(base)
        extra = ((ms["analytic", "airlight", Ns[-1]] - ms["analytic", "airlight", Ns[0]])
                 - (ms["none", "airlight", Ns[-1]] - ms["none", "airlight", Ns[0]])) / (Ns[-1] - Ns[0])
        per = extra * 1e6 / (width * height * max(cand, 1e-9))
        row = {"scene": label, "objects": len(base.objects), "N": Ns[-1],
               "ms_none": ms["none", "full", Ns[-1]], "ms_analytic": ms["analytic", "full", Ns[-1]],
               "frame_ratio": ms["analytic", "full", Ns[-1]] / ms["none", "full", Ns[-1]],
               "candidates_per_pixel": cand, "per_node_light_candidate_ns": per, "per_node_light_candidate_units": per / unit}
        out.append(row)
        print(f"{label:18s} objects {row['objects']:2d}: frame {row['ms_none']:.0f} -> {row['ms_analytic']:.0f} ms "
              f"({row['frame_ratio']:.2f}x) at N = {Ns[-1]}; {cand:.2f} candidates per pixel (all lights); "
              f"{per:.1f} ns = {per / unit:.1f} units per node x light x candidate", flush=True)
    return out


def objects_scene(k: int, width: int, height: int):
    """The default scene's main light and camera with k small boxes on a grid under the light and
    nothing else (the shadow-cost growth study): every box can shadow some of the fog."""
    base = ltsd.load_scene("default")
    raw = dict(base.raw)
    side = int(np.ceil(np.sqrt(k)))
    boxes = [{"type": "box", "center": [-0.9 + 1.8 * (i % side + 0.5) / side, 0.8 + 0.5 * ((i // side) % 2),
                                        -0.6 + 1.2 * (i // side + 0.5) / side],
              "size": [0.6 / side, 0.08, 0.6 / side], "material": {"albedo": 0.5}} for i in range(k)]
    raw["objects"] = boxes
    raw["lights"] = base.raw["lights"][:1]
    return parse_scene(raw, f"{k} boxes").with_overrides(width=width, height=height)
