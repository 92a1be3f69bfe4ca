"""What an untaken branch costs on this GL driver: the control-flow part of SPEC §9's cost model.

    python -m ltsd.studies.branch_costs

Each case is a compute shader (local_size_x = 64, 2^18 invocations) around one block of work,
32 atan(sin, cos) in a row, that no invocation needs (its condition is false on every lane, but
the compiler cannot know it), timed against the same block run unconditionally. Measured on
llvmpipe (Mesa 22.3, 2026-12-23; docs/performance.md): no block is skipped, in a loop or not;
it runs masked whether or not a lane takes it, and a loop of no trips runs its body once. A loop
ends after the first trip on which no lane is left, so it costs the most trips that any lane of
the SIMD group makes, and at least one. The shadowed pass is shaped by this: the occluder code
runs in loops of its own whose trips are the nodes that a candidate may shadow (airlight.glsl),
not in the loop over every node.
"""

from __future__ import annotations

import argparse

import moderngl

from ltsd.gpu.context import create_context
from ltsd.studies.bench_worker import best_run_s, calibration_ns

WORK = " ".join(f"acc += atan(sin(acc + {k}.0), cos(1.1 * acc + {k}.0));" for k in range(32))  # straight-line
NEVER = "int(gl_GlobalInvocationID.x) < u_zero"  # false on every lane; u_zero = 0 at run time
OUTER = 64  # trips of the loop around the block, where there is one

# name -> (shader body, how many times the block runs if nothing is skipped)
CASES = {
    "the block, always": (WORK, 1),
    "if, outside loops": (f"if ({NEVER}) {{ {WORK} }}", 1),
    f"{OUTER} trips, no block": (f"for (int j = 0; j < {OUTER} + u_zero; ++j) acc += 0.5 * sin(acc);", 0),
    f"{OUTER} trips, the block always": (f"for (int j = 0; j < {OUTER} + u_zero; ++j) {{ acc += 0.5 * sin(acc); {WORK} }}",
                                         OUTER),
    f"{OUTER} trips, if around the block": (
        f"for (int j = 0; j < {OUTER} + u_zero; ++j) {{ acc += 0.5 * sin(acc); if ({NEVER}) {{ {WORK} }} }}", OUTER),
    f"{OUTER} trips, a loop of 0 trips": (
        f"for (int j = 0; j < {OUTER} + u_zero; ++j) {{ acc += 0.5 * sin(acc); for (int i = 0; i < u_zero; ++i) {{ {WORK} }} }}",
        OUTER),
}

SOURCE = """#version 430
layout(local_size_x = 64) in;
layout(std430, binding = 0) buffer Out { float out_v[]; };
uniform int u_zero;
void main() {
    float acc = 0.001 * float(gl_GlobalInvocationID.x);
    BODY
    out_v[gl_GlobalInvocationID.x] = acc;
}
"""


def case_ms(ctx: moderngl.Context, body: str, rounds: int = 3) -> float:
    """Best of `rounds` runs of the case's kernel, in ms (one warm-up run first)."""
    cs = ctx.compute_shader(SOURCE.replace("BODY", body))
    if "u_zero" in cs:
        cs["u_zero"] = 0
    best = best_run_s(ctx, cs, 2 ** 18 // 64, rounds)
    cs.release()
    return 1000 * best


def main(argv=None) -> int:
    argparse.ArgumentParser(prog="python -m ltsd.studies.branch_costs", description=__doc__.split("\n")[0]).parse_args(argv)
    ctx = create_context()
    unit = calibration_ns(ctx)  # SPEC §9's kernel unit, in this process
    print(f"{ctx.info['GL_RENDERER']}; each block: 32 x atan(sin, cos) per invocation, 2^18 invocations; "
          f"kernel unit {unit:.2f} ns")
    buf = ctx.buffer(reserve=4 * 2 ** 18)  # after calibration_ns, which binds its own buffer to 0
    buf.bind_to_storage_buffer(0)
    ms = {name: case_ms(ctx, body) for name, (body, _) in CASES.items()}
    block = ms["the block, always"]
    base = ms[f"{OUTER} trips, no block"]
    for name, (_, times) in CASES.items():
        extra = ms[name] - (base if f"{OUTER} trips" in name else 0.0)
        runs = extra / block
        units = ms[name] * 1e6 / (unit * 2 ** 18)  # per invocation
        print(f"  {name:32s} {ms[name]:9.1f} ms = {units:7.1f} units per invocation; "
              f"the block ran {runs:6.2f} times of {times}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
