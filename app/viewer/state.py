"""The viewer's editable state, without any window or GL: a working copy of the scene's TOML
data (`raw`) that every control edits, re-validated into a Scene after each change.

Everything the viewer can change is a change to `raw`, so "save" writes exactly the scene that
is on screen, and `ltsd render SAVED.toml` renders it. Camera moves (orbit, pan, dolly, fly),
light transforms (position, rotation, size) and the medium's two spellings (sigma_s RGB, or
colour x density) are computed here; tests/viewer/test_viewer.py checks them without a display.
"""

from __future__ import annotations

import copy
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ltsd.image import atomic_write
from ltsd.scene import SHORTHANDS, load_scene, parse_scene, resolve_scene_path, Scene, SceneError, set_dotted
from ltsd.scene.geometry import euler_matrix


# tomli_w writes every array one item per line; put arrays of plain numbers back on one line
_NUM_ARRAY = re.compile(r"\[\n(?:[ ]+[-+0-9.eEinfa]+,\n)+[ ]*\]")


def plain(x):
    """numpy scalars/arrays -> Python floats/ints/lists (for TOML and for imgui)."""
    if isinstance(x, np.ndarray):
        return [plain(v) for v in x.tolist()]
    if isinstance(x, (list, tuple)):
        return [plain(v) for v in x]
    if isinstance(x, dict):
        return {k: plain(v) for k, v in x.items()}
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.floating):
        return float(x)
    return x


def as_rgb(x, default=1.0) -> list[float]:
    """A TOML colour value (one number or [r, g, b]) as three floats."""
    if x is None:
        x = default
    if isinstance(x, (int, float)) and not isinstance(x, bool):
        return [float(x)] * 3
    return [float(v) for v in x]


@dataclass
class LightEdit:
    """Viewer-side transform of one light relative to its geometry in the file.

    rect lights: position = centre, size = [w, h], rotation = Euler degrees applied to the
    file's orientation. Polygon lights: position = centroid, size = [s, s] uniform scale,
    rotation about the centroid. The file's values are written back untouched while a
    component is unchanged, so an unedited light saves exactly as it was read."""

    kind: str                     # "rect" | "vertices"
    base_position: np.ndarray
    base_size: np.ndarray
    base_normal: np.ndarray       # rect: the parsed frame (normal, up)
    base_up: np.ndarray
    base_vertices: np.ndarray | None = None
    position: np.ndarray = None
    size: np.ndarray = None
    rotation: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self):
        self.position = np.array(self.base_position, float) if self.position is None else self.position
        self.size = np.array(self.base_size, float) if self.size is None else self.size

    @classmethod
    def from_raw(cls, d: dict, light) -> "LightEdit":
        V = light.vertices
        if "rect" in d:
            r = d["rect"]
            up = V[3] - V[0]
            return cls("rect", np.array(r["center"], float), np.array(r["size"], float),
                       light.normal.copy(), up / np.linalg.norm(up))
        P = np.array(d["vertices"], float)
        return cls("vertices", P.mean(axis=0), np.ones(2), light.normal.copy(), np.zeros(3), base_vertices=P)

    @property
    def rotated(self) -> bool:
        return bool(np.any(self.rotation != 0.0))

    def write(self, d: dict, file_d: dict) -> None:
        """Write this transform into the light's raw table `d` (file_d: the table as read)."""
        R = euler_matrix(self.rotation)
        if self.kind == "rect":
            r = d.setdefault("rect", {})
            f = file_d["rect"]
            r["center"] = copy.deepcopy(f["center"]) if np.array_equal(self.position, self.base_position) else plain(self.position)
            r["size"] = copy.deepcopy(f["size"]) if np.array_equal(self.size, self.base_size) else plain(self.size)
            if self.rotated:
                r["normal"], r["up"] = plain(R @ self.base_normal), plain(R @ self.base_up)
            else:
                r["normal"] = copy.deepcopy(f["normal"])
                if "up" in f:
                    r["up"] = copy.deepcopy(f["up"])
                else:
                    r.pop("up", None)
            return
        if (np.array_equal(self.position, self.base_position) and not self.rotated and self.size[0] == 1.0):
            d["vertices"] = copy.deepcopy(file_d["vertices"])
            return
        c = self.base_vertices.mean(axis=0)
        P = self.position + float(self.size[0]) * (self.base_vertices - c) @ R.T
        d["vertices"] = plain(P)


