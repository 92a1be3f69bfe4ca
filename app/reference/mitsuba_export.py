"""Export a scene for Mitsuba 3 (cross-check of the Monte Carlo reference, SPEC §6) and render
it with Mitsuba when the package is available.

What is written (one folder: scene.xml + one OBJ per light side):
- integrator `volpath` with max_depth = 2: single scattering + direct surface lighting;
- the homogeneous medium: sigma_t = sigma_s + sigma_a, albedo = sigma_s / sigma_t (RGB), `hg`
  phase with g unchanged (Mitsuba's g > 0 is forward, as SPEC §2);
- the medium's extent: an unbounded medium becomes a null-BSDF sphere of radius max_distance
  around the camera (rays that hit nothing stop integrating there, as in the renderer; rays
  hitting surfaces beyond that distance — near the horizon — see no medium past it, where the
  renderer integrates to the hit); a bounded one the null-BSDF box, its interior the medium;
  the camera's medium is set when the camera is inside it;
- lights: area emitters on OBJ meshes (fan triangles, counter-clockwise = emitting side; a
  two-sided light gets a second, reversed mesh) with a black BSDF;
- surfaces: two-sided diffuse with the material's albedo only (`diffuse_only`; Mitsuba has no
  "diffuse + Schlick-GGX" sum BSDF), so compare with render_mc(..., diffuse_only=True);
- pinhole camera (vertical fov, near clip 1e-4 — the 1 cm default would cut every ray's start),
  box pixel filter: compare with render_mc(..., pixel_filter="box").
Mitsuba always traces shadows: compare with render_mc(..., shadows=True).

`python app/mitsuba_export.py render SCENE.xml OUT.npy SPP` renders with whatever Python runs it
(it needs only numpy and mitsuba, not this package).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np


def _v(x) -> str:
    return ", ".join(f"{float(c):.9g}" for c in x)


def _matrix(M) -> str:
    return " ".join(f"{float(c):.9g}" for c in np.asarray(M).ravel())


def _affine(cols, t) -> np.ndarray:
    M = np.eye(4)
    M[:3, :3] = np.stack(cols, axis=1)
    M[:3, 3] = t
    return M


def _frame(n):
    n = np.asarray(n, float) / np.linalg.norm(n)
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(a, n)
    u /= np.linalg.norm(u)
    return u, np.cross(n, u), n


def _write_obj(path: Path, V, reverse=False):
    V = np.asarray(V)[::-1] if reverse else np.asarray(V)
    lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in V]
    lines += [f"f 1 {k + 1} {k + 2}" for k in range(1, len(V) - 1)]
    path.write_text("\n".join(lines) + "\n")


def camera_in_medium(scene) -> bool:
    m = scene.medium
    p = scene.camera.position
    return (not m.bounded) or bool(np.all(p >= m.box_min) and np.all(p <= m.box_max))


def export_scene(scene, folder, *, spp: int = 256, diffuse_only: bool = True) -> Path:
    """Write folder/scene.xml (+ light OBJs); returns the XML path."""
    if not diffuse_only:
        raise ValueError("only diffuse surfaces can be exported (Mitsuba has no diffuse + Schlick-GGX sum BSDF)")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    m = scene.medium
    st = m.sigma_t
    albedo = np.where(st > 0, m.sigma_s / np.where(st > 0, st, 1.0), 0.0)
    cam = scene.camera
    inside = camera_in_medium(scene)
    ext = '<ref name="exterior" id="fog"/>'

    def obj_medium(center) -> str:
        if not m.bounded:
            return ext
        return ext if np.all(center >= m.box_min) and np.all(center <= m.box_max) else ""

    X = ['<scene version="3.0.0">',
         '  <integrator type="volpath"><integer name="max_depth" value="2"/></integrator>',
         '  <medium type="homogeneous" id="fog">',
         f'    <rgb name="albedo" value="{_v(albedo)}"/>',
         f'    <rgb name="sigma_t" value="{_v(st)}"/>',
         f'    <phase type="hg"><float name="g" value="{m.g:.9g}"/></phase>',
         '  </medium>',
         '  <sensor type="perspective">',
         f'    <float name="fov" value="{cam.fov:.9g}"/>',
         '    <string name="fov_axis" value="y"/>',
         '    <float name="near_clip" value="0.0001"/>',
         '    <float name="far_clip" value="100000"/>',
         f'    <transform name="to_world"><lookat origin="{_v(cam.position)}" target="{_v(cam.look_at)}" up="{_v(cam.up)}"/></transform>',
         '    <ref id="fog"/>' if inside else '',
         f'    <sampler type="independent"><integer name="sample_count" value="{int(spp)}"/></sampler>',
         '    <film type="hdrfilm">',
         f'      <integer name="width" value="{scene.width}"/><integer name="height" value="{scene.height}"/>',
         '      <rfilter type="box"/><string name="pixel_format" value="rgb"/>',
         '    </film>',
         '  </sensor>']
    if m.bounded:
        c, h = 0.5 * (m.box_min + m.box_max), 0.5 * (m.box_max - m.box_min)
        M = _affine([np.array([h[0], 0, 0]), np.array([0, h[1], 0]), np.array([0, 0, h[2]])], c)
        X.append(f'  <shape type="cube"><transform name="to_world"><matrix value="{_matrix(M)}"/></transform>'
                 f'<bsdf type="null"/><ref name="interior" id="fog"/></shape>')
    else:
        X.append(f'  <shape type="sphere"><point name="center" value="{_v(cam.position)}"/>'
                 f'<float name="radius" value="{m.max_distance:.9g}"/><bsdf type="null"/><ref name="interior" id="fog"/></shape>')
    for i, light in enumerate(scene.lights):
        sides = [False, True] if light.two_sided else [False]
        for rev in sides:
            name = f"light{i}{'_back' if rev else ''}.obj"
            _write_obj(folder / name, light.vertices, reverse=rev)
            X.append(f'  <shape type="obj"><string name="filename" value="{name}"/><boolean name="face_normals" value="true"/>'
                     f'<emitter type="area"><rgb name="radiance" value="{_v(light.radiance)}"/></emitter>'
                     f'<bsdf type="diffuse"><rgb name="reflectance" value="0, 0, 0"/></bsdf>{obj_medium(light.centroid)}</shape>')
    for obj in scene.objects:
        p, mat = obj.params, obj.material
        bsdf = f'<bsdf type="twosided"><bsdf type="diffuse"><rgb name="reflectance" value="{_v(mat.albedo)}"/></bsdf></bsdf>'
        if obj.type == "sphere":
            X.append(f'  <shape type="sphere"><point name="center" value="{_v(p["center"])}"/>'
                     f'<float name="radius" value="{p["radius"]:.9g}"/>{bsdf}{obj_medium(p["center"])}</shape>')
            continue
        if obj.type == "plane":
            u, v, n = _frame(p["normal"])
            S = 10.0 * m.max_distance + 10.0 * float(np.linalg.norm(cam.position))
            c = p["normal"] * p["offset"]
            M, kind, centre = _affine([S * u, S * v, n], c), "rectangle", cam.position
        elif obj.type == "rectangle":
            n = np.cross(p["u"], p["v"])
            M, kind, centre = _affine([p["u"], p["v"], n / np.linalg.norm(n)], p["center"]), "rectangle", p["center"]
        else:  # box
            A = p["axes"]
            M, kind, centre = _affine([A[0], A[1], A[2]], p["center"]), "cube", p["center"]
        X.append(f'  <shape type="{kind}"><transform name="to_world"><matrix value="{_matrix(M)}"/></transform>'
                 f'{bsdf}{obj_medium(centre)}</shape>')
    X.append("</scene>")
    path = folder / "scene.xml"
    path.write_text("\n".join(x for x in X if x) + "\n")
    return path


def have_mitsuba() -> bool:
    import importlib.util

    return importlib.util.find_spec("mitsuba") is not None


def render_mitsuba(xml, spp: int, seed: int = 0, variant: str = "scalar_rgb") -> np.ndarray:
    """(H, W, 3) float32 from Mitsuba 3 (needs the `mitsuba` package in this interpreter)."""
    import mitsuba as mi

    mi.set_variant(variant)
    scene = mi.load_file(str(xml))
    img = mi.render(scene, spp=int(spp), seed=int(seed))
    return np.asarray(img, dtype=np.float32)[..., :3]


def render_mitsuba_subprocess(python, xml, spp: int, out_npy, seed: int = 0, timeout=600) -> np.ndarray:
    """Run render_mitsuba in another interpreter (one that has mitsuba) through this file."""
    import subprocess

    subprocess.run([str(python), __file__, "render", str(xml), str(out_npy), str(int(spp)), str(int(seed))],
                   check=True, timeout=timeout, cwd=str(Path(xml).parent))
    return np.load(out_npy)


if __name__ == "__main__":  # python mitsuba_export.py render SCENE.xml OUT.npy SPP [SEED]
    if len(sys.argv) < 5 or sys.argv[1] != "render":
        sys.exit("usage: mitsuba_export.py render SCENE.xml OUT.npy SPP [SEED]")
    img = render_mitsuba(sys.argv[2], int(sys.argv[4]), int(sys.argv[5]) if len(sys.argv) > 5 else 0)
    np.save(sys.argv[3], img)
