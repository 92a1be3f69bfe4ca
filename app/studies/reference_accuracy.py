"""LTSD against the deterministic whole-image references (ltsd.reference.deterministic): the
committed references (`ltsd ground-truth`, docs/accuracy_refs/deterministic/), the accuracy table
per scene and N with its error split (`ltsd accuracy`, docs/accuracy.json), and the figures
tests/studies/test_accuracy_pins.py re-measures.

Metric: rel. RMSE = RMSE / RMS over pixels x channels, linear radiance:
sqrt(sum (LTSD - ref)^2 / sum ref^2), of the air-light alone (mode "airlight" against the reference's air-light) and of the
whole image (mode "full" against air-light + surfaces + lights seen). No debiasing: the
reference has no noise (its own error is measured by refining it, docs/accuracy.md).

Error split at each N, as differences of images (each reported as its rel. RMSE):
- quadrature: LTSD(N) - LTSD(1024), the node rule's error;
- phase fit (air-light) / LTC (surfaces): LTSD(1024, centroid T(A)) - reference(centroid T(A)),
  both with Algorithm 1's T(A) = T(x, centroid), so what remains is the closed forms' error;
- T(A): the rest, (LTSD(1024) - reference) - (LTSD(1024, centroid) - reference(centroid)): the
  scene's T(A) rule against the exact transmittance (for the centroid rule, reference(centroid)
  - reference).

Shadowed references (`shadows=True`, `ltsd ground-truth --shadows`; SPEC §10's ground truth):
the same images with every light direction weighted by its visibility, at
deterministic.SHADOW_ORDERS, in docs/accuracy_refs/deterministic_shadowed/ for SHADOWED_SCENES,
z-tested against converged shadowed MC images in docs/accuracy_refs/mc_shadowed/.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ltsd.errors import UserError
from ltsd.image import atomic_write
from ltsd.reference.converged import LUMA, converged_reference
from ltsd.reference.deterministic import (
    SHADOW_ORDERS, load_reference, Orders, reference_hash, reference_image, reference_pixels,
    save_reference
)
from ltsd.reference.mc import MCSettings
from ltsd.scene import ACCURACY_DEFAULTS, load_scene
from ltsd.scene.limits import PAPER
from ltsd.maths.camera import camera_ray
from ltsd.maths import raycast as rc

SIZE = (96, 54)               # the committed references' size
NS = (4, 8, 16, 32)           # the table's node counts
N_CONVERGED = 1024            # "N -> infinity" of the quadrature split
DEFAULT_REF_DIR = Path("docs") / "accuracy_refs" / "deterministic"
DEFAULT_MC_DIR = Path("docs") / "accuracy_refs" / "mc"
MC = dict(spp=256, batches=8)  # the converged MC images the references are z-tested against
DEFAULT_SHADOWED_REF_DIR = Path("docs") / "accuracy_refs" / "deterministic_shadowed"
DEFAULT_SHADOWED_MC_DIR = Path("docs") / "accuracy_refs" / "mc_shadowed"
# the scenes with a shadowed reference: shadows in fog (shafts), the shipped scenes whose objects
# cast shadows, and the three shadow scenes
SHADOWED_SCENES = ("shafts", "default", "glossy_floor", "coloured_lights", "shadow_float", "shadow_overlap",
                   "shadow_plate")


def rel_rmse(img, ref) -> float:
    """RMSE / RMS of the reference over pixels x channels (linear radiance)."""
    return share(np.asarray(img, np.float64) - ref, ref)


def share(diff, ref) -> float:
    """An error image's RMS relative to the reference's RMS."""
    rms = float(np.sqrt(np.mean(np.asarray(ref, np.float64) ** 2)))
    return float(np.sqrt(np.mean(np.asarray(diff, np.float64) ** 2)) / rms) if rms > 0 else 0.0


def reference_path(ref_dir, name: str) -> Path:
    return Path(ref_dir) / f"{name}.npz"


def reference_scene(name: str, **overrides):
    """The shipped scene `name` at the references' size (LTSD's switches may be overridden)."""
    return load_scene(name).with_overrides(width=SIZE[0], height=SIZE[1], mode="full", **overrides)


def default_orders(shadows: bool = False):
    return SHADOW_ORDERS if shadows else Orders()


def write_reference(name: str, ref_dir, orders=None, workers=None, progress=None, shadows: bool = False) -> float:
    """Render and save the deterministic reference of `name` (shadowed with `shadows`, at
    SHADOW_ORDERS unless orders are given); returns the seconds it took."""
    orders = default_orders(shadows) if orders is None else orders
    scene = reference_scene(name)
    t = time.perf_counter()
    images = reference_image(scene, orders, workers, progress, shadows=shadows)
    seconds = time.perf_counter() - t
    save_reference(reference_path(ref_dir, name), scene, images, orders, seconds, shadows=shadows, workers=workers)
    return seconds


def light_seen(scene) -> np.ndarray:
    """(H, W) bool: the pixel's camera ray first hits a light (its surface term is that light's Le
    times T(0, t), exact: no quadrature, and far brighter than any lit surface)."""
    H, W = scene.height, scene.width
    out = np.zeros((H, W), bool)
    for py in range(H):
        for px in range(W):
            out[py, px] = rc.ray_cast(scene, *camera_ray(scene, W, H, px, py)).kind == 2
    return out


def shadow_edges(images, bare, lit) -> np.ndarray:
    """(H, W) score of partial shadow: the largest step, to a 4-neighbour, of the ratio q of the
    shadowed (images) to the unshadowed (bare) luminance (air-light + surfaces), at pixels whose
    unshadowed luminance is >= 1 % of its RMS and that see no light directly (lit); 0 elsewhere.
    High at penumbrae on surfaces and at the edges of shafts in the fog, where the light is partly
    hidden: the integrand's step inside the light."""
    Y, U = ((im["air"] + im["surface"]) @ LUMA for im in (images, bare))
    ok = (U > 0.01 * np.sqrt(np.mean(U[~lit] ** 2))) & ~lit
    q = np.where(ok, Y / np.where(ok, U, 1.0), 1.0)
    P = np.pad(q, 1, mode="edge")
    H, W = q.shape
    step = np.max([np.abs(P[1 + dy:1 + dy + H, 1 + dx:1 + dx + W] - q) for dy, dx in ((0, 1), (0, -1), (1, 0), (-1, 0))], 0)
    return np.where(ok, step, 0.0)


