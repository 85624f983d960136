"""The deep shadow map (Lokovic & Veach 2000): build on the GPU, compress, store per texel.

1. Raster: every hair fragment seen from the light is appended to its texel's linked list with its
   depth, opacity and the mask of the texel's 16 samples it covers (``glsl/shadow_deep.frag.glsl``).
   With skin, the pass has a depth buffer holding the skin's depth plus a margin
   (``glsl/shadow_cull.frag.glsl``) and the depth test on, writes off: fragments behind the skin are
   culled before the fragment shader runs (the resolve would ignore them; it still cuts at the skin
   exactly, so the nodes are the same as without culling). Before that, whole hairs that could only
   make such fragments are left out of the draw (``cull.py``: a conservative bound of each hair against
   a max-depth pyramid of the skin), which saves their vertex work; the first guess of the fragment
   count comes from the hairs drawn. A fragment's slot comes from one of ``REGIONS`` regions of the
   arrays picked by its 64 x 64 tile, each with its own counter (see :func:`_raster`), so that
   llvmpipe's two raster threads do not contend on one counter and one set of cache lines.
   The fragment arrays' size is checked after the pass: if fragments were dropped the pass runs again
   with arrays of the size counted; past the driver's storage-block limit the map is drawn in bands of
   rows (scissor), each resolved before the next is drawn.
2. Resolve (``glsl/shadow_resolve.comp.glsl``, texels in 64 x 64 tiles, as llvmpipe drew them, so
   that a tile's lists stay in cache): per texel, the fragments in depth order give the
   box-prefiltered visibility V(z) of its 16 samples (sorted in batches by rank, code written for
   llvmpipe's SIMD lanes: selects, not branches), the skin ends it at 0, and it is compressed to a
   piecewise-linear function with steps within ``eps`` (the paper's §4); a texel's nodes go to a scratch
   pool with exactly the room they need (texels of more than ``LOCAL`` nodes in a second pass, the
   pool grown if short).
3. Compact (``glsl/shadow_compact.comp.glsl``): every texel's nodes into texel order on the GPU, so the
   result does not depend on the order of the GPU's atomics; the host keeps (offset, count) per texel.
   Variable length: nothing is truncated.

Storage: ``index`` (res, res, 2) uint32 (offset, count) and ``pool`` (N,) uint32 nodes, each
``depth23 << 9 | step << 8 | value8`` with the depth quantised over the light's [zmin, zmax]. V is
linear from a node to the next, unless the next is a step node: then V holds until the step's depth
and jumps there; V is 1 before a texel's first node and its last node's value past it.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import moderngl
import numpy as np

from .. import gl
from ..errors import RenderError
from . import cull as hullcull
from . import raster
from .lightspace import LightFrame

log = logging.getLogger("hairpass.shadow")

MAX_FRAGMENT_BYTES = 1 << 30   # per fragment array, at most (and at most the driver's block size)
MAX_POOL_BYTES = 1 << 30       # the resolve's scratch pool, at most (and at most the driver's block size)
BATCH = 32                     # fragments the resolve sorts at a time
LOCAL = 32                     # nodes a texel keeps locally; longer texels get a second pass
VALUE_QUANTUM = 1.0 / 255.0
Z_BITS = 23
Z_LEVELS = (1 << Z_BITS) - 1   # quantised depth: 0 .. Z_LEVELS over [zmin, zmax]
Z_QUANTUM = 1.0 / Z_LEVELS
STEP = 1 << 8                  # the node's step bit
TILE = 64                      # the resolve takes texels in tiles this wide (llvmpipe draws 64 x 64 tiles)
REGIONS = 16                   # fragment slots taken from this many regions, by 64 x 64 tile (a power of 2; 0: one counter)
MIN_TILES = 16                 # regions only where a band has this many tiles per region (1024²: 16): else one counter
OVERFLOW = 0xFFFFFFFF          # the resolve's mark of a texel with more than LOCAL nodes
END = 0xFFFFFFFF               # the end of a fragment list
HOLD = 0xFFFFFFFF              # deep EXR: the V-before vertex of a step (not a node)
CULL_MARGIN = 1e-4             # the cull's depth margin behind the skin, as a fraction of [zmin, zmax]

# fragments counted at the last build, per (light name, resolution): the next frame's first guess
# (read only here: remember_count / forget_counts are the way in from outside)
_last_count: dict = {}


def remember_count(key, n: int) -> None:
    """Take ``n`` fragments as the first guess of the next build of ``key`` (light name, resolution)."""
    _last_count[key] = int(n)


def forget_counts(key=None) -> None:
    """Forget the fragments counted by past builds (of ``key``, or all): the next build guesses anew."""
    if key is None:
        _last_count.clear()
    else:
        _last_count.pop(key, None)


@dataclass(frozen=True)
class DeepResult:
    """index: (res, res, 2) uint32 (offset into pool, node count); pool: (N,) uint32 nodes;
    fragments: hair fragments drawn; passes: raster passes run (1 unless the pool grew or split);
    hairs: hairs drawn (those left after culling whole hairs behind the skin)."""

    index: np.ndarray
    pool: np.ndarray
    fragments: int
    passes: int
    hairs: int = 0


def fields(nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nodes -> (quantised depth int64, step bool, value 0..255 int64)."""
    nodes = np.asarray(nodes, np.uint32)
    return (nodes >> 9).astype(np.int64), (nodes & STEP) != 0, (nodes & 255).astype(np.int64)


