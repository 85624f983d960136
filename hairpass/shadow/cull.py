"""Whole hairs culled behind the skin before the deep pass draws them (host side, numpy).

The deep pass tests every hair fragment against the skin's depth plus a margin (``deep._cull_depth``):
a fragment behind it is dropped before its shader runs, but its hair's ribbon is still transformed and
set up by the rasteriser (llvmpipe does that on one thread). A hair none of whose fragments can pass
that test is left out of the draw instead:

* its fragments' texels lie in a rectangle: the bound of its control points' texel positions (a Bezier
  lies in its control points' hull, and so does its projection, orthographic or perspective with every
  point in front of the light), widened by the ribbon's largest half-extent
  ``0.5 max(width / texel, MIN_WIDTH) + DILATE sqrt 2`` and one texel for rounding;
* its fragments' depths are at least its control points' least depth (depth is affine in the world
  point; the ribbon's window depth is interpolated linearly between points of the curve);
* the most the skin's cull depth reaches over the rectangle comes from a max-depth pyramid (2 x 2 max
  per level): at the level where the rectangle spans at most 2 x 2 cells, the max of those cells.

The hair is culled if its least depth is beyond that max plus the cull's margin plus as much again for
rounding; where there is no skin the depth is FAR, so nothing is culled there. Each culled hair could
only have made fragments the depth test drops: the lists, and so the nodes, are the same.
"""

from __future__ import annotations

import numpy as np

from . import raster
from .. import parallel
from .lightspace import LightFrame


def pyramid(depth: np.ndarray, levels: int | None = None) -> list[np.ndarray]:
    """(res, res) depths -> levels of maxima: level L's cell (i, j) is the max over texels
    [i 2^L, (i + 1) 2^L) x [j 2^L, (j + 1) 2^L) (texels past the map count as -inf); ``levels``: at
    most that many past level 0."""
    d = np.asarray(depth, np.float32)
    size = 1 << int(np.ceil(np.log2(max(d.shape[0], d.shape[1], 1))))
    if d.shape != (size, size):
        level = np.full((size, size), -np.inf, np.float32)
        level[: d.shape[0], : d.shape[1]] = d
    else:
        level = d
    out = [level]
    while level.shape[0] > 1 and (levels is None or len(out) <= levels):
        rows = np.maximum(level[0::2], level[1::2])
        level = np.maximum(rows[:, 0::2], rows[:, 1::2])
        out.append(level)
    return out


def rect_max(levels: list[np.ndarray], x0, y0, x1, y1) -> np.ndarray:
    """Per rectangle (inclusive texel bounds, inside the map), the max over its texels or more: the
    max of the at most 2 x 2 cells that cover it at the finest level where it spans no more (a
    rectangle no level of ``levels`` takes in 2 x 2 gets +inf)."""
    x0, y0, x1, y1 = (np.asarray(a, np.int32) for a in (x0, y0, x1, y1))
    out = np.full(len(x0), np.inf, np.float32)
    L = np.full(len(x0), -1, np.int32)   # the finest level where it spans at most two cells each way
    for k in range(len(levels) - 1, -1, -1):
        L[((x1 >> k) - (x0 >> k) <= 1) & ((y1 >> k) - (y0 >> k) <= 1)] = k
    for k, level in enumerate(levels):
        sel = np.nonzero(L == k)[0]
        if len(sel):
            i0, i1, j0, j1 = y0[sel] >> k, y1[sel] >> k, x0[sel] >> k, x1[sel] >> k
            out[sel] = np.maximum(np.maximum(level[i0, j0], level[i0, j1]),
                                  np.maximum(level[i1, j0], level[i1, j1]))
    return out


def min4(a):
    """The least of each row of an (n, 4) array, elementwise (numpy's reduction along a row of 4 costs
    10x an elementwise op); exact."""
    return np.minimum(np.minimum(a[:, 0], a[:, 1]), np.minimum(a[:, 2], a[:, 3]))


def max4(a):
    """The largest of each row of an (n, 4) array, as :func:`min4`."""
    return np.maximum(np.maximum(a[:, 0], a[:, 1]), np.maximum(a[:, 2], a[:, 3]))


CHUNK = 1 << 17   # hairs :func:`kept` bounds at once: its float64 temporaries stay small enough to reuse


