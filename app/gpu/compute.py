"""Run a GLSL function over buffers of inputs in a compute shader (tests and tools only).

    out = run_kernel(ctx, '''
        void kernel(uint i) { OUT(y, i, 0) = hg(IN(x, i, 0), IN(x, i, 1)); }
    ''', inputs={"x": xs}, outputs={"y": 1}, includes=["phase.glsl"])

Inputs are (n, k) float32 arrays (or (n,) for k = 1); `IN(name, i, j)` reads item i, column
j; outputs are declared by column count and written with `OUT(name, i, j)`. `blocks` binds
uniform blocks by name (e.g. scene.glsl's SceneBlock: ltsd.scene.pack.pack_scene_block).
"""

from __future__ import annotations

import numpy as np

from ltsd.gpu.shaders import build_program, compose

LOCAL_SIZE = 64


def run_kernel(ctx, body: str, inputs: dict[str, np.ndarray], outputs: dict[str, int], *,
               includes=(), defines=None, blocks: dict[str, bytes] | None = None) -> dict[str, np.ndarray]:
    arrays = {k: np.ascontiguousarray(np.asarray(v, dtype=np.float32).reshape(len(v), -1))
              for k, v in inputs.items()}
    counts = {len(a) for a in arrays.values()}
    if len(counts) != 1:
        raise ValueError(f"all inputs need the same item count, got {sorted(counts)}")
    n = counts.pop()
    decl = []
    binding = 0
    for name, a in arrays.items():
        decl.append(f"layout(std430, binding={binding}) readonly buffer In_{name} {{ float in_{name}[]; }};")
        decl.append(f"const int K_in_{name} = {a.shape[1]};")
        binding += 1
    for name, k in outputs.items():
        decl.append(f"layout(std430, binding={binding}) writeonly buffer Out_{name} {{ float out_{name}[]; }};")
        decl.append(f"const int K_out_{name} = {k};")
        binding += 1
    main = "\n".join(
        [f"layout(local_size_x = {LOCAL_SIZE}) in;"]
        + [f'#include "{inc}"' for inc in includes]
        + decl
        + ["#define IN(name, i, j) in_##name[int(i) * K_in_##name + (j)]",
           "#define OUT(name, i, j) out_##name[int(i) * K_out_##name + (j)]",
           f"const uint N_ITEMS = {n}u;",
           body,
           "void main() { uint i = gl_GlobalInvocationID.x; if (i < N_ITEMS) kernel(i); }"]
    )
    prog = build_program(ctx, compute=compose(main, defines=defines, main_name="<kernel>"))
    buffers = []
    binding = 0
    for a in arrays.values():
        buf = ctx.buffer(a.tobytes() if a.size else b"\0\0\0\0")
        buf.bind_to_storage_buffer(binding)
        buffers.append(buf)
        binding += 1
    out_bufs = {}
    for name, k in outputs.items():
        buf = ctx.buffer(reserve=max(4, n * k * 4))
        buf.bind_to_storage_buffer(binding)
        out_bufs[name] = buf
        binding += 1
    for unit, (name, data) in enumerate((blocks or {}).items()):
        buf = ctx.buffer(data)
        buf.bind_to_uniform_block(unit)
        prog[name].binding = unit
        buffers.append(buf)
    prog.run(group_x=(n + LOCAL_SIZE - 1) // LOCAL_SIZE)
    ctx.finish()
    result = {name: np.frombuffer(buf.read(), dtype=np.float32)[: n * outputs[name]].reshape(n, outputs[name]).copy()
              for name, buf in out_bufs.items()}
    for buf in buffers + list(out_bufs.values()):
        buf.release()
    prog.release()
    return result
