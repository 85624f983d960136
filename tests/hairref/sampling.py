"""Seeded stratified jitter, computed from a hash of (seed, pixel, sample) rather than drawn from a stream.

Because every sample is a function of the full frame's pixel index, a window (a crop) traces exactly
the samples the full frame would trace in those pixels, and the tiling of the work never changes a
sample. The hash is SplitMix64's finaliser (Steele, Lea & Flood 2014) on a counter; its 53 top bits
make a double in [0, 1).
"""

from __future__ import annotations

import numpy as np

_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)


def _mix(x: np.ndarray) -> np.ndarray:
    x = x.astype(np.uint64, copy=True)
    with np.errstate(over="ignore"):
        x ^= x >> np.uint64(30)
        x *= _M1
        x ^= x >> np.uint64(27)
        x *= _M2
        x ^= x >> np.uint64(31)
    return x


def uniform(seed: int, counter: np.ndarray, dim: int) -> np.ndarray:
    """(N,) float64 in [0, 1): independent uniforms for each counter value, one stream per ``dim``."""
    base = np.uint64((int(seed) * 0x632BE59BD9B4E019 + (dim + 1) * 0xD1B54A32D192ED03) % (1 << 64))
    with np.errstate(over="ignore"):
        x = _mix(_mix(np.asarray(counter, np.uint64) * _GOLDEN + base))
    return (x >> np.uint64(11)).astype(np.float64) * (1.0 / (1 << 53))


def strata(spp: int) -> tuple[int, int]:
    """(nx, ny) with nx * ny == spp and ny the largest divisor of spp not above sqrt(spp)."""
    if spp < 1:
        raise ValueError(f"spp = {spp}: need at least one sample per pixel")
    ny = int(np.floor(np.sqrt(spp)))
    while spp % ny:
        ny -= 1
    return spp // ny, ny


def pixel_samples(px: np.ndarray, py: np.ndarray, width: int, spp: int, seed: int, grid=None):
    """Jittered sample positions of pixels (px, py) (integer arrays, full-frame pixels, row 0 at the top):
    returns (x, y), each (len(px), spp) float64 in pixel units. The pixel [i, i+1] x [j, j+1] is cut
    into ``grid`` = (nx, ny) strata (default ``strata(spp)``: one sample each), m = spp / (nx ny)
    samples each; sample k lies uniformly in stratum c = k div m, column c mod nx, row c div nx.
    ``grid`` = (1, 1) is plain uniform jitter over the pixel."""
    nx, ny = strata(spp) if grid is None else grid
    m = spp // (nx * ny)
    if m * nx * ny != spp:
        raise ValueError(f"spp = {spp} is not a multiple of the {nx} x {ny} strata")
    px = np.asarray(px, np.int64)
    py = np.asarray(py, np.int64)
    k = np.arange(spp, dtype=np.int64)
    counter = ((py * width + px)[:, None] * spp + k[None, :]).ravel()
    ux = uniform(seed, counter, 0).reshape(len(px), spp)
    uy = uniform(seed, counter, 1).reshape(len(px), spp)
    c = k // m
    sx = (c % nx)[None, :]
    sy = (c // nx)[None, :]
    return px[:, None] + (sx + ux) / nx, py[:, None] + (sy + uy) / ny
