"""The plain numpy implementation of the interpolation (thesis §5.3): the reference the Dr.Jit kernel
is tested against, bit for bit, and the benchmark's baseline.

Per hair k of triangle t: ``(hx, hy, hz, hw) = pcg4d(id_t, seed, k, HAIR)``; ``a, b = u(hx), u(hy)``;
Nalu fold ``if a + b > 1: a, b = 1 − a, 1 − b``; ``c = 1 − a − b``; every point attribute
``v = a·v1 + b·v2 + c·v3`` (float32, in that order), the normal renormalised; ``rand = u(hz)``.
"""

from __future__ import annotations

import numpy as np

from .. import random as rnd
from .sampling import N_IN, N_OUT, NORMAL, OFFSETS, Packed, unpack


def barycentric(fid: np.ndarray, seed: int, k: np.ndarray):
    """Per hair: (a, b, c, rand, rank) float32, from the triangle's folded id and the hair's counter."""
    hx, hy, hz, hw = rnd.pcg4d(fid, np.uint32(seed & 0xFFFFFFFF), k, np.uint32(rnd.STREAM_HAIR))
    a, b = rnd.unit(hx), rnd.unit(hy)
    fold = a + b > np.float32(1)
    a = np.where(fold, np.float32(1) - a, a)
    b = np.where(fold, np.float32(1) - b, b)
    c = np.float32(1) - a - b
    return a, b, c, rnd.unit(hz), rnd.unit(hw)


def base(pk: Packed, tri: np.ndarray, k: np.ndarray, seed: int):
    """Interpolate the hairs (tri, k): (fields dict of views into one buffer, bary (H, 3) float32)."""
    H = len(tri)
    a, b, c, rand, _ = barycentric(pk.fid[tri], seed, k)
    corners = pk.corners[tri]
    v = (a[:, None] * pk.attr[corners[:, 0]] + b[:, None] * pk.attr[corners[:, 1]]
         + c[:, None] * pk.attr[corners[:, 2]])
    n = v[:, NORMAL:NORMAL + 3]
    length = np.sqrt(n[:, 0] * n[:, 0] + n[:, 1] * n[:, 1] + n[:, 2] * n[:, 2])
    v[:, NORMAL:NORMAL + 3] = n / np.maximum(length, np.float32(1e-30))[:, None]
    buf = np.empty(H * N_OUT, np.float32)
    for name, (off, cnt) in OFFSETS.items():
        dst = buf[H * off: H * (off + cnt)].reshape(H, cnt)
        dst[:] = rand[:, None] if name == "rand" else v[:, off:off + cnt]
    assert off + cnt == N_OUT and N_IN == N_OUT - 1
    return unpack(buf, H), np.stack([a, b, c], axis=1)
