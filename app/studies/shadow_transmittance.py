"""T(A) of a shadowed node: the whole light's, or the visible part's? (issue 23, SPEC §10)

The pass multiplies each node's visible LTSD integral by T(A) of the whole light (LTSD_LIGHT_T).
Taken over the visible part instead, the phase-weighted mean of T over exactly the directions
that reach the light would leave no transmittance error at all (the in-scatter integral of p T V
is that mean times the integral of p V). So what choosing the whole light can cost is measured
with the deterministic reference's quadrature (every light direction with its visibility and its
own T): per pixel, the shadowed air-light with T per direction (exact) against the same with T
replaced by its phase-weighted mean over the whole light (the whole light's T(A) at its best),
as rel. RMSE and as a fraction of the shadows ||whole - exact|| / ||unshadowed - exact||.

    python -m ltsd.studies.shadow_transmittance [SCENE ...] [--step K]
"""

from __future__ import annotations

import argparse

import numpy as np

from ltsd.maths import raycast as rc
from ltsd.maths.phase import hg
from ltsd.maths.polygon import local_frame
from ltsd.reference.deterministic import (Orders, ray_nodes, transmittance_toward_light,
                                          visibility_toward_light)
from ltsd.reference.polar_rule import polar_grade, polar_rule
from ltsd.maths.camera import camera_ray
from ltsd.studies.reference_accuracy import SHADOWED_SCENES, reference_scene


def inscatter_terms(scene, light, X, d, orders: Orders):
    """At the points X (K, 3): the integrals over the light of p T V (exact), of p V times the
    whole light's phase-weighted mean of T, and of p T (unshadowed): (3, K, 3)."""
    g = scene.medium.g
    F = local_frame(d if g >= 0.0 else -d)
    out = np.zeros((3, len(X), 3))
    ok = rc.light_reaches(light, X)
    if not ok.any():
        return out
    Xk = X[ok]
    omega_l, w = polar_rule((light.vertices[None] - Xk[:, None]) @ F.T, max(1.0 - abs(g), 1e-3), orders.phi_order,
                            orders.theta_order, polar_grade(orders.grade_levels, orders.phi_panels))
    pw = hg(omega_l[..., 2], abs(g)) * w
    omega = omega_l @ F
    V = visibility_toward_light(scene, light, Xk, omega, w != 0.0)
    T = np.broadcast_to(transmittance_toward_light(scene, light, Xk, omega, w != 0.0), (*pw.shape, 3))
    pT = np.einsum("km,kmc->kc", pw, T)
    mean_T = pT / np.maximum(pw.sum(1), 1e-300)[:, None]
    out[0, ok] = np.einsum("km,kmc->kc", pw * V, T)
    out[1, ok] = (pw * V).sum(1)[:, None] * mean_T
    out[2, ok] = pT
    return out


def airlight_terms(scene, px: int, py: int, orders: Orders = Orders()):
    """The pixel's air-light (3, 3): shadowed exact, shadowed with the whole light's T, unshadowed."""
    o, d = camera_ray(scene, scene.width, scene.height, px, py)
    h = rc.ray_cast(scene, o, d)
    t0, t1 = rc.medium_interval(scene, o, d, scene.medium.max_distance if h.kind == 0 else h.t)
    total = np.zeros((3, 3))
    if t1 <= t0:
        return total
    for light in scene.lights:
        t, wt = ray_nodes(light, o, d, t0, t1, orders)
        inner = inscatter_terms(scene, light, o + t[:, None] * d, d, orders)
        total += light.radiance * np.sum((wt[:, None] * np.exp(-np.outer(t - t0, scene.medium.sigma_t)))[None] * inner, 1)
    return scene.medium.sigma_s * total


def whole_light_transmittance_error(name: str, step: int = 4) -> dict:
    """Every step-th pixel of the scene's 96 x 54 reference view (both axes)."""
    scene = reference_scene(name)
    pix = [(x, y) for y in range(step // 2, scene.height, step) for x in range(step // 2, scene.width, step)]
    A = np.array([airlight_terms(scene, x, y) for x, y in pix])  # (pixels, 3, 3)
    exact, whole, bare = A[:, 0], A[:, 1], A[:, 2]
    shadows = np.linalg.norm(bare - exact)
    return {"scene": name, "pixels": len(pix),
            "rel_rmse": float(np.sqrt(np.mean((whole - exact) ** 2)) / np.sqrt(np.mean(exact ** 2))),
            "fraction": float(np.linalg.norm(whole - exact) / shadows) if shadows > 0 else float("nan"),
            "shadow_share": float(shadows / np.linalg.norm(exact))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ltsd.studies.shadow_transmittance", description=__doc__.split("\n")[0])
    ap.add_argument("scenes", nargs="*", default=list(SHADOWED_SCENES))
    ap.add_argument("--step", type=int, default=4, help="every step-th pixel in x and y (default 4)")
    args = ap.parse_args(argv)
    print("| scene | pixels | air-light shadows (share of the image's air-light) | whole-light T(A): rel. RMSE | fraction of the shadows |")
    print("|---|---|---|---|---|")
    for name in args.scenes:
        r = whole_light_transmittance_error(name, args.step)
        print(f"| {name} | {r['pixels']} | {r['shadow_share']:.1%} | {r['rel_rmse']:.3%} | {r['fraction']:.3f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
