"""Counter-based random numbers: the one place the groom (and gerrycurl) draw their randomness.

The thesis' ``f_r(p + S)`` (§4.2) is Houdini's ``rand``: a pure function of a seed, so the same point id
gives the same number on every frame and every run, with no state and no order dependence. Here it is
a 32-bit integer hash (Wellons' "lowbias32", a good avalanche with two multiplies), so the same numbers
can be made in numpy, in Dr.Jit (``UInt32`` arithmetic wraps the same way) and in GLSL::

    lowbias32(x):  x ^= x >> 16; x *= 0x7feb352d; x ^= x >> 15; x *= 0x846ca68b; x ^= x >> 16
    key(k, stream) = lowbias32(lowbias32(k) + stream * 0x9e3779b9)      (all mod 2^32)
    f_r(k, stream) = (key(k, stream) >> 8) * 2^-24                      in [0, 1), 2^24 levels

``k`` is ``p + S`` (point id plus the user's seed, as the thesis writes it), ``stream`` names what the
number is for (one independent stream per groom parameter, see ``STREAMS``), so length and bend of the
same hair are not correlated.
"""

from __future__ import annotations

import numpy as np

M32 = 0xFFFFFFFF
GOLDEN = 0x9E3779B9

# stream ids: one per random use. Never renumber (they are part of what makes a groom reproducible).
STREAMS = {
    "length": 1, "bend": 2, "twist": 3, "orientation": 4, "colour": 5,
    "guard_count": 16, "guard_a": 17, "guard_b": 18, "guard_length": 19, "guard_bend": 20,
    "guard_twist": 21, "guard_orientation": 22,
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
