"""Order-independent transparency: per-pixel fragment lists, rendered and resolved tile by tile.

Memory is bounded: a tile's fragments go into a pool of ``capacity`` fragments (a 16-byte node and a
4-byte coverage mask each). The tiles are
planned from the host's estimate of each hair's fragments so that none should overflow; one whose
fragment count (counted even past the end) still exceeds the pool is split and rendered again, so no
fragment is ever dropped. The resolve (``glsl/render_resolve.comp.glsl``) sorts and blends each
pixel's list into the channels of :mod:`hairpass.render.passes`.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from .. import glsl
from ..errors import RenderError
from ..gl import max_storage_block, set_uniform

log = logging.getLogger("hairpass.render")

NODE_BYTES = 16       # a node: distance, hair, v|alpha, next
MASK_BYTES = 4        # its coverage mask (hairpass/render/subsamples.py), a buffer of its own
FRAGMENT_BYTES = NODE_BYTES + MASK_BYTES


def pool_capacity(ctx, pool_mb: float) -> int:
    """Fragments a tile's pool holds: ``pool_mb`` MiB of nodes and masks, the node buffer within the
    driver's largest storage block."""
    return max(1, min(int(pool_mb * (1 << 20)) // FRAGMENT_BYTES, max_storage_block(ctx) // NODE_BYTES))


POOL_MARGIN = 1.3     # the pool holds this many times the frame's estimated fragments (when smaller than pool_mb)
MIN_POOL = 1 << 16    # fragments, at least


def pool_for(capacity: int, estimated: float) -> int:
    """The pool a frame allocates: ``capacity`` (``[render] pool_mb``'s) or, where the frame needs less,
    ``POOL_MARGIN`` times its estimated fragments. Every fragment's 20 bytes are touched when the pool
    is made (about 1 ms a MB here), so a small frame should not pay for 128 MiB. The estimate is close
    to the fragments drawn where nothing hides the hair (within 10 % in the tests) and high where the
    skin does (it knows nothing of the holdout: twice the fragments on Spot); a tile that overflows all
    the same is split and drawn again, never dropped."""
    return int(max(1, min(capacity, max(MIN_POOL, np.ceil(estimated * POOL_MARGIN)))))


@dataclass
class TileStats:
    tiles: int = 0        # tiles resolved
    redone: int = 0       # tiles rendered again after an overflow
    fragments: int = 0    # fragments appended in the tiles resolved
    max_fragments: int = 0
    held_out: int = 0     # hairs left out of every tile, wholly behind the skin (hairpass.render.holdout)
    capacity: int = 0     # fragments the tiles' pool held


def plan_tiles(W: int, H: int, max_pixels: int, max_side: int = 0) -> list[tuple[int, int, int, int]]:
    """A grid of tiles (x, y, w, h) covering W x H, each at most ``max_pixels`` and ``max_side``."""
    tw, th = (min(W, max_side), min(H, max_side)) if max_side else (W, H)
    while tw * th > max_pixels:
        if tw >= th:
            tw = (tw + 1) // 2
        else:
            th = (th + 1) // 2
    return [(x, y, min(tw, W - x), min(th, H - y)) for y in range(0, H, th) for x in range(0, W, tw)]


def in_frame(bounds: np.ndarray, W: int, H: int) -> np.ndarray:
    """(N,) bool: which hairs' bounds (x0, y0, x1, y1 GL pixels) are drawn (not culled: x0 <= x1) and
    meet the W x H frame."""
    return (bounds[:, 0] <= bounds[:, 2]) & (bounds[:, 2] > 0) & (bounds[:, 3] > 0) \
        & (bounds[:, 0] < W) & (bounds[:, 1] < H)


class FragmentEstimate:
    """Where the fragments will be, from the host's per-hair estimates: a summed-area table over
    ``cell`` x ``cell`` pixel cells (each hair's estimate in the cell of its bounds' centre),
    interpolated bilinearly within a cell (as if the fragments spread evenly over it)."""

    def __init__(self, W: int, H: int, bounds: np.ndarray, frags: np.ndarray, cell: int = 16):
        self.cell = cell
        nx, ny = -(-W // cell), -(-H // cell)
        keep = in_frame(bounds, W, H)
        b = bounds[keep]
        cx = np.clip(((b[:, 0] + b[:, 2]) * (0.5 / cell)).astype(np.int64), 0, nx - 1)
        cy = np.clip(((b[:, 1] + b[:, 3]) * (0.5 / cell)).astype(np.int64), 0, ny - 1)
        grid = np.bincount(cy * nx + cx, weights=frags[keep], minlength=nx * ny).reshape(ny, nx)
        self.sat = np.zeros((ny + 1, nx + 1))
        self.sat[1:, 1:] = grid.cumsum(0).cumsum(1)
        self.total = float(self.sat[-1, -1])
        self.size, self.bounds, self.frags = (W, H), bounds, frags

    def without(self, drop: np.ndarray) -> "FragmentEstimate":
        """The estimate with the hairs ``drop`` (a bool per hair) making none."""
        return FragmentEstimate(*self.size, self.bounds, np.where(drop, np.float32(0), self.frags), self.cell)

    def below(self, x, y):
        """Estimated fragments in [0, x) x [0, y) (pixels; arrays broadcast)."""
        gx, gy = np.asarray(x, float) / self.cell, np.asarray(y, float) / self.cell
        ny, nx = self.sat.shape[0] - 1, self.sat.shape[1] - 1
        gx, gy = np.clip(gx, 0, nx), np.clip(gy, 0, ny)
        i, j = np.minimum(gx.astype(int), nx - 1), np.minimum(gy.astype(int), ny - 1)
        fx, fy = gx - i, gy - j
        s = self.sat
        return ((s[j, i] * (1 - fx) + s[j, i + 1] * fx) * (1 - fy)
                + (s[j + 1, i] * (1 - fx) + s[j + 1, i + 1] * fx) * fy)

    def within(self, tile) -> float:
        x, y, w, h = tile
        b = self.below
        return float(b(x + w, y + h) - b(x, y + h) - b(x + w, y) + b(x, y))


def hair_region(bounds: np.ndarray, W: int, H: int) -> tuple[int, int, int, int]:
    """(x, y, w, h) GL pixels: the smallest rectangle of the W x H frame holding every pixel a hair's
    ribbon can reach (the union of the hairs' :func:`hairpass.render.ribbons.footprint` bounds, which
    the per-tile draw trusts too); outside it no fragment is made, so the resolve's channels are 0
    there without resolving. A 1-pixel region at the origin where no hair meets the frame."""
    b = bounds[in_frame(bounds, W, H)]
    if not len(b):
        return 0, 0, 1, 1
    x0, y0 = max(0, int(np.floor(b[:, 0].min()))), max(0, int(np.floor(b[:, 1].min())))
    x1, y1 = min(W, int(np.ceil(b[:, 2].max()))), min(H, int(np.ceil(b[:, 3].max())))
    if x1 <= x0 or y1 <= y0:
        return 0, 0, 1, 1
    return x0, y0, x1 - x0, y1 - y0


def plan_tiles_estimated(W: int, H: int, max_pixels: int, capacity: int, estimate: FragmentEstimate,
                         max_side: int = 0, margin: float = 1.15,
                         region: tuple[int, int, int, int] | None = None) -> list[tuple[int, int, int, int]]:
    """Tiles covering ``region`` (x, y, w, h; default the whole W x H frame: :func:`hair_region` is
    where the hair is), each at most ``max_pixels`` (and ``max_side``) and, by ``estimate``, at most
    ``capacity / margin`` fragments: cut along the longer side where the estimated fragments divide
    evenly (strips, or a grid where that makes the cuts shorter), so that no tile should overflow and
    be rendered again (one that does still is)."""
    budget = capacity / margin
    out = []
    rx, ry, rw, rh = region if region is not None else (0, 0, W, H)
    todo = [(rx + x, ry + y, w, h) for x, y, w, h in plan_tiles(rw, rh, rw * rh, max_side)]
    while todo:
        x, y, w, h = tile = todo.pop()
        e = estimate.within(tile)
        k = max(int(np.ceil(e / budget)), int(np.ceil(w * h / max_pixels)), 1)
        if k == 1 or (w == 1 and h == 1):
            out.append(tile)
            continue
        along_x = w >= h
        n, other = (w, h) if along_x else (h, w)
        # pieces along the longer side: as many as keep the total length of the cuts (where hairs
        # are drawn twice) least, if each piece is then cut in ceil(k / p) across
        k = min(min(range(1, k + 1), key=lambda p: ((p - 1) * other + (-(-k // p) - 1) * n, -p)), n)
        pos = np.arange(n + 1)
        if along_x:
            cum = estimate.below(x + pos, y + h) - estimate.below(x + pos, y)
        else:
            cum = estimate.below(x + w, y + pos) - estimate.below(x, y + pos)
        cum = cum - cum[0]
        if cum[-1] > 0 and e > budget:
            cuts = np.searchsorted(cum, cum[-1] * np.arange(1, k) / k)
        else:
            cuts = np.arange(1, k) * n // k
        cuts = np.unique(np.clip(cuts, 1, n - 1))
        if not len(cuts):
            cuts = np.array([n // 2])
        edges = [0, *cuts.tolist(), n]
        for a, b in zip(edges[:-1], edges[1:]):
            todo.append((x + a, y, b - a, h) if along_x else (x, y + a, w, b - a))
    return sorted(out, key=lambda t: (t[1], t[0]))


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
    """The heads (one uint per tile pixel), the node pool, its masks and the counter, as storage buffers."""

    def __init__(self, ctx, max_pixels: int, capacity: int):
        self.ctx = ctx
        self.capacity = int(capacity)
        self.heads = ctx.buffer(reserve=max_pixels * 4)
        self.nodes = ctx.buffer(reserve=self.capacity * NODE_BYTES)
        self.masks = ctx.buffer(reserve=self.capacity * MASK_BYTES)
        self.counter = ctx.buffer(reserve=4)

    def begin(self, tile):
        self.heads.clear(size=tile[2] * tile[3] * 4)
        self.counter.clear()
        self.bind()

    def bind(self):
        self.heads.bind_to_storage_buffer(0)
        self.nodes.bind_to_storage_buffer(1)
        self.counter.bind_to_storage_buffer(2)
        self.masks.bind_to_storage_buffer(4)

    def count(self) -> int:
        return int(np.frombuffer(self.counter.read(), np.uint32)[0])

    def release(self):
        for b in (self.heads, self.nodes, self.masks, self.counter):
            b.release()


def row_step(rows: int) -> int:
    """The step the resolve takes through a tile's ``rows`` rows of pixel groups: the one coprime to
    ``rows`` nearest above rows / golden ratio, so r * step mod rows visits every row once and any run of
    consecutive r lands spread over the tile (llvmpipe gives each of its threads one such run; on a
    tile whose lower half holds most of the hair, in order, one thread did twice the other's work)."""
    step = max(1, round(rows * 0.6180339887))
    while math.gcd(step, rows) != 1:
        step += 1
    return step


class ResolvePass:
    """The compute shader that turns a tile's lists into its output channels."""

    def __init__(self, ctx, n_lights: int, channels: int, per_row: int, batch: int, max_pixels: int,
                 shadowed: int = 0xFFFF, map_flags: int | None = None, opaque: bool = False,
                 footprint: bool = True, extra: dict | None = None):
        """``shadowed``: a bit per light that has a shadow map (the others skip the lookup);
        ``map_flags``: the shading maps bound (ShadingMaps.flags), compiled in; None: a uniform;
        ``opaque``: every hair's opacity is 1 (the A-buffer keeps one bit a point, not a float);
        ``footprint``: shadow lookups over the pixel's footprint ([render] shadow_footprint); ``extra``:
        more defines (the groups' and the optional channels', :func:`hairpass.render.frame.group_defines`)."""
        self.ctx = ctx
        self.channels = channels
        defines = {"HP_NLIGHTS": n_lights, "HP_NLIGHTS_ARRAY": max(1, n_lights), "HP_BATCH": batch,
                   "HP_HAIRS_PER_ROW": per_row, "HP_SHADOWED": int(shadowed)}
        if opaque:
            defines["HP_OPAQUE"] = 1
        if not footprint:
            defines["HP_SHADOW_POINT"] = 1
        if map_flags is not None:
            defines["HP_MAP_FLAGS"] = int(map_flags)
        defines.update(extra or {})
        self.program = glsl.compute(ctx, "render_resolve.comp.glsl", defines=defines)
        self.out = ctx.buffer(reserve=max_pixels * channels * 4)

    def run(self, tile, into: np.ndarray | None = None) -> np.ndarray:
        """(h, w, channels) float32 of the tile, row 0 at the top, read into ``into`` (a
        C-contiguous array of that shape) if given."""
        x, y, w, h = tile
        set_uniform(self.program, "hp_tile", (x, y, w, h))
        rows = (h + 7) // 8
        set_uniform(self.program, "hp_row_step", row_step(rows))
        self.out.bind_to_storage_buffer(3)
        self.program.run((w + 7) // 8, rows, 1)
        self.ctx.memory_barrier()
        if into is None:
            into = np.empty((h, w, self.channels), np.float32)
        self.out.read_into(into, size=w * h * self.channels * 4)
        return into

    def release(self):
        self.out.release()
        self.program.release()


def render_tiles(ctx, fbo, ribbons, lists: FragmentLists, resolve: ResolvePass, n_hairs: int, resolution,
                 tiles, chunk: int, window=None) -> tuple[np.ndarray, TileStats]:
    """Draw and resolve every tile (x, y, w, h: GL pixels, y up); (h, w, channels) float32 of ``window``
    (x, y, w, h GL pixels; default the whole frame) with row 0 at the top, and the statistics. A tile's
    pixels outside the window are dropped (the window holds every pixel the hair reaches: they are 0)."""
    W, H = resolution
    wx, wy, ww, wh = window if window is not None else (0, 0, W, H)
    C = resolve.channels
    out = np.zeros((wh, ww, C), np.float32)

    def straight(t):   # a band the window's full width, inside it: read straight into the frame
        return t[0] == wx and t[2] == ww and wy <= t[1] and t[1] + t[3] <= wy + wh
    # one tile-sized block for every other tile (a fresh 100 MB array a tile cost as much in page faults
    # as its copy into the frame); split tiles are smaller, so it holds them too
    scratch = np.empty(max((t[2] * t[3] for t in tiles if not straight(t)), default=0) * C, np.float32)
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
        top = wy + wh   # GL row above the window's top row (the frame's row 0 is GL's H - 1)
        if straight(tile):
            resolve.run(tile, out[top - y - h:top - y])
        else:
            block = scratch[:h * w * C].reshape(h, w, C) if scratch.size >= h * w * C else None
            block = resolve.run(tile, block)
            x0, x1, y0, y1 = max(x, wx), min(x + w, wx + ww), max(y, wy), min(y + h, wy + wh)
            if x0 < x1 and y0 < y1:
                out[top - y1:top - y0, x0 - wx:x1 - wx] = block[y + h - y1:y + h - y0, x0 - x:x1 - x]
        stats.tiles += 1
        stats.fragments += n
        stats.max_fragments = max(stats.max_fragments, n)
    fbo.scissor = None
    return out, stats
