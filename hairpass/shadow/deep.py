"""The deep shadow map (Lokovic & Veach 2000): build on the GPU, compress, store per texel.

1. Raster: every hair fragment seen from the light is appended to its texel's linked list with its
   depth, opacity and the mask of the texel's 16 samples it covers (``glsl/shadow_deep.frag.glsl``).
   The pool's size is checked after the pass: if fragments were dropped the pass runs again with a
   pool of the size counted; past ``MAX_FRAGMENT_BYTES`` the map is built in bands of rows (scissor).
2. Resolve (``glsl/shadow_resolve.comp.glsl``): per texel, the fragments in depth order give the
   box-prefiltered visibility V(z) of its 16 samples, the skin ends it at 0, and it is compressed to a
   piecewise-linear function within ``eps`` (the paper's §4).
3. Compact (``glsl/shadow_compact.comp.glsl``): the nodes of every texel, contiguous in one pool,
   found through (offset, count) per texel. Variable length: nothing is truncated.

Storage: ``index`` (res, res, 2) uint32 (offset, count) and ``pool`` (N,) uint32 nodes, each
``depth24 << 8 | value8`` with the depth quantised over the light's [zmin, zmax].
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from ..errors import RenderError
from . import raster
from .lightspace import LightFrame

log = logging.getLogger("hairpass.shadow")

MAX_FRAGMENT_BYTES = 1 << 30   # a pass's fragment pool at most (a band is split above it)
FRAGMENT_BYTES = 12            # next, depth, alpha16|mask16
BATCH = 16                     # fragments the resolve sorts at a time
VALUE_QUANTUM = 1.0 / 255.0
Z_QUANTUM = 1.0 / 16777215.0
END = 0xFFFFFFFF

# fragments counted at the last build, per (light name, resolution): the next frame's first guess
_last_count: dict = {}


@dataclass(frozen=True)
class DeepResult:
    """index: (res, res, 2) uint32 (offset into pool, node count); pool: (N,) uint32 nodes;
    fragments: hair fragments drawn; passes: raster passes run (1 unless the pool grew or split)."""

    index: np.ndarray
    pool: np.ndarray
    fragments: int
    passes: int


def decode(nodes: np.ndarray, frame: LightFrame) -> tuple[np.ndarray, np.ndarray]:
    """Nodes -> (depth world units float64, V float64)."""
    nodes = np.asarray(nodes, np.uint32)
    z = (nodes >> 8).astype(np.float64) * Z_QUANTUM * (frame.zmax - frame.zmin) + frame.zmin
    return z, (nodes & 255).astype(np.float64) * VALUE_QUANTUM


def internal_eps(eps: float) -> float:
    """The tolerance the compressor runs with, so that the rounded nodes stay within ``eps``."""
    return max(float(eps) - 0.5 * VALUE_QUANTUM, 0.0)


def build(ctx, geom: raster.Geometry, frame: LightFrame, eps: float, skin_tex=None, key=None) -> DeepResult:
    """The deep map of one light. ``skin_tex``: the skin's nearest-depth texture or None."""
    res = frame.resolution
    n_texels = res * res
    heads = ctx.buffer(reserve=n_texels * 4)
    counter = ctx.buffer(reserve=4)
    guess = _last_count.get(key, 2 * n_texels)
    cap_max = MAX_FRAGMENT_BYTES // FRAGMENT_BYTES
    capacity = int(min(max(guess * 1.1, 1 << 16), cap_max))
    frags = ctx.buffer(reserve=capacity * FRAGMENT_BYTES)
    bands = [(0, res)]
    index = np.zeros((res, res, 2), np.uint32)
    pools, total, n_frag, passes = [], 0, 0, 0
    try:
        while bands:
            y0, y1 = bands.pop(0)
            passes += 1
            count = _raster(ctx, geom, frame, heads, frags, counter, capacity, y0, y1)
            if count > capacity:
                if count <= cap_max:
                    capacity = int(min(count * 1.05 + 1024, cap_max))
                    frags.release()
                    frags = ctx.buffer(reserve=capacity * FRAGMENT_BYTES)
                    bands.insert(0, (y0, y1))
                elif y1 - y0 > 1:
                    mid = (y0 + y1) // 2
                    bands[:0] = [(y0, mid), (mid, y1)]
                else:
                    raise RenderError(f"deep shadow map: {count} fragments in one row of texels exceed the "
                                      f"pool's limit of {cap_max}; lower shadow_resolution or the hair count")
                continue
            n_frag += count
            band_index, band_pool = _resolve(ctx, heads, frags, count, skin_tex, frame, eps, y0, y1)
            band_index[..., 0] += np.uint32(total)
            index[y0:y1] = band_index
            pools.append(band_pool)
            total += len(band_pool)
            if total >= 1 << 32:
                raise RenderError("deep shadow map: more than 2^32 nodes; lower shadow_resolution")
    finally:
        for b in (heads, counter, frags):
            b.release()
    if key is not None:
        _last_count[key] = n_frag
    pool = np.concatenate(pools) if pools else np.zeros(0, np.uint32)
    return DeepResult(index, pool, n_frag, passes)


