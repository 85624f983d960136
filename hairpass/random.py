"""Counter-based random numbers: the one place hairpass draws its randomness.

Every random number in hairpass is a pure function of integers — a point id, a triangle id, a seed, a
counter, a stream — with no state and no order dependence, so the same inputs give the same hairs on
every frame, every run and every backend (numpy, Dr.Jit, GLSL). Two hashes, for two shapes of use:

* ``lowbias32`` (Chris Wellons): one uint32 in, one out. The groom's ``f_r(p + S)`` (thesis §4.2,
  Houdini's ``rand``) and the shading noise (``glsl/noise.glsl``'s ``hp_hash``)::

    lowbias32(x):  x ^= x >> 16; x *= 0x7feb352d; x ^= x >> 15; x *= 0x846ca68b; x ^= x >> 16
    key(k, stream) = lowbias32(lowbias32(k) + stream * 0x9e3779b9)      (all mod 2^32)
    f_r(k, stream) = (key(k, stream) >> 8) * 2^-24                      in [0, 1), 2^24 levels

  ``k`` is ``p + S`` (point id plus the user's seed, as the thesis writes it); ``stream`` names what the
  number is for (``STREAMS``), so the length and the bend of one hair are not correlated.

* ``pcg4d`` (Jarzynski & Olano, "Hash Functions for GPU Rendering", JCGT 2020): four words in, four
  well-mixed words out — the interpolation's four numbers per hair (two barycentrics, ``rand``, the LOD
  rank) from (triangle id, seed, counter, stream) in one call, bit-identical in numpy's uint32 and Dr.Jit's
  UInt32 (``pcg4d_jit``). A triangle's id and rest area never change between frames, so neither do its
  hair count and barycentric coordinates: no popping.
"""

from __future__ import annotations

import numpy as np

M32 = 0xFFFFFFFF
GOLDEN = 0x9E3779B9

# ---- lowbias32: the groom's f_r and the shading noise ------------------------------------------

# groom stream ids: one per random use. Never renumber (they are part of what makes a groom reproducible).
STREAMS = {
    "length": 1, "bend": 2, "twist": 3, "orientation": 4, "colour": 5,
    "guard_count": 16, "guard_a": 17, "guard_b": 18, "guard_length": 19, "guard_bend": 20,
    "guard_twist": 21, "guard_orientation": 22,
    "curves": 32,  # Hairs.rand of hair from other tools (HAIR, USD, RIB files), by hair index
}


def lowbias32(x) -> np.ndarray:
    """The integer hash, on uint32 arrays (wrapping arithmetic)."""
    x = np.asarray(x, np.uint32).copy()
    x ^= x >> np.uint32(16)
    x *= np.uint32(0x7FEB352D)
    x ^= x >> np.uint32(15)
    x *= np.uint32(0x846CA68B)
    x ^= x >> np.uint32(16)
    return x


def key(k, stream: int | str = 0) -> np.ndarray:
    """uint32 hash of counter ``k`` (any integer array, taken mod 2^32) in stream ``stream``."""
    s = STREAMS[stream] if isinstance(stream, str) else int(stream)
    k32 = (np.asarray(k, np.int64) & M32).astype(np.uint32)
    with np.errstate(over="ignore"):
        return lowbias32(lowbias32(k32) + np.uint32((s * GOLDEN) & M32))


def uniform(k, stream: int | str = 0) -> np.ndarray:
    """f_r(k): float32 in [0, 1) from counter ``k`` (e.g. point id + seed) and ``stream``."""
    return ((key(k, stream) >> np.uint32(8)).astype(np.float32) * np.float32(1.0 / (1 << 24)))


def f_r(point_id, seed: int, stream: int | str = "length") -> np.ndarray:
    """The thesis' f_r(p + S) for point ids ``p`` and seed ``S``."""
    return uniform(np.asarray(point_id, np.int64) + int(seed), stream)

# ---- pcg4d: the interpolation's per-hair numbers ----------------------------------------------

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