def kept(inst: np.ndarray, frame: LightFrame, skin_depth: np.ndarray, margin: float) -> np.ndarray:
    """Which hairs can add a fragment the deep pass's depth test keeps -> (H,) bool.

    inst: (H, 16) float32, the ribbon program's instance rows (4 control points, widths, opacities);
    skin_depth: (res, res) the skin's linear light depth, >= 1e29 where there is none;
    margin: the cull's margin in world depth units (``CULL_MARGIN`` of the range).
    Done :data:`CHUNK` hairs at a time (3M hairs at once made 1.5 GB of fresh float64 temporaries,
    each page zeroed by the system); each hair's answer is its own."""
    if len(inst) == 0:
        return np.zeros(0, bool)
    levels = pyramid(skin_depth)

    def part(lo, hi):   # the chunks of [lo, hi), on their own core
        return [_kept(inst[i:min(i + CHUNK, hi)], frame, levels, margin) for i in range(lo, hi, CHUNK)]
    return np.concatenate([k for ks in parallel.map_parts(len(inst), part, min_part=CHUNK // 4) for k in ks])


def _kept(inst: np.ndarray, frame: LightFrame, levels: list[np.ndarray], margin: float) -> np.ndarray:
    """:func:`kept` of one chunk; ``levels``: the skin's max pyramid."""
    res = frame.resolution
    # the 4 control points' (xc, yc, depth, w) at once: (H, 12) @ a block-diagonal (12, 16)
    B = np.zeros((12, 16), np.float64)
    for i in range(4):
        B[3 * i:3 * i + 3, i::4] = frame.M[:, :3].T   # column r * 4 + i: row r of M for CV i
    C = np.asarray(inst[:, :12], np.float64) @ B
    C += np.repeat(frame.M[:, 3], 4)
    x, y, z, w = C[:, 0:4], C[:, 4:8], C[:, 8:12], C[:, 12:16]
    front = min4(w) > 1e-5                 # behind or at a spot light: drawn as it is
    if frame.kind != "distant":
        ws = np.where(w > 1e-5, w, 1.0)
        x, y = x / ws, y / ws
    half_res = 0.5 * res
    zlo, zhi = min4(z), max4(z)
    texel = np.minimum(frame.texel(zlo), frame.texel(zhi))
    wide = np.maximum(inst[:, 12], inst[:, 13])
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        half = 0.5 * np.maximum(np.where(texel > 0, wide / texel, np.inf), raster.MIN_WIDTH)
        extent = half + (raster.DILATE * np.sqrt(2.0) + 1.0)
        lo_x, hi_x = (min4(x) + 1) * half_res - extent, (max4(x) + 1) * half_res + extent
        lo_y, hi_y = (min4(y) + 1) * half_res - extent, (max4(y) + 1) * half_res + extent
        finite = front & np.isfinite(lo_x + hi_x + lo_y + hi_y)
        inside = finite & (hi_x >= 0) & (lo_x < res) & (hi_y >= 0) & (lo_y < res)
    keep = ~finite   # anything we cannot bound is drawn
    if inside.any():
        x0 = np.clip(np.floor(lo_x[inside]), 0, res - 1).astype(np.int32)
        x1 = np.clip(np.floor(hi_x[inside]), 0, res - 1).astype(np.int32)
        y0 = np.clip(np.floor(lo_y[inside]), 0, res - 1).astype(np.int32)
        y1 = np.clip(np.floor(hi_y[inside]), 0, res - 1).astype(np.int32)
        skin_max = rect_max(levels, x0, y0, x1, y1)
        keep[inside] = ~(zlo[inside] > skin_max.astype(np.float64) + 2.0 * margin)
    return keep


SAMPLE = 1 << 18   # hairs :func:`estimate_fragments` looks at, at most

# the curve's points at t = 0, 1/3, 2/3, 1 from its 4 control points (Bernstein weights)
_THIRDS = np.array([[27, 0, 0, 0], [8, 12, 6, 1], [1, 6, 12, 8], [0, 0, 0, 27]], np.float64) / 27.0


def estimate_fragments(inst: np.ndarray, frame: LightFrame, skin_depth: np.ndarray, margin: float) -> int:
    """About how many fragments the drawn hairs ``inst`` (rows as :func:`kept` takes) leave past the
    depth test, to size the first build's arrays (a wrong guess costs a pass, never a wrong map): per
    hair, (projected length + 1) x (width + 1) in texels, times the fraction of its points at t = 0,
    1/3, 2/3, 1 not behind the skin. (On the benchmark's fur: 23.7 M for 22.8 M, distant; 21.7 M for
    21.0 M, spot.) Past :data:`SAMPLE` hairs, evenly spaced ones stand for all (3M hairs: 1.3 -> 0.1 s;
    the hairs are in their triangles' order, so every part of the groom is in the sample)."""
    if len(inst) == 0:
        return 0
    step = -(-len(inst) // SAMPLE)
    if step > 1:
        sample = inst[::step]
        return int(round(estimate_fragments(sample, frame, skin_depth, margin) * len(inst) / len(sample)))
    # each hair's guess on its own core's part, summed over the whole array at once (the same sum)
    each = parallel.map_parts(len(inst), lambda lo, hi: _fragments(inst[lo:hi], frame, skin_depth, margin),
                              min_part=CHUNK // 4)
    return int(np.concatenate(each).sum())


def _fragments(inst: np.ndarray, frame: LightFrame, skin_depth: np.ndarray, margin: float) -> np.ndarray:
    """:func:`estimate_fragments` of each hair of ``inst``, float64."""
    res = frame.resolution
    Q = np.matmul(_THIRDS, np.asarray(inst[:, :12], np.float64).reshape(-1, 4, 3))   # (not einsum: 3x slower)
    x, y, z = (a.reshape(-1, 4) for a in frame.project(Q.reshape(-1, 3)))
    length = np.nan_to_num(np.hypot(np.diff(x, axis=1), np.diff(y, axis=1)).sum(1), nan=0.0)
    texel = frame.texel(np.abs(z.mean(1)))
    width = np.maximum(np.asarray(inst[:, 12:14], np.float64).mean(1) / np.maximum(texel, 1e-30),
                       raster.MIN_WIDTH)
    with np.errstate(invalid="ignore"):
        xi = np.clip(np.nan_to_num(x, nan=-1.0), -1, res).astype(np.int64)
        yi = np.clip(np.nan_to_num(y, nan=-1.0), -1, res).astype(np.int64)
    on = (xi >= 0) & (xi < res) & (yi >= 0) & (yi < res)
    skin = np.asarray(skin_depth)[np.clip(yi, 0, res - 1), np.clip(xi, 0, res - 1)]
    seen = (on & (z <= skin + margin)).mean(1)
    return (length + 1.0) * (width + 1.0) * seen