def _raster(ctx, geom, frame, heads, frags, counter, capacity, y0, y1) -> int:
    import moderngl

    res = frame.resolution
    heads.clear(chunk=b"\xff\xff\xff\xff")
    counter.clear()
    prog = raster.ribbon_program(ctx, "shadow_deep.frag.glsl")
    raster.set_frame(prog, frame)
    raster.set_uniform(prog, "hp_sm_dilate", raster.DILATE)
    raster.set_uniform(prog, "hp_sm_min_width", raster.MIN_WIDTH)
    raster.set_uniform(prog, "hp_sm_capacity", int(capacity))
    raster.set_uniform(prog, "hp_sm_ires", int(res))
    fbo = ctx.empty_framebuffer((res, res))
    fbo.use()
    fbo.scissor = (0, y0, res, y1 - y0)
    ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND | moderngl.CULL_FACE)
    heads.bind_to_storage_buffer(0)
    frags.bind_to_storage_buffer(1)
    counter.bind_to_storage_buffer(2)
    geom.draw_hair(prog)
    ctx.memory_barrier()
    fbo.scissor = None
    raster.release_framebuffer(ctx, fbo)
    return int(np.frombuffer(counter.read(), np.uint32)[0])


def _resolve(ctx, heads, frags, n_frag, skin_tex, frame, eps, y0, y1):
    res = frame.resolution
    n = (y1 - y0) * res
    alloc = ctx.buffer(reserve=4)
    alloc.clear()
    scratch = ctx.buffer(reserve=max(4 * (2 * n_frag + 3 * n), 4))
    counts = ctx.buffer(reserve=8 * n)
    prog = raster.compute_program(ctx, "shadow_resolve.comp.glsl", {"HP_SM_BATCH": BATCH})
    heads.bind_to_storage_buffer(0)
    frags.bind_to_storage_buffer(1)
    alloc.bind_to_storage_buffer(2)
    scratch.bind_to_storage_buffer(3)
    counts.bind_to_storage_buffer(4)
    dummy = None
    if skin_tex is None:
        dummy = ctx.texture((1, 1), 1, dtype="f4")
        dummy.use(0)
    else:
        skin_tex.use(0)
    for name, value in (("hp_sm_skin", 0), ("hp_sm_has_skin", int(skin_tex is not None)),
                        ("hp_sm_ires", res), ("hp_sm_row0", y0), ("hp_sm_rows", y1 - y0),
                        ("hp_sm_zmin", float(frame.zmin)), ("hp_sm_zscale", 1.0 / (frame.zmax - frame.zmin)),
                        ("hp_sm_eps", internal_eps(eps))):
        raster.set_uniform(prog, name, value)
    prog.run((n + 63) // 64)
    ctx.memory_barrier()
    c = np.frombuffer(counts.read(), np.uint32).reshape(n, 2)
    cnt = c[:, 1].astype(np.int64)
    off = np.zeros(n, np.int64)
    np.cumsum(cnt[:-1], out=off[1:])
    total = int(cnt.sum())
    pool = np.zeros(0, np.uint32)
    if total:
        offsets = ctx.buffer(off.astype(np.uint32).tobytes())
        pool_buf = ctx.buffer(reserve=4 * total)
        comp = raster.compute_program(ctx, "shadow_compact.comp.glsl")
        scratch.bind_to_storage_buffer(0)
        counts.bind_to_storage_buffer(1)
        offsets.bind_to_storage_buffer(2)
        pool_buf.bind_to_storage_buffer(3)
        raster.set_uniform(comp, "hp_sm_n", n)
        comp.run((n + 63) // 64)
        ctx.memory_barrier()
        pool = np.frombuffer(pool_buf.read(), np.uint32).copy()
        offsets.release()
        pool_buf.release()
    for b in (alloc, scratch, counts):
        b.release()
    if dummy is not None:
        dummy.release()
    index = np.stack([off.astype(np.uint32), cnt.astype(np.uint32)], axis=1).reshape(y1 - y0, res, 2)
    return index, pool


def resolve_fragments(ctx, frame: LightFrame, texel, depth, alpha, mask, eps: float,
                      skin_depth: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Run the GPU resolve and compaction on given fragments (for tests and tools) -> (index, pool).

    texel: (F,) int texel index y * res + x; depth: (F,) float32 light depth; alpha: (F,) in [0, 1];
    mask: (F,) uint16 covered samples; skin_depth: (res, res) float32 (FAR where none) or None.
    The lists are linked in the order given, as the raster's atomics would link them in some order.
    """
    import moderngl

    res = frame.resolution
    texel = np.asarray(texel, np.int64)
    F = len(texel)
    heads = np.full(res * res, END, np.uint32)
    nxt = np.full(F, END, np.uint32)
    for i in range(F):   # small test inputs: prepend as atomicExchange does
        nxt[i] = heads[texel[i]]
        heads[texel[i]] = i
    rec = np.zeros((max(F, 1), 3), np.uint32)
    rec[:F, 0] = nxt
    rec[:F, 1] = np.asarray(depth, np.float32).view(np.uint32)
    a = np.round(np.clip(np.asarray(alpha, np.float64), 0, 1) * 65535).astype(np.uint32)
    rec[:F, 2] = (a << 16) | np.asarray(mask, np.uint32)
    hb, fb = ctx.buffer(heads.tobytes()), ctx.buffer(rec.tobytes())
    skin_tex = None
    if skin_depth is not None:
        skin_tex = ctx.texture((res, res), 1, np.ascontiguousarray(skin_depth, np.float32).tobytes(), dtype="f4")
        skin_tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
    try:
        return _resolve(ctx, hb, fb, F, skin_tex, frame, eps, 0, res)
    finally:
        hb.release()
        fb.release()
        if skin_tex is not None:
            skin_tex.release()