def decode(nodes: np.ndarray, frame: LightFrame) -> tuple[np.ndarray, np.ndarray]:
    """One texel's nodes -> the vertices (depth world units float64, V float64) of its V(z), linear
    between vertices: a step node gives two at its depth (V before, V after), so that V is 1 before
    the first vertex and the last one's value past it (the paper's form; what the deep EXR stores)."""
    z, V, _, _ = vertices(nodes, frame)
    return z, V


def vertices(nodes: np.ndarray, frame: LightFrame, counts: np.ndarray | None = None):
    """Several texels' nodes (runs of ``counts``, default one run) -> (z float64, V float64, node uint32,
    vertices per run int64): :func:`decode` for them all at once; ``node`` is each vertex's node, or
    ``HOLD`` for the extra vertex (V before) of a step."""
    zq, step, v = fields(nodes)
    counts = np.array([len(zq)], np.int64) if counts is None else np.asarray(counts, np.int64)
    z = zq.astype(np.float64) * Z_QUANTUM * (frame.zmax - frame.zmin) + frame.zmin
    V = v.astype(np.float64) * VALUE_QUANTUM
    before = np.concatenate([[1.0], V[:-1]])
    run_start = np.cumsum(counts) - counts
    before[run_start[counts > 0]] = 1.0
    reps = 1 + step.astype(np.int64)
    zz, vv = np.repeat(z, reps), np.repeat(V, reps)
    nn = np.repeat(np.asarray(nodes, np.uint32), reps)
    first = np.cumsum(reps) - reps   # each node's first vertex
    vv[first[step]] = before[step]
    nn[first[step]] = HOLD
    run = np.repeat(np.arange(len(counts)), counts)
    per_run = np.bincount(run, weights=reps, minlength=len(counts)).astype(np.int64)
    return zz, vv, nn, per_run


def internal_eps(eps: float) -> float:
    """The tolerance the compressor runs with, so that the rounded nodes stay within ``eps``."""
    return max(float(eps) - 0.5 * VALUE_QUANTUM, 0.0)


def estimate_fragments(hairs, frame: LightFrame) -> int:
    """About how many covered-texel fragments the hair makes (sizes the first pass; a wrong guess costs
    one more pass, never a wrong map): per hair, (length + 1) x (width + 1) in texels."""
    if hairs is None or len(hairs) == 0:
        return 0
    return _estimate(hairs.P, hairs.width, frame)


def _estimate(P, width, frame: LightFrame) -> int:
    """:func:`estimate_fragments` of control points (H, 4, 3) and widths (H, 2)."""
    if len(P) == 0:
        return 0
    P = np.asarray(P, np.float64)
    length = np.linalg.norm(np.diff(P, axis=1), axis=2).sum(1)
    texel = frame.texel(np.abs(P[:, 0] @ frame.M[2, :3] + frame.M[2, 3]))
    width = np.maximum(np.asarray(width, np.float64).mean(1) / texel, raster.MIN_WIDTH)
    return int(((length / texel + 1.0) * (width + 1.0)).sum())


