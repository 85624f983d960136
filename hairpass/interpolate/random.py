"""Counter-based random numbers, bit-identical in numpy and in Dr.Jit.

Every random number of the interpolation is a pure function of (triangle id, seed, counter, stream):
no state, no order dependence. So the same control file gives the same hairs whichever backend runs,
however the triangles are split into blocks, and on every frame of an animation (a triangle's id and
rest area never change, hence neither do its hair count and barycentric coordinates: no popping).

The hash is ``pcg4d`` of Jarzynski & Olano, "Hash Functions for GPU Rendering" (JCGT 2020): four
32-bit words in, four well-mixed 32-bit words out, only integer multiply, add, xor and shift, all of
which wrap mod 2^32 identically in numpy's uint32 and Dr.Jit's UInt32.

Streams (the fourth input word) keep unrelated uses apart (the constants below). The groom stage
may use the same functions for its own per-point randomness.
"""

from __future__ import annotations

import numpy as np

STREAM_HAIR = 0    # per hair k of a triangle: a, b (barycentric), rand, LOD rank
STREAM_COUNT = 1   # per triangle (k = 0): the stochastic rounding of density × rest area
STREAM_CLUMP = 2   # per clump: strength noise and offset
STREAM_PARAM = 3   # per hair: the parameter-space mode's own randomness

_TO_UNIT = np.float32(1.0 / (1 << 24))


def fold_id(triangle_id) -> np.ndarray:
    """(T,) int64 ids → uint32 words: the low word xor the high word times the golden ratio."""
    t = np.asarray(triangle_id, np.int64).view(np.uint64)
    lo = (t & np.uint64(0xFFFFFFFF)).astype(np.uint32)
    hi = (t >> np.uint64(32)).astype(np.uint32)
    return lo ^ (hi * np.uint32(0x9E3779B9))


def pcg4d(x, y, z, w):
    """numpy uint32 arrays (broadcast) → four uint32 arrays."""
    with np.errstate(over="ignore"):
        x, y, z, w = (np.asarray(v, np.uint32) * np.uint32(1664525) + np.uint32(1013904223) for v in (x, y, z, w))
        x, y, z, w = np.broadcast_arrays(x, y, z, w)
        x = x + y * w; y = y + z * x; z = z + x * y; w = w + y * z
        x = x ^ (x >> np.uint32(16)); y = y ^ (y >> np.uint32(16))
        z = z ^ (z >> np.uint32(16)); w = w ^ (w >> np.uint32(16))
        x = x + y * w; y = y + z * x; z = z + x * y; w = w + y * z
    return x, y, z, w


def unit(h) -> np.ndarray:
    """uint32 → float32 in [0, 1): the top 24 bits, exactly representable."""
    return (np.asarray(h, np.uint32) >> np.uint32(8)).astype(np.float32) * _TO_UNIT


def uniform4(folded_id, seed: int, counter, stream: int):
    """Four float32 uniforms in [0, 1) per (triangle, counter) of one stream."""
    return tuple(unit(h) for h in pcg4d(folded_id, np.uint32(seed & 0xFFFFFFFF), counter, np.uint32(stream)))


# ---- the same hash in Dr.Jit (the kernel calls these with dr.llvm.UInt32 arrays) ----------------

def pcg4d_jit(dr, x, y, z, w):
    U = type(x)
    a, c = U(1664525), U(1013904223)
    x, y, z, w = x * a + c, y * a + c, z * a + c, w * a + c
    x = x + y * w; y = y + z * x; z = z + x * y; w = w + y * z
    x = x ^ (x >> 16); y = y ^ (y >> 16); z = z ^ (z >> 16); w = w ^ (w >> 16)
    x = x + y * w; y = y + z * x; z = z + x * y; w = w + y * z
    return x, y, z, w


def unit_jit(dr, h, Float):
    return Float(h >> 8) * float(_TO_UNIT)
