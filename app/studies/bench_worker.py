"""The timing worker of `ltsd bench --against REV` (ltsd.studies.performance.against starts one
on this checkout and one on REV's exported package), and the kernel unit it calibrates by (SPEC §9).

It is run by path with REV's package first on sys.path, so it imports nothing of this checkout's
but `ltsd` itself: what REV's package provides (load_scene, its renderer).
"""

from __future__ import annotations

import importlib
import json
import sys
import time
from pathlib import Path

import numpy as np

import ltsd

# SPEC §9, verbatim in its shape: straight-line solid angle of the unit quad, two
# Van Oosterom-Strackee triangles, four plain vec3 variables.
CALIBRATION_KERNEL = """
#version 430
layout(local_size_x = 64) in;
layout(std430, binding = 0) buffer Out { float outv[]; };
uniform vec3 u_V[4];
uniform int u_iters;
float tri(vec3 a, vec3 b, vec3 c) {
  float la = length(a), lb = length(b), lc = length(c);
  float num = dot(a, cross(b, c));
  float den = la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la;
  return 2.0 * atan(num, den);
}
void main() {
  uint i = gl_GlobalInvocationID.x;
  vec3 o = vec3(float(i % 97u) * 0.01, float(i % 89u) * 0.01, -1.0);
  float acc = 0.0;
  for (int it = 0; it < u_iters; ++it) {
    vec3 sh = o + vec3(0.0, 0.0, 0.001 * float(it));
    vec3 a = u_V[0] - sh, b = u_V[1] - sh, c = u_V[2] - sh, d = u_V[3] - sh;
    acc += tri(a, b, c) + tri(a, c, d);
  }
  outv[i] = acc;
}
"""
CALIBRATION_INVOCATIONS = 1 << 18
CALIBRATION_ITERS = 16


def calibration_ns(ctx, runs: int = 3) -> float:
    """Cost of one kernel unit (one quad solid angle) in ns: best of `runs`, after a warm-up."""
    quad = np.array([[-.5, -.5, 0], [.5, -.5, 0], [.5, .5, 0], [-.5, .5, 0]], "f4")
    buf = ctx.buffer(reserve=4 * CALIBRATION_INVOCATIONS)
    buf.bind_to_storage_buffer(0)
    cs = ctx.compute_shader(CALIBRATION_KERNEL)
    cs["u_V"].write(quad.tobytes())
    cs["u_iters"] = CALIBRATION_ITERS
    best = best_run_s(ctx, cs, CALIBRATION_INVOCATIONS // 64, runs)
    cs.release()
    buf.release()
    return best / (CALIBRATION_INVOCATIONS * CALIBRATION_ITERS) * 1e9


def best_run_s(ctx, cs, groups: int, runs: int) -> float:
    """Seconds of the best of `runs` dispatches of compute shader `cs` (after one warm-up)."""
    cs.run(groups)
    ctx.finish()
    best = float("inf")
    for _ in range(runs):
        t = time.perf_counter()
        cs.run(groups)
        ctx.finish()
        best = min(best, time.perf_counter() - t)
    return best


def _median_ms(fn, frames: int) -> float:
    fn()  # warm-up: compilation, allocation
    times = []
    for _ in range(frames):
        t = time.perf_counter()
        fn()
        times.append(1000 * (time.perf_counter() - t))
    return float(np.median(times))


def worker() -> int:
    """Timing worker: one JSON request per stdin line, one JSON answer per stdout line.
    {"calibrate": true} -> {"unit_ns"}; {"scene", "width", "height", "N", "frames"[, "shadows"]} -> {"ms"}."""
    # the renderer of the revision this worker runs: ltsd.gpu.renderer since the package has
    # subpackages (issue 15), ltsd.renderer before; chosen by what that tree holds, since an
    # editable install's finder would otherwise map ltsd.gpu onto this checkout
    tree = Path(ltsd.__file__).parent
    r = importlib.import_module("ltsd.gpu.renderer" if (tree / "gpu").is_dir() else "ltsd.renderer").Renderer()
    print(json.dumps({"ready": True, "ltsd": str(Path(ltsd.__file__).parent)}), flush=True)
    for line in sys.stdin:
        req = json.loads(line)
        if req.get("calibrate"):
            out = {"unit_ns": calibration_ns(r.ctx)}  # this file's kernel, not REV's
        else:
            over = {k: req[k] for k in ("width", "height", "N", "shadows") if k in req}  # (shadows: revisions that have it)
            s = ltsd.load_scene(req["scene"]).with_overrides(**over)
            out = {"ms": _median_ms(lambda: r.render(s), req["frames"])}
        print(json.dumps(out), flush=True)
    return 0


if __name__ == "__ltsd_worker__":
    sys.path = [p for p in sys.path if p not in ("", ".")]
    sys.exit(worker())