def build(ctx, geom: raster.Geometry, frame: LightFrame, eps: float, skin_tex=None, key=None,
          estimate: int | None = None, cull: bool = True, hair_cull: bool = True, compute: bool = True) -> DeepResult:
    """The deep map of one light. ``skin_tex``: the skin's nearest-depth texture or None.

    ``cull``: hair fragments behind the skin are culled by the depth test before they are stored
    (the same nodes, fewer fragments; ``False`` only to compare, in tests and the benchmark).
    ``hair_cull``: with ``cull``, whole hairs that can only make culled fragments are left out of the
    draw (:mod:`.cull`; the same nodes, less vertex work; ``False`` only to compare).
    ``key`` (light name, resolution): the fragments this build counts are the next one's first guess
    of the fragment arrays' size; ``estimate``: the guess for a first build (default: from the hairs
    drawn). A wrong guess costs a pass, never a wrong map. ``compute``: the ribbons filled by a compute
    pass (the default, ``[render] rasteriser``), else by the GPU's rasteriser (:func:`_raster`).

    Every GPU buffer stays within the driver's storage-block limit (128 MiB on llvmpipe): the map is
    drawn in bands of rows small enough for the heads, the fragment arrays and the node pool.
    """
    res = frame.resolution
    limit = gl.max_storage_block(ctx)
    cap_max = min(MAX_FRAGMENT_BYTES, limit) // 4
    max_rows = max(1, min(res, limit // (8 * res)))   # heads (4 B) and counts (8 B) per texel
    subset, n_hairs, guess = _hairs_drawn(ctx, geom, frame, skin_tex if cull and hair_cull else None, key,
                                          estimate)
    # bands: as few as the heads and the expected fragments allow (hair spreads unevenly: 20 % spare)
    rows = min(max_rows, max(1, int(res / max(np.ceil(guess * 1.2 / cap_max), 1.0))))   # a guess of 0: one band
    bands = [(y, min(y + rows, res)) for y in range(0, res, rows)]
    capacity = int(min(max(guess * 1.1 / len(bands), 1 << 16), cap_max))
    buffers = _Buffers(ctx, max_rows * res, capacity)
    index = None
    pools, total, n_frag, passes, most = [], 0, 0, 0, 0
    depth = None
    try:
        if cull and skin_tex is not None:
            depth = _cull_depth(ctx, frame, skin_tex)
        while bands:
            y0, y1 = bands.pop(0)
            passes += 1
            count = _raster(ctx, geom, frame, buffers, y0, y1, depth, subset, compute=compute)
            most = max(most, count)
            if count > buffers.capacity:
                if count <= cap_max:
                    buffers.grow(int(min(count * 1.05 + 1024, cap_max)))
                    bands.insert(0, (y0, y1))
                elif y1 - y0 > 1:
                    mid = (y0 + y1) // 2
                    bands[:0] = [(y0, mid), (mid, y1)]
                else:
                    raise RenderError(f"deep shadow map: {count} fragments in one row of texels exceed the "
                                      f"GPU's buffer limit ({limit >> 20} MiB); lower shadow_resolution or "
                                      "the hair count")
                continue
            n_frag += count
            band = _resolve(ctx, buffers, count, skin_tex, frame, eps, y0, y1, limit)
            if band is None:   # the band's nodes do not fit one pool buffer: halve it
                mid = (y0 + y1) // 2
                if y1 - y0 <= 1:
                    raise RenderError("deep shadow map: one row of texels has more nodes than the GPU's buffer "
                                      "limit; raise shadow_error or lower shadow_resolution")
                n_frag -= count
                bands[:0] = [(y0, mid), (mid, y1)]
                continue
            band_index, band_pool = band
            band_index[..., 0] += np.uint32(total)
            index = _place(index, band_index, y0, y1, res)
            pools.append(band_pool)
            total += len(band_pool)
            if total >= 1 << 32:
                raise RenderError("deep shadow map: more than 2^32 nodes; lower shadow_resolution")
    finally:
        buffers.release()
        if depth is not None:
            depth.release()
    if key is not None:
        _last_count[key] = n_frag
    if index is None:
        index = np.zeros((res, res, 2), np.uint32)
    pool = pools[0] if len(pools) == 1 else np.concatenate(pools) if pools else np.zeros(0, np.uint32)
    return DeepResult(index, pool, n_frag, passes, n_hairs)


def _hairs_drawn(ctx, geom: raster.Geometry, frame: LightFrame, skin_tex, key, estimate):
    """(subset, hairs drawn, first guess of the fragments): with ``skin_tex``, the hairs left after
    culling those behind the skin (:meth:`raster.Geometry.draw_hair`'s subset) and a guess from what of
    them is seen; else every hair (subset None) and ``estimate`` or a guess from their extent. The count
    of the last build of ``key`` is the better guess."""
    subset, n_hairs = None, geom.n_hairs
    last = _last_count.get(key)
    if skin_tex is not None and geom.n_hairs:
        skin_depth = raster.read_r32f(skin_tex)
        margin = CULL_MARGIN * (frame.zmax - frame.zmin)
        rows = np.ascontiguousarray(geom.hair_inst[hullcull.kept(geom.hair_inst, frame, skin_depth, margin)])
        n_hairs = len(rows)
        subset = (None, 0)
        if n_hairs:
            subset = (_buffer(ctx, "kept-hairs", rows.nbytes), n_hairs)
            subset[0].write(rows)
        if last is None:
            estimate = hullcull.estimate_fragments(rows, frame, skin_depth, margin)
    elif last is None and estimate is None and skin_tex is None:
        inst = geom.hair_inst
        estimate = _estimate(inst[:, :12].reshape(-1, 4, 3), inst[:, 12:14], frame)
    return subset, n_hairs, last if last is not None else estimate or 2 * frame.resolution ** 2


def _place(index, band_index: np.ndarray, y0: int, y1: int, res: int) -> np.ndarray:
    """The map's index with ``band_index`` as its rows y0..y1: made on a second band (one band's index
    is the map's: no copy)."""
    if index is None and (y0, y1) == (0, res):
        return band_index
    if index is None:
        index = np.zeros((res, res, 2), np.uint32)
    index[y0:y1] = band_index
    return index


def _buffer(ctx, name: str, nbytes: int):
    """A work buffer of at least ``nbytes``, kept per context from one build to the next: a new buffer's
    pages are zeroed by the system as they are first touched (hundreds of MB per 2048² build), a kept
    one's are not. ``release_buffers(ctx)`` frees them."""
    d = gl.objects(ctx).setdefault("deep-buffers", {})
    b = d.get(name)
    if b is None or b.size < nbytes:
        if b is not None:
            b.release()
        b = d[name] = ctx.buffer(reserve=max(int(nbytes), 4))
    return b


def _replace_buffer(ctx, name: str, b):
    """Keep ``b`` as the work buffer ``name`` (releasing the one kept before)."""
    d = gl.objects(ctx).setdefault("deep-buffers", {})
    old = d.get(name)
    if old is not None and old is not b:
        old.release()
    d[name] = b


def release_buffers(ctx):
    """Free the work buffers the deep builds keep on ``ctx`` (they are made again when next needed)."""
    for b in gl.objects(ctx).pop("deep-buffers", {}).values():
        b.release()


class _Buffers:
    """The raster's per-band GPU buffers: heads, a counter, the fragments' three arrays (kept work
    buffers, see :func:`_buffer`; ``capacity``: the fragments the shader may store)."""

    def __init__(self, ctx, n_texels: int, capacity: int):
        self.ctx = ctx
        self.heads = _buffer(ctx, "heads", n_texels * 4)
        self.counter = _buffer(ctx, "counters", 64 * (REGIONS + 1))
        self.capacity = 0
        self.arrays = []
        self.grow(capacity)

    def grow(self, capacity: int):
        self.capacity = int(capacity)
        self.arrays = [_buffer(self.ctx, name, self.capacity * 4) for name in ("next", "depth", "alpha-mask")]

    def bind(self):
        self.heads.bind_to_storage_buffer(0)
        self.arrays[0].bind_to_storage_buffer(1)
        self.counter.bind_to_storage_buffer(2)
        self.arrays[1].bind_to_storage_buffer(3)
        self.arrays[2].bind_to_storage_buffer(4)

    def release(self):   # the buffers are kept for the next build
        self.arrays = []


def _cull_depth(ctx, frame: LightFrame, skin_tex):
    """A depth renderbuffer of the map's size: the skin's depth plus ``CULL_MARGIN`` of the depth range,
    in the ribbons' window depth (``glsl/shadow_cull.frag.glsl``), 1 where there is no skin. The margin
    covers the rounding between a fragment's window depth (24 bits) and its linear depth."""
    res = frame.resolution
    depth = ctx.depth_texture((res, res))   # a texture: the compute raster reads it
    fbo = ctx.framebuffer(depth_attachment=depth)
    prog = raster.program(ctx, "cull-depth", vertex="shadow_cull.vert.glsl", fragment="shadow_cull.frag.glsl")
    raster.set_frame(prog, frame)
    gl.set_uniform(prog, "hp_sm_skin", 0)
    gl.set_uniform(prog, "hp_sm_margin", float(CULL_MARGIN * (frame.zmax - frame.zmin)))
    d = gl.objects(ctx)
    if "cull-vao" not in d:
        d["cull-vao"] = ctx.vertex_array(prog, [])
    fbo.use()
    fbo.clear(depth=1.0)
    ctx.disable(moderngl.BLEND | moderngl.CULL_FACE)
    ctx.enable(moderngl.DEPTH_TEST)
    ctx.depth_func = "1"   # always: every texel gets the skin's value
    skin_tex.use(0)
    d["cull-vao"].render(moderngl.TRIANGLES, vertices=3)
    ctx.depth_func = "<"
    ctx.disable(moderngl.DEPTH_TEST)
    gl.release_framebuffer(ctx, fbo)
    return depth


def _raster(ctx, geom, frame, buffers, y0, y1, depth=None, subset=None, regions: bool = True,
            compute: bool = True) -> int:
    """Draw the band of rows [y0, y1) into the fragment lists -> fragments counted. ``depth``: the
    cull's depth buffer (:func:`_cull_depth`) or None; ``subset``: the hairs to draw (see
    :meth:`raster.Geometry.draw_hair`), None for all.

    The slots come from ``REGIONS`` regions of ¾ of the arrays, by 64 x 64 tile, and a spare part (the
    last ¼) that a full region spills into (``glsl/shadow_deep.frag.glsl``): two raster threads do not
    share a counter or a cache line of the arrays. If the fragments fit the arrays but the spare part
    was too small for the regions' spill (hair crowded into a few tiles), the band is drawn again with
    every slot from the spare part (``regions=False``, one counter: any order gives the same nodes).

    ``compute``: the ribbons filled by ``glsl/shadow_deep_raster.comp.glsl`` (a compute pass walking each
    hair's texels), else by the vertex and fragment shaders and the GPU's rasteriser; the same strips,
    the same samples and appends."""
    res = frame.resolution
    # only the band's heads: a kept buffer may be larger (a bigger map built before)
    buffers.heads.clear(size=4 * (y1 - y0) * res, chunk=b"\xff\xff\xff\xff")
    buffers.counter.clear(size=64 * (REGIONS + 1))
    tiles = -(-res // 64) * (-(-y1 // 64) - y0 // 64)   # the 64 x 64 tiles the band touches
    region = buffers.capacity * 3 // 4 // REGIONS if REGIONS and regions and tiles >= MIN_TILES * REGIONS else 0
    if compute:
        _fill_compute(ctx, geom, frame, buffers, y0, y1, depth, subset, region)
    else:
        _fill_gl(ctx, geom, frame, buffers, y0, y1, depth, subset, region)
    c = np.frombuffer(buffers.counter.read(), np.uint32).reshape(-1, 16)[:REGIONS + 1, 0].astype(np.int64)
    if not region:
        return int(c[0])
    total = int(np.minimum(c[1:], region).sum() + c[0])
    if c[0] > buffers.capacity - REGIONS * region and total <= buffers.capacity:
        return _raster(ctx, geom, frame, buffers, y0, y1, depth, subset, regions=False, compute=compute)
    return total


def _set_band(prog, frame, buffers, y0, region):
    raster.set_frame(prog, frame)
    gl.set_uniform(prog, "hp_sm_dilate", raster.DILATE)
    gl.set_uniform(prog, "hp_sm_min_width", raster.MIN_WIDTH)
    gl.set_uniform(prog, "hp_sm_capacity", int(buffers.capacity))
    gl.set_uniform(prog, "hp_sm_region", int(region))
    gl.set_uniform(prog, "hp_sm_ires", int(frame.resolution))
    gl.set_uniform(prog, "hp_sm_row0", int(y0))


def _fill_gl(ctx, geom, frame, buffers, y0, y1, depth, subset, region):
    """The band's fragments by the ribbons' vertex and fragment shaders (the GPU's rasteriser)."""
    res = frame.resolution
    prog = raster.ribbon_program(ctx, "shadow_deep.frag.glsl", {"HP_SM_REGIONS": REGIONS})
    _set_band(prog, frame, buffers, y0, region)
    ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND | moderngl.CULL_FACE)
    if depth is None:
        fbo = ctx.empty_framebuffer((res, res))
    else:   # culled behind the skin: test against the skin's depth, never write it
        fbo = ctx.framebuffer(depth_attachment=depth)
        fbo.depth_mask = False
    fbo.use()
    fbo.scissor = (0, y0, res, y1 - y0)
    if depth is not None:
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.depth_func = "<="
    buffers.bind()
    geom.draw_hair(prog, subset)
    ctx.memory_barrier()
    if depth is not None:
        ctx.depth_func = "<"
        ctx.disable(moderngl.DEPTH_TEST)
    fbo.scissor = None
    gl.release_framebuffer(ctx, fbo)


def _fill_compute(ctx, geom, frame, buffers, y0, y1, depth, subset, region):
    """The band's fragments by ``glsl/shadow_deep_raster.comp.glsl``: the hairs' rows bound a storage
    block at a time (one block holds at most the driver's limit: 2 M hairs on llvmpipe)."""
    prog = raster.compute_program(ctx, "shadow_deep_raster.comp.glsl",
                                  {"HP_SM_REGIONS": REGIONS, "HP_SM_SEGMENTS": raster.SEGMENTS})
    _set_band(prog, frame, buffers, y0, region)
    gl.set_uniform(prog, "hp_sm_row1", int(y1))
    gl.set_uniform(prog, "hp_sm_culled", depth is not None)
    if depth is not None:
        depth.compare_func = ""   # read as values
        depth.use(0)
        gl.set_uniform(prog, "hp_sm_cull", 0)
    buffers.bind()
    buffer, count = (geom.hair_buffer, geom.n_hairs) if subset is None else subset
    row = 16 * 4
    per = max(64, gl.max_storage_block(ctx) // row // 64 * 64)
    for lo in range(0, count, per):
        n = min(per, count - lo)
        buffer.bind_to_storage_buffer(5, offset=lo * row, size=n * row)
        gl.set_uniform(prog, "hp_sm_n_hairs", int(n))
        gl.run_compute(prog, n)
    ctx.memory_barrier()


def pool_guess(n_frag: int, n_texels: int) -> int:
    """The scratch pool's first size, in nodes: about one per fragment and a skin step per texel. A short
    pool costs a second pass over the texels that did not fit, never a wrong map."""
    return n_frag + 2 * n_texels


def _resolve(ctx, buffers, n_frag, skin_tex, frame, eps, y0, y1, limit):
    """Resolve one band -> (index (rows, res, 2), pool in texel order), or None if its nodes exceed one
    buffer.

    Long, as one function on purpose: the first pass, the pool's growth (or a second first pass with
    the exact count) and the second pass over the texels that did not fit share the same buffers, the
    same counts and one order, which is the algorithm of the module's docstring step 2."""
    res = frame.resolution
    n = (y1 - y0) * res
    tiles = -(-res // TILE) * (-(-y1 // TILE) - y0 // TILE)   # tiles the band's rows touch
    defines = {"HP_SM_BATCH": BATCH, "HP_SM_LOCAL": LOCAL, "HP_SM_TILE": TILE}
    # the two passes are two programs (a define, not a uniform): the first's code has no path to the pool
    prog = raster.compute_program(ctx, "shadow_resolve.comp.glsl", {**defines, "HP_SM_SECOND_PASS": 0})
    prog2 = raster.compute_program(ctx, "shadow_resolve.comp.glsl", {**defines, "HP_SM_SECOND_PASS": 1})
    alloc = ctx.buffer(reserve=4)
    out = _buffer(ctx, "out", 8 * n)
    redo = ctx.buffer(reserve=4)
    pool_max = min(MAX_POOL_BYTES, limit) // 4
    capacity = int(min(max(pool_guess(n_frag, n), 1024), pool_max))
    scratch = _buffer(ctx, "scratch", 4 * capacity)
    capacity = min(scratch.size // 4, pool_max)   # a kept pool may be larger than asked: all of it
    dummy = None
    try:
        buffers.bind()
        if skin_tex is None:
            dummy = ctx.texture((1, 1), 1, dtype="f4")
            dummy.use(0)
        else:
            skin_tex.use(0)
        for name, value in (("hp_sm_skin", 0), ("hp_sm_has_skin", int(skin_tex is not None)),
                            ("hp_sm_ires", res), ("hp_sm_row0", y0), ("hp_sm_rows", y1 - y0),
                            ("hp_sm_zmin", float(frame.zmin)), ("hp_sm_zscale", 1.0 / (frame.zmax - frame.zmin)),
                            ("hp_sm_eps", internal_eps(eps))):
            gl.set_uniform(prog, name, value)
            gl.set_uniform(prog2, name, value)
        def first_pass():
            alloc.clear()
            for b, unit in ((alloc, 2), (scratch, 5), (out, 6), (redo, 7)):
                b.bind_to_storage_buffer(unit)
            gl.set_uniform(prog, "hp_sm_capacity", capacity)
            gl.set_uniform(prog, "hp_sm_second_pass", 0)
            gl.set_uniform(prog, "hp_sm_n_redo", 0)
            gl.run_compute(prog, tiles * TILE * TILE)
            ctx.memory_barrier()
            return _read_counts(out, n)

        c = first_pass()
        used = int(np.frombuffer(alloc.read(), np.uint32)[0])
        # texels to resolve again, straight into the pool with their exact count: those of more than LOCAL
        # nodes, and those whose room fell past the pool's end (the pool is grown, what fitted kept)
        again = (c[:, 0] == OVERFLOW) | (c[:, 0].astype(np.int64) + c[:, 1] > capacity)
        if again.any():
            need = used + int(c[again, 1].sum())   # a lost texel's first room stays unused
            if need > capacity and need > pool_max:   # grown, it would not fit: all again, exactly
                total = int(c[:, 1].sum())
                if total > pool_max:
                    return None
                log.debug("deep resolve: pool of %d short, %d nodes: resolved again", capacity, total)
                capacity = total
                scratch = _buffer(ctx, "scratch", 4 * capacity)
                c = first_pass()
                used = int(np.frombuffer(alloc.read(), np.uint32)[0])
                again = c[:, 0] == OVERFLOW
            elif need > capacity:
                log.debug("deep resolve: pool of %d short: grown to %d", capacity, need)
                grown = ctx.buffer(reserve=4 * need)
                ctx.copy_buffer(grown, scratch, size=4 * min(used, capacity))
                _replace_buffer(ctx, "scratch", grown)
                scratch, capacity = grown, need
            todo = np.nonzero(again)[0].astype(np.uint32)
            if len(todo):
                redo.release()
                redo = ctx.buffer(todo.tobytes())
                for b, unit in ((alloc, 2), (scratch, 5), (out, 6), (redo, 7)):
                    b.bind_to_storage_buffer(unit)
                gl.set_uniform(prog2, "hp_sm_capacity", capacity)
                gl.set_uniform(prog2, "hp_sm_second_pass", 1)
                gl.set_uniform(prog2, "hp_sm_n_redo", len(todo))
                gl.run_compute(prog2, len(todo))
                ctx.memory_barrier()
                c = _read_counts(out, n)
                used = int(np.frombuffer(alloc.read(), np.uint32)[0])
        if used > capacity:
            raise RenderError(f"deep shadow resolve: {used} nodes allocated in a pool of {capacity}")
        cnt = c[:, 1]
        dst = np.empty(n, np.uint32)
        dst[0] = 0
        np.cumsum(cnt[:-1], out=dst[1:])
        pool = np.zeros(0, np.uint32)
        total = int(cnt.sum(dtype=np.int64))
        if total:
            pool = _compact(ctx, out, dst, scratch, n, total)
        c[:, 0] = dst   # the counts' array becomes the index: (offset, count), no new one
    finally:
        for b in (alloc, redo):   # out and scratch are kept work buffers
            b.release()
        if dummy is not None:
            dummy.release()
    return c.reshape(y1 - y0, res, 2), pool


def _read_counts(out, n: int) -> np.ndarray:
    """The resolve's (scratch offset, count) per texel, read straight into a new (n, 2) array (no bytes
    object in between: fewer fresh pages, which the system zeroes)."""
    c = np.empty((n, 2), np.uint32)
    out.read_into(c, 8 * n)
    return c


def _compact(ctx, out, dst: np.ndarray, scratch, n: int, total: int) -> np.ndarray:
    prog = raster.compute_program(ctx, "shadow_compact.comp.glsl")
    dst_buf = _buffer(ctx, "dst", 4 * n)
    dst_buf.write(np.ascontiguousarray(dst, np.uint32))
    pool = _buffer(ctx, "pool", 4 * total)
    for b, unit in ((out, 0), (dst_buf, 1), (scratch, 2), (pool, 3)):
        b.bind_to_storage_buffer(unit)
    gl.set_uniform(prog, "hp_sm_n", n)
    gl.run_compute(prog, n)
    ctx.memory_barrier()
    nodes = np.empty(total, np.uint32)
    pool.read_into(nodes, 4 * total)
    return nodes


def resolve_fragments(ctx, frame: LightFrame, texel, depth, alpha, mask, eps: float,
                      skin_depth: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Run the GPU resolve and compaction on given fragments (for tests and tools) -> (index, pool).

    texel: (F,) int texel index y * res + x; depth: (F,) float32 light depth; alpha: (F,) in [0, 1];
    mask: (F,) uint16 covered samples; skin_depth: (res, res) float32 (FAR where none) or None.
    The lists are linked in the order given, as the raster's atomics would link them in some order.
    """
    res = frame.resolution
    texel = np.asarray(texel, np.int64)
    F = len(texel)
    heads = np.full(res * res, END, np.uint32)
    nxt = np.full(F, END, np.uint32)
    for i in range(F):   # small test inputs: prepend as atomicExchange does
        nxt[i] = heads[texel[i]]
        heads[texel[i]] = i
    a = np.round(np.clip(np.asarray(alpha, np.float64), 0, 1) * 65535).astype(np.uint32)
    buffers = _Buffers(ctx, res * res, max(F, 1))
    buffers.heads.write(heads.tobytes())
    if F:
        buffers.arrays[0].write(nxt.tobytes())
        buffers.arrays[1].write(np.asarray(depth, np.float32).tobytes())
        buffers.arrays[2].write(((a << 16) | np.asarray(mask, np.uint32)).astype(np.uint32).tobytes())
    skin_tex = None
    if skin_depth is not None:
        skin_tex = ctx.texture((res, res), 1, np.ascontiguousarray(skin_depth, np.float32).tobytes(), dtype="f4")
        skin_tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
    try:
        return _resolve(ctx, buffers, F, skin_tex, frame, eps, 0, res, gl.max_storage_block(ctx))
    finally:
        buffers.release()
        if skin_tex is not None:
            skin_tex.release()
