"""hp_visibility on the GPU at arbitrary world points, through ``glsl/shadow_probe.comp.glsl``, which
includes the renderer's very lookup: for tests, benchmarks and tools that check a map without a render.
"""

from __future__ import annotations

import numpy as np

from .. import gl
from . import raster
from .maps import ShadowMaps


def visibility(ctx, maps: ShadowMaps, light, P, is_hair: bool = True, size=None) -> np.ndarray:
    """(N,) float32 visibility of world points P (N, 3) from light (index or name); ``size``: each
    receiver's width in world units ((N,) or a number; the lookup filters over it), None: the point."""
    P = np.asarray(P, np.float32).reshape(-1, 3)
    n = len(P)
    if n == 0:
        return np.zeros(0, np.float32)
    prog = raster.compute_program(ctx, "shadow_probe.comp.glsl")
    pts = np.concatenate([P, np.full((n, 1), 1.0 if is_hair else 0.0, np.float32)], axis=1)
    src = ctx.buffer(pts.tobytes())
    dst = ctx.buffer(reserve=4 * n)
    sizes = ctx.buffer(np.broadcast_to(np.float32(0.0 if size is None else size), (n,)).astype(np.float32).tobytes())
    src.bind_to_storage_buffer(0)
    dst.bind_to_storage_buffer(1)
    sizes.bind_to_storage_buffer(2)
    maps.bind(prog, 0)
    gl.set_uniform(prog, "hp_probe_light", maps.index_of(light))
    gl.set_uniform(prog, "hp_probe_n", n)
    gl.run_compute(prog, n)
    ctx.memory_barrier()
    out = np.frombuffer(dst.read(), np.float32).copy()
    for b in (src, dst, sizes):
        b.release()
    return out
