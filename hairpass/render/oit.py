"""Order-independent transparency: per-pixel fragment lists, rendered and resolved tile by tile.

Memory is bounded: a tile's fragments go into a pool of ``capacity`` 16-byte nodes; a tile whose
fragment count (counted even past the end) exceeds it is split in four and rendered again, so no
fragment is ever dropped. The resolve (``glsl/render_resolve.comp.glsl``) sorts and blends each
pixel's list into the channels of :mod:`hairpass.render.passes`.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from .. import glsl
from ..errors import RenderError
from .gpu import set_uniform

log = logging.getLogger("hairpass.render")

NODE_BYTES = 16


@dataclass
class TileStats:
    tiles: int = 0        # tiles resolved
    redone: int = 0       # tiles rendered again after an overflow
    fragments: int = 0    # fragments appended in the tiles resolved
    max_fragments: int = 0


def max_block(ctx) -> int:
    """The largest storage buffer one block may bind (llvmpipe: 128 MiB)."""
    return int(ctx.info.get("GL_MAX_SHADER_STORAGE_BLOCK_SIZE", 1 << 27))


def plan_tiles(W: int, H: int, max_pixels: int, max_side: int = 0) -> list[tuple[int, int, int, int]]:
    """A grid of tiles (x, y, w, h) covering W x H, each at most ``max_pixels`` and ``max_side``."""
    tw, th = (min(W, max_side), min(H, max_side)) if max_side else (W, H)
    while tw * th > max_pixels:
        if tw >= th:
            tw = (tw + 1) // 2
        else:
            th = (th + 1) // 2
    return [(x, y, min(tw, W - x), min(th, H - y)) for y in range(0, H, th) for x in range(0, W, tw)]


def split(tile, pieces: int = 4):
    """At least ``pieces`` (>= 2) smaller tiles covering ``tile``, in a grid as square as it allows;
    None for a single pixel."""
    x, y, w, h = tile
    if w == 1 and h == 1:
        return None
    pieces = max(2, pieces)
    gx = max(1, min(w, int(round(np.sqrt(pieces * w / h)))))
    gy = max(1, min(h, -(-pieces // gx)))
    if gx * gy < 2:
        gx, gy = (2, 1) if w > 1 else (1, 2)
    xs = np.linspace(x, x + w, gx + 1).round().astype(int)
    ys = np.linspace(y, y + h, gy + 1).round().astype(int)
    return [(int(xs[i]), int(ys[j]), int(xs[i + 1] - xs[i]), int(ys[j + 1] - ys[j]))
            for j in range(gy) for i in range(gx) if xs[i + 1] > xs[i] and ys[j + 1] > ys[j]]


class FragmentLists:
    """The heads (one uint per tile pixel), the node pool and the counter, as storage buffers."""

    def __init__(self, ctx, max_pixels: int, capacity: int):
        self.ctx = ctx
        self.capacity = int(capacity)
        self.heads = ctx.buffer(reserve=max_pixels * 4)
        self.nodes = ctx.buffer(reserve=self.capacity * NODE_BYTES)
        self.counter = ctx.buffer(reserve=4)

    def begin(self, tile):
        self.heads.clear(size=tile[2] * tile[3] * 4)
        self.counter.clear()
        self.bind()

    def bind(self):
        self.heads.bind_to_storage_buffer(0)
        self.nodes.bind_to_storage_buffer(1)
        self.counter.bind_to_storage_buffer(2)

    def count(self) -> int:
        return int(np.frombuffer(self.counter.read(), np.uint32)[0])

    def release(self):
        for b in (self.heads, self.nodes, self.counter):
            b.release()


class ResolvePass:
    """The compute shader that turns a tile's lists into its output channels."""

    def __init__(self, ctx, n_lights: int, channels: int, per_row: int, batch: int, max_pixels: int):
        self.ctx = ctx
        self.channels = channels
        self.program = glsl.compute(ctx, "render_resolve.comp.glsl", defines={
            "HP_NLIGHTS": n_lights, "HP_NLIGHTS_ARRAY": max(1, n_lights), "HP_BATCH": batch,
            "HP_HAIRS_PER_ROW": per_row})
        self.out = ctx.buffer(reserve=max_pixels * channels * 4)

    def run(self, tile) -> np.ndarray:
        """(h, w, channels) float32 of the tile (GL orientation: row 0 at the bottom)."""
        x, y, w, h = tile
        set_uniform(self.program, "hp_tile", (x, y, w, h))
        self.out.bind_to_storage_buffer(3)
        self.program.run((w + 7) // 8, (h + 7) // 8, 1)
        self.ctx.memory_barrier()
        data = np.frombuffer(self.out.read(size=w * h * self.channels * 4), np.float32)
        return data.reshape(h, w, self.channels)

    def release(self):
        self.out.release()
        self.program.release()


def render_tiles(ctx, fbo, ribbons, lists: FragmentLists, resolve: ResolvePass, n_hairs: int, resolution,
                 tiles, chunk: int) -> tuple[np.ndarray, TileStats]:
    """Draw and resolve every tile; (H, W, channels) float32 in GL orientation, and the statistics."""
    W, H = resolution
    out = np.zeros((H, W, resolve.channels), np.float32)
    stats = TileStats()
    todo = list(reversed(tiles))
    while todo:
        tile = todo.pop()
        x, y, w, h = tile
        lists.begin(tile)
        fbo.use()
        fbo.scissor = (x, y, w, h)
        ribbons.draw(n_hairs, tile, resolution, lists.capacity, chunk)
        ctx.memory_barrier()
        n = lists.count()
        if n > lists.capacity:
            # pieces enough for the count seen (the counter counts past the pool), with a margin
            parts = split(tile, int(np.ceil(1.3 * n / lists.capacity)))
            if parts is None:
                raise RenderError(f"one pixel has {n} hair fragments, more than the pool's {lists.capacity}; "
                                  f"raise [render] pool_mb")
            log.info("tile %s: %d fragments > pool %d, split in %d", tile, n, lists.capacity, len(parts))
            stats.redone += 1
            todo.extend(reversed(parts))
            continue
        out[y:y + h, x:x + w] = resolve.run(tile)
        stats.tiles += 1
        stats.fragments += n
        stats.max_fragments = max(stats.max_fragments, n)
    fbo.scissor = None
    return out, stats
