"""Scene options shared by the commands: SCENE, --width ... --set key.path=value."""

from __future__ import annotations

import tomllib
from pathlib import Path

from ltsd.errors import UserError
from ltsd.scene import LIGHT_TRANSMITTANCE, NODES, PEAK_LOBES, load_scene, SceneError

# scene keys that have their own command-line option (add_scene_options)
SCENE_OPTIONS = ("width", "height", "N", "g", "exposure", "tone", "form", "mode", "nodes", "light_T", "peak",
                 "airlight_scale")


def parse_set(items) -> dict:
    """--set key.path=value (value parsed as a TOML value, else taken as a string)."""
    out = {}
    for item in items or []:
        if "=" not in item:
            raise UserError(f"--set {item!r}: expected key.path=value, e.g. --set medium.g=0.8")
        key, text = item.split("=", 1)
        try:
            value = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            value = text
        out[key.strip()] = value
    return out


def scene_from_args(args):
    overrides = parse_set(getattr(args, "set", None))
    for name in SCENE_OPTIONS:
        value = getattr(args, name, None)
        if value is not None:
            overrides[name] = value
    try:
        scene = load_scene(args.scene)
        return scene.with_overrides(**overrides) if overrides else scene
    except SceneError as exc:
        raise UserError(str(exc)) from None


def add_scene_options(p):
    p.add_argument("scene", nargs="?", default=None, help="scene file or shipped scene name (default: the default scene)")
    p.add_argument("--width", type=int)
    p.add_argument("--height", type=int)
    p.add_argument("--N", type=int, help="quadrature intervals along each ray")
    p.add_argument("--g", type=float, help="Henyey-Greenstein anisotropy")
    p.add_argument("--form", choices=("affine", "paper"), help="LTSD model form")
    p.add_argument("--mode", choices=("full", "airlight", "surface"))
    p.add_argument("--exposure", type=float, help="stops")
    p.add_argument("--tone", choices=("linear", "reinhard", "aces"))
    # accuracy switches (issue 10, docs/accuracy.md): render.nodes / render.light_T / render.peak
    p.add_argument("--nodes", choices=NODES, help="quadrature nodes along the ray: uniform trapezoid (the paper), "
                                                   "equiangular toward each light, mis (uniform + equiangular) or "
                                                   "gauss (Gauss-Legendre in the equiangular angle, cut where the "
                                                   "light switches on or off)")
    p.add_argument("--light-T", dest="light_T", choices=LIGHT_TRANSMITTANCE,
                   help="light transmittance T(A): to the centroid (the paper), along the mean direction, "
                        "or the fan rule over the light")
    p.add_argument("--peak", choices=PEAK_LOBES, help="LTC lobes on the HG peak side (affine form): one (the "
                                                       "shipped table) or two (ltsd_hg_peak2.npz, |g| >= 0.64)")
    p.add_argument("--airlight-scale", dest="airlight_scale", type=int, choices=(1, 2, 4),
                   help="air-light at 1/s resolution, upsampled by a depth-aware filter (render.airlight_scale; default 1)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override any scene key, e.g. --set medium.sigma_s=0.3")


def check_output_folder(p) -> Path:
    """The folder `p`, created; a UserError (exit 2) naming it if it cannot be (issue 22: `ltsd web
    -o /proc/x` and `export-tables -o /proc/x` ended in an internal error)."""
    path = Path(p)
    if path.exists() and not path.is_dir():
        raise UserError(f"{p}: is a file; give a folder to write into")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"{p}: cannot create this folder ({exc.strerror or exc})") from None
    return path
