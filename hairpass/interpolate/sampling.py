"""What both backends share: hair counts per triangle, the hair → (triangle, k) index, the packed
point table, and the layout of the output buffer.

Counts (``shared/DESIGN.md``): ``e = density × rest_area`` (float32); ``floor(e)`` hairs plus one more
when the triangle's own uniform (stream COUNT, counter 0) is below ``e − floor(e)``. The expected count
is exactly ``e`` and, since neither the id nor the rest area changes between frames, so is the count.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import limits
from ..errors import InputError
from ..model import ControlHairs
from .. import random as rnd

# input channels of the packed point table, in order; the output adds "rand" after them
CHANNELS = (("P", 12), ("width", 2), ("colour", 6), ("opacity", 2), ("surface_normal", 3), ("surface_uv", 2))
N_IN = sum(c for _, c in CHANNELS)          # 27
OUT_FIELDS = CHANNELS + (("rand", 1),)
N_OUT = N_IN + 1                            # 28
SHAPES = {"P": (4, 3), "width": (2,), "colour": (2, 3), "opacity": (2,), "surface_normal": (3,),
          "surface_uv": (2,), "rand": ()}
OFFSETS = {}
_o = 0
for _name, _c in OUT_FIELDS:
    OFFSETS[_name] = (_o, _c)
    _o += _c
NORMAL = OFFSETS["surface_normal"][0]       # channels NORMAL..NORMAL+2 are renormalised


@dataclass(frozen=True)
class Packed:
    """The control hairs as flat tables for the kernels.

    attr: (N, 27) float32 per point: cvs, root/tip width, root/tip colour, root/tip opacity, normal, uv
    corners: (T, 3) int32 point index of each triangle corner
    fid: (T,) uint32 folded triangle ids (the hash's first word)
    """

    attr: np.ndarray
    corners: np.ndarray
    fid: np.ndarray


def pack(ch: ControlHairs) -> Packed:
    n = ch.n_points
    opacity = ch.opacity if ch.opacity is not None else np.ones((n, 2), np.float32)
    attr = np.concatenate([ch.cvs.reshape(n, 12), ch.root_width[:, None], ch.tip_width[:, None],
                           ch.root_colour, ch.tip_colour, opacity, ch.normal, ch.uv], axis=1)
    return Packed(np.ascontiguousarray(attr, np.float32), np.ascontiguousarray(ch.triangles, np.int32),
                  rnd.fold_id(ch.triangle_id))


def counts(ch: ControlHairs, seed: int = 0) -> np.ndarray:
    """(T,) int64 hairs per triangle: density × rest area, stochastically rounded (DESIGN)."""
    e = ch.density.astype(np.float32) * ch.rest_area.astype(np.float32)
    bad = ~np.isfinite(e) | (e < 0)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InputError(f"triangle {int(ch.triangle_id[i])}: density {ch.density[i]} × restArea "
                         f"{ch.rest_area[i]} is not a finite number >= 0; fix the groom's density or areas",
                         ch.path or None)
    # the file's reader refused this already (naming the file); here for control hairs made in Python
    limits.check("hairs", float(e.astype(np.float64).sum()), "would grow", ch.path or None)
    whole = np.floor(e)
    u = rnd.unit(rnd.pcg4d(rnd.fold_id(ch.triangle_id), np.uint32(seed & 0xFFFFFFFF), np.uint32(0),
                           np.uint32(rnd.STREAM_COUNT))[0])
    return whole.astype(np.int64) + (u < (e - whole)).astype(np.int64)


def hair_index(n: np.ndarray, rows: np.ndarray | None = None):
    """Hairs of the triangles ``rows`` (default all), in order: (triangle row (H,) int64, k (H,) uint32)."""
    if rows is None:
        rows = np.arange(len(n))
    c = n[rows]
    tri = np.repeat(rows, c)
    starts = np.cumsum(c) - c
    k = np.arange(len(tri), dtype=np.int64) - np.repeat(starts, c)
    return tri, k.astype(np.uint32)


def blocks(n: np.ndarray, max_hairs: int):
    """Split the triangles into consecutive runs of at most ``max_hairs`` hairs (at least one triangle)."""
    T = len(n)
    if T == 0:
        return
    csum = np.cumsum(n)
    start = 0
    while start < T:
        base = csum[start - 1] if start else 0
        stop = int(np.searchsorted(csum, base + max_hairs, side="right"))
        stop = max(stop, start + 1)
        yield np.arange(start, min(stop, T))
        start = stop


def unpack(buf: np.ndarray, H: int) -> dict:
    """Field views of an output buffer laid out field after field (each field (H, c) contiguous)."""
    out = {}
    for name, (off, c) in OFFSETS.items():
        out[name] = buf[H * off: H * (off + c)].reshape((H,) + SHAPES[name])
    return out