class ViewerState:
    """The scene being viewed and edited. `scene` is always a valid Scene (the last one that
    validated); `error` holds the message of an edit that did not validate, else None."""

    def __init__(self, scene=None):
        self.path = resolve_scene_path(scene)
        self.version = 0  # bumped whenever `scene` changes
        self.reload()

    # ------------------------------------------------------------------ loading / saving
    def reload(self) -> None:
        """Re-read the scene file from disk; discards all edits."""
        s = load_scene(self.path)
        self.source = s.source
        self.file_raw = copy.deepcopy(s.raw)
        self.raw = copy.deepcopy(s.raw)
        self.scene: Scene = s
        self.error: str | None = None
        self.lights = [LightEdit.from_raw(d, l) for d, l in zip(self.file_raw["lights"], s.lights)]
        self.version += 1

    def apply(self) -> bool:
        """Re-validate `raw`; on success `scene` becomes it, else `error` says why."""
        try:
            s = parse_scene(copy.deepcopy(self.raw), self.source)
        except SceneError as exc:
            self.error = str(exc)
            return False
        self.error = None
        if s.raw != self.scene.raw:
            self.scene = s
            self.version += 1
        return True

    def set(self, key: str, value) -> bool:
        """Set a dotted TOML key ('medium.g', 'lights.0.intensity') or a shorthand (g, N, ...)."""
        set_dotted(self.raw, SHORTHANDS.get(key, key), plain(value), self.source)
        return self.apply()

    def get(self, key: str, default=None):
        node = self.raw
        for p in SHORTHANDS.get(key, key).split("."):
            try:
                node = node[int(p)] if isinstance(node, list) else node[p]
            except (KeyError, IndexError, ValueError):
                return default
        return node

    def toml_text(self) -> str:
        import tomli_w

        head = f"# Saved by `ltsd view` from {self.source}\n"
        text = tomli_w.dumps(plain(self.scene.raw))
        return head + _NUM_ARRAY.sub(lambda m: "[" + ", ".join(m.group(0)[1:-1].split()).replace(",,", ",").rstrip(",") + "]", text)

    def save(self, path) -> Path:
        """Write the current (valid) scene as TOML; `ltsd render PATH` renders what is on screen."""
        text = self.toml_text()
        return atomic_write(path, lambda p: Path(p).write_text(text, encoding="utf-8"))

    # ------------------------------------------------------------------ medium
    @property
    def sigma_s_form(self) -> str:
        m = self.raw.get("medium", {})
        return "density" if ("density" in m or "color" in m) else "rgb"

    def set_sigma_s_rgb(self, rgb) -> bool:
        m = self.raw.setdefault("medium", {})
        m.pop("color", None)
        m.pop("density", None)
        m["sigma_s"] = plain(list(rgb))
        return self.apply()

    def set_sigma_s_density(self, colour, density) -> bool:
        m = self.raw.setdefault("medium", {})
        m.pop("sigma_s", None)
        m["color"], m["density"] = plain(list(colour)), float(density)
        return self.apply()

    def medium_colour_density(self) -> tuple[list[float], float]:
        m = self.raw.get("medium", {})
        if self.sigma_s_form == "density":
            return as_rgb(m.get("color")), float(m.get("density", 0.0))
        s = self.scene.medium.sigma_s
        d = float(s.max())
        return ([float(v) / d for v in s] if d > 0 else [1.0, 1.0, 1.0]), d

    # ------------------------------------------------------------------ lights
    def light_transform(self, i: int, position=None, rotation=None, size=None) -> bool:
        e = self.lights[i]
        if position is not None:
            e.position = np.array(position, float)
        if rotation is not None:
            e.rotation = np.array(rotation, float)
        if size is not None:
            s = np.array(size, float).reshape(-1)
            e.size = np.array([s[0], s[0]]) if e.kind == "vertices" else s
        e.write(self.raw["lights"][i], self.file_raw["lights"][i])
        return self.apply()

    # ------------------------------------------------------------------ materials
    def materials(self) -> list[tuple[str, str]]:
        """(label, dotted key of a material table) for every editable material."""
        out = [(f"material '{k}'", f"materials.{k}") for k in self.raw.get("materials", {})]
        for i, o in enumerate(self.raw.get("objects", [])):
            if not isinstance(o.get("material"), str):
                out.append((f"object {i} ({o.get('type', '?')})", f"objects.{i}.material"))
        return out

    def material_values(self, key: str) -> tuple[list[float], float]:
        m = self.get(key, {}) or {}
        return as_rgb(m.get("albedo", 0.5)), float(m.get("roughness", 0.5))

    # ------------------------------------------------------------------ camera
    def _cam(self):
        c = self.scene.camera
        return c.position.copy(), c.look_at.copy(), c.up.copy(), c.fov

    def _set_cam(self, pos, at) -> bool:
        cam = self.raw["camera"]
        cam["position"], cam["look_at"] = plain(pos), plain(at)
        return self.apply()

    def orbit(self, yaw_deg: float, pitch_deg: float) -> bool:
        """Rotate the camera about its look-at point: yaw about `up`, pitch about the camera's
        right axis, keeping the distance; pitch stops 2 degrees short of the poles."""
        pos, at, up, _ = self._cam()
        off = pos - at
        dist = np.linalg.norm(off)
        # yaw about up (Rodrigues)
        off = _rotate(off, up, math.radians(-yaw_deg))
        right = np.cross(-off, up)
        right /= np.linalg.norm(right)
        elev = math.degrees(math.acos(np.clip(np.dot(off / dist, up), -1.0, 1.0)))  # angle from up
        new_elev = float(np.clip(elev + pitch_deg, 2.0, 178.0))
        off = _rotate(off, right, math.radians(new_elev - elev))  # about right: + moves down
        off *= dist / np.linalg.norm(off)
        return self._set_cam(at + off, at)

    def pan(self, dx: float, dy: float) -> bool:
        """Move camera and look-at sideways; dx, dy in fractions of the image height."""
        pos, at, up, fov = self._cam()
        r, u, _f = self.scene.camera.basis()
        scale = 2.0 * np.linalg.norm(at - pos) * math.tan(math.radians(fov) / 2)
        shift = (-dx * r + dy * u) * scale
        return self._set_cam(pos + shift, at + shift)

    def dolly(self, steps: float) -> bool:
        """Move toward the look-at point (steps > 0) by 10% of the distance per step."""
        pos, at, _, _ = self._cam()
        off = (pos - at) * (0.9 ** steps)
        if np.linalg.norm(off) < 1e-3:
            return False
        return self._set_cam(at + off, at)

    def fly(self, forward: float, right: float, upward: float) -> bool:
        """Move camera and look-at together, in scene units along the view axes."""
        pos, at, up, _ = self._cam()
        r, _, f = self.scene.camera.basis()
        shift = forward * f + right * r + upward * up
        return self._set_cam(pos + shift, at + shift)

    def reset_view(self) -> bool:
        self.raw["camera"] = copy.deepcopy(self.file_raw["camera"])
        return self.apply()

    @property
    def view_distance(self) -> float:
        c = self.scene.camera
        return float(np.linalg.norm(c.look_at - c.position))


def _rotate(v, axis, angle):
    k = axis / np.linalg.norm(axis)
    return v * math.cos(angle) + np.cross(k, v) * math.sin(angle) + k * np.dot(k, v) * (1 - math.cos(angle))