def check_pixel_groups(scene, images, count: int, rng_seed: int = 0, edges=None, exclude=None) -> dict:
    """The pixels a refinement check re-renders, by why they were picked: the `count` // 4
    brightest of the air-light ('air') and of the surfaces ('surface'; where a g = 0.9 lobe looks
    into a light, or a glossy surface mirrors one; not among the `exclude` mask's pixels), with an
    `edges` score (H, W) also the `count` // 4 highest of it ('edges', e.g. shadow_edges), and the
    rest spread uniformly at random ('random'). {group: [(px, py), ...]}."""
    H, W = scene.height, scene.width
    groups, taken = {}, set()

    def pick(name, order, n, unique=True):
        groups[name] = [int(i) for i in order if not unique or i not in taken][:n]
        taken.update(groups[name])

    for key in ("air", "surface"):  # (one pixel may be among both, as it always was)
        Y = images[key].sum(-1).ravel()
        if key == "surface" and exclude is not None:
            Y = np.where(np.asarray(exclude).ravel(), -np.inf, Y)
        pick(key, np.argsort(-Y), count // 4, unique=False)
    if edges is not None:
        pick("edges", np.argsort(-np.asarray(edges).ravel()), count // 4)
    rng = np.random.default_rng(rng_seed)
    pick("random", rng.permutation(H * W), count - sum(len(g) for g in groups.values()))
    return {k: [(int(i % W), int(i // W)) for i in v] for k, v in groups.items()}


def check_pixels(scene, images, count: int, rng_seed: int = 0, edges=None, exclude=None):
    """check_pixel_groups, as one list (brightest air-light, surfaces, edges, random)."""
    return [p for g in check_pixel_groups(scene, images, count, rng_seed, edges, exclude).values() for p in g]


def refinement_error(name: str, ref_dir, count: int = 64, workers=None, shadows: bool = False, base_orders=None,
                     bare_dir=DEFAULT_REF_DIR) -> dict:
    """The committed reference against a run with every order doubled, at check_pixels: rel. RMSE
    over those pixels of the air-light and of the whole image (exact transmittance).

    A shadowed reference (shadows) is checked at check_pixel_groups with the shadow_edges of it and
    the unshadowed reference in bare_dir, the brightest surfaces not among the pixels that see a
    light (light_seen); its figures leave out the surface term of those (exact, and so bright that
    they would hide every other error), add the surface term alone, the same three figures per
    group of pixels ('groups') and the seconds the refined run took. base_orders: instead of the
    committed images, those orders rendered afresh at the same pixels against their own refinement
    (e.g. Orders() for a shadowed reference: how far the unshadowed orders are from converged there)."""
    scene = reference_scene(name)
    images = load_reference(reference_path(ref_dir, name), scene, shadows)
    if shadows:
        lit = light_seen(scene)
        bare = load_reference(reference_path(bare_dir, name), scene)
        groups = check_pixel_groups(scene, images, count, edges=shadow_edges(images, bare, lit), exclude=lit)
    else:
        groups = check_pixel_groups(scene, images, count)
    pix = [p for g in groups.values() for p in g]
    if base_orders is None:
        orders = Orders(**images["meta"]["orders"]).refined()
        base = {k: np.array([images[k][py, px] for px, py in pix]) for k in ("air", "surface")}
    else:
        orders = base_orders.refined()
        base = reference_pixels(scene, pix, base_orders, workers, shadows=shadows)
    t = time.perf_counter()
    fine = reference_pixels(scene, pix, orders, workers, shadows=shadows)
    seconds = time.perf_counter() - t
    if not shadows:
        return {"pixels": len(pix), "orders": orders.__dict__,
                "air": rel_rmse(base["air"], fine["air"]),
                "total": rel_rmse(base["air"] + base["surface"], fine["air"] + fine["surface"])}
    keep = np.array([not lit[py, px] for px, py in pix])[:, None]
    b = {"air": base["air"], "surface": base["surface"] * keep}
    f = {"air": fine["air"], "surface": fine["surface"] * keep}

    def figures(sel):
        return {"air": rel_rmse(b["air"][sel], f["air"][sel]), "surface": rel_rmse(b["surface"][sel], f["surface"][sel]),
                "total": rel_rmse(b["air"][sel] + b["surface"][sel], f["air"][sel] + f["surface"][sel])}

    out = {"pixels": len(pix), "orders": orders.__dict__, **figures(slice(None)), "groups": {},
           "lights_seen_left_out": int((~keep).sum()), "seconds": seconds, "workers": workers}
    i = 0
    for g, members in groups.items():
        out["groups"][g] = figures(slice(i, i + len(members))) | {"pixels": members}
        i += len(members)
    return out


def air_and_full(renderer, scene, N: int, **switches):
    """LTSD's air-light alone and whole image of `scene` at N nodes."""
    return tuple(renderer.render(scene.with_overrides(N=N, mode=m, **switches)) for m in ("airlight", "full"))


def measure(renderer, name: str, ref_dir, Ns=NS, **switches) -> dict:
    """LTSD on `name` at each N against the committed reference, with the error split (see the
    module's docstring); switches: render.nodes / .light_T / .peak overrides (default: the scene's)."""
    scene = reference_scene(name, **switches)
    ref = load_reference(reference_path(ref_dir, name), scene)
    ref_total, ref_total_c = ref["air"] + ref["surface"], ref["air_centroid"] + ref["surface_centroid"]

    conv = dict(zip(("airlight", "full"), air_and_full(renderer, scene, N_CONVERGED)))
    conv_c = dict(zip(("airlight", "full"), air_and_full(renderer, scene, N_CONVERGED, light_T="centroid")))
    fit_air = conv_c["airlight"] - ref["air_centroid"]
    fit_surf = (conv_c["full"] - conv_c["airlight"]) - ref["surface_centroid"]
    out = {"nodes": scene.nodes, "light_T": scene.light_T, "peak": scene.peak, "g": scene.g,
           "converged_air": share(conv["airlight"] - ref["air"], ref["air"]),
           "converged_total": share(conv["full"] - ref_total, ref_total),
           "phase_fit_air": share(fit_air, ref["air"]),
           "ltc_surface": share(fit_surf, ref_total),
           "light_T_air": share(conv["airlight"] - ref["air"] - fit_air, ref["air"]),
           "light_T_total": share(conv["full"] - ref_total - fit_air - fit_surf, ref_total),
           "centroid_T_vs_exact": share(ref_total_c - ref_total, ref_total), "N": {}}
    for N in Ns:
        air, full = air_and_full(renderer, scene, N)
        out["N"][str(N)] = {"air": share(air - ref["air"], ref["air"]), "total": share(full - ref_total, ref_total),
                            "quadrature_air": share(air - conv["airlight"], ref["air"]),
                            "quadrature_total": share(full - conv["full"], ref_total)}
    return out


BEFORE = {"nodes": "equiangular"}  # the node rule the table compares the default with


def smallest_N(by_N: dict, bound: float = 0.01) -> int | None:
    """The smallest N of `by_N` ({N: {'air', 'total'}}, as docs/accuracy.json records them) whose
    whole image and air-light alone are both within `bound` (rel. RMSE): a shipped scene's
    render.N (issue 24). The air-light counts on its own because on scenes whose surfaces are
    bright a whole-image figure within 1% hides a 3-7% air-light error at N = 4."""
    ok = [int(n) for n, f in by_N.items() if max(f["air"], f["total"]) <= bound]
    return min(ok, default=None)


def errors_at(renderer, name: str, ref_dir, Ns, **switches) -> dict:
    """{N: {'air', 'total'}}: LTSD's rel. RMSE at each N with the given switches."""
    scene = reference_scene(name, **switches)
    ref = load_reference(reference_path(ref_dir, name), scene)
    out = {}
    for N in Ns:
        air, full = air_and_full(renderer, scene, N)
        out[str(N)] = {"air": rel_rmse(air, ref["air"]), "total": rel_rmse(full, ref["air"] + ref["surface"])}
    return out


def accuracy_table(renderer, names, ref_dir, Ns=NS, progress=print) -> dict:
    """Every scene's figures (measure) with the default switches and with BEFORE's node rule."""
    doc = {"generated_by": "ltsd accuracy --write", "metric": __doc__.split("\n\n")[1], "size": list(SIZE),
           "N_converged": N_CONVERGED, "defaults": dict(ACCURACY_DEFAULTS), "before": BEFORE, "paper": PAPER,
           "scenes": {}}
    for name in names:
        t = time.perf_counter()
        doc["scenes"][name] = {"after": measure(renderer, name, ref_dir, Ns),
                               "before": measure(renderer, name, ref_dir, Ns, **BEFORE),
                               "paper": errors_at(renderer, name, ref_dir, (8, 32), **PAPER)}
        if progress:
            a = doc["scenes"][name]["after"]["N"]
            progress(f"{name:18s} " + "  ".join(f"N={N}: {e['air']:.2%} / {e['total']:.2%}" for N, e in a.items())
                     + f"  ({time.perf_counter() - t:.0f} s)")
    return doc


def accuracy_markdown(doc) -> str:
    """The README's tables: rel. RMSE per scene and N (air-light / whole image), before and after;
    and the error split of the default switches."""
    Ns = list(next(iter(doc["scenes"].values()))["after"]["N"])
    before = doc["before"]["nodes"]
    head = "| scene | g | " + " | ".join(f"N = {N}" for N in Ns) + " |"
    lines = [f"Air-light / whole image, rel. RMSE; `{doc['defaults']['nodes']}` nodes (the default), "
             f"in brackets `{before}` (before):", "", head, "|---|---|" + "---|" * len(Ns)]
    for name, e in doc["scenes"].items():
        cells = [f"{e['after']['N'][N]['air']:.2%} / {e['after']['N'][N]['total']:.2%} "
                 f"({e['before']['N'][N]['air']:.1%} / {e['before']['N'][N]['total']:.1%})" for N in Ns]
        lines.append(f"| {name} | {e['after']['g']:g} | " + " | ".join(cells) + " |")
    lines += ["", "The paper's switches (`" + " ".join(f"{k}={v}" for k, v in doc["paper"].items()) + "`) against the "
              "defaults, whole image:", "", "| scene | paper N = 8 | paper N = 32 | defaults N = 8 | defaults N = 32 |",
              "|---|---|---|---|---|"]
    for name, e in doc["scenes"].items():
        p, a = e["paper"], e["after"]["N"]
        lines.append(f"| {name} | {p['8']['total']:.2%} | {p['32']['total']:.2%} | {a['8']['total']:.2%} | "
                     f"{a['32']['total']:.2%} |")
    lines += ["", "Error split, default switches (rel. RMSE of each part; quadrature at N = 8 and 16):", "",
              "| scene | quadrature N=8 air / all | N=16 air / all | phase fit (air) | LTC (surfaces) | T(A) air / all "
              "| centroid T(A) vs exact | N=1024 air / all |",
              "|---|---|---|---|---|---|---|---|"]
    for name, e in doc["scenes"].items():
        a = e["after"]
        q8, q16 = a["N"].get("8"), a["N"].get("16")
        fmt = lambda q: "—" if q is None else f"{q['quadrature_air']:.2%} / {q['quadrature_total']:.2%}"  # noqa: E731
        lines.append(f"| {name} | {fmt(q8)} | {fmt(q16)} | {a['phase_fit_air']:.2%} | {a['ltc_surface']:.2%} | "
                     f"{a['light_T_air']:.2%} / {a['light_T_total']:.2%} | {a['centroid_T_vs_exact']:.1%} | "
                     f"{a['converged_air']:.2%} / {a['converged_total']:.2%} |")
    return "\n".join(lines)


def write_mc_reference(renderer, name: str, mc_dir, spp=MC["spp"], batches=MC["batches"], shadows: bool = False) -> None:
    """The converged MC image of the references' quantity (exact transmittance; shadow rays with
    `shadows`) with its per-pixel luminance standard error, for mc_block_z."""
    scene = reference_scene(name)
    mean, se_y, _ = converged_reference(renderer, scene, MCSettings(shadows=shadows), spp, batches, use_cache=False)
    path = Path(mc_dir) / f"{name}.npz"
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, lambda p: np.savez_compressed(open(p, "wb"), mean=mean, se_y=se_y, spp=spp, batches=batches,
                                                     scene_hash=reference_hash(scene, shadows)))


def mc_block_z(name: str, ref_dir, mc_dir, block=(6, 8), shadows: bool = False) -> np.ndarray:
    """z-scores of the deterministic reference against the converged MC image (write_mc_reference)
    per block of pixels: (mean difference) / (its standard error), luminance."""
    scene = reference_scene(name)
    ref = load_reference(reference_path(ref_dir, name), scene, shadows)
    with np.load(Path(mc_dir) / f"{name}.npz") as z:
        if str(z["scene_hash"]) != reference_hash(scene, shadows):
            raise UserError(f"{mc_dir}/{name}.npz: rendered for another version of the scene; "
                            f"`ltsd ground-truth --mc{' --shadows' if shadows else ''}`")
        mc, se = z["mean"].astype(np.float64) @ LUMA, z["se_y"].astype(np.float64)
    return block_z((ref["air"] + ref["surface"]) @ LUMA, mc, se, block)


def block_z(det, mc, se, block=(6, 8)) -> np.ndarray:
    """z-scores of a deterministic luminance image det (H, W) against an MC one with its per-pixel
    standard error se, per block of pixels: (mean difference) / (its standard error)."""
    bh, bw = block
    H, W = det.shape[0] // bh * bh, det.shape[1] // bw * bw

    def blocks(a):
        return a[:H, :W].reshape(H // bh, bh, W // bw, bw)

    diff = blocks(det - mc).mean((1, 3))
    s = np.sqrt(blocks(se ** 2).sum((1, 3))) / (bh * bw)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(s > 0, diff / s, np.where(diff == 0, 0.0, np.inf))
