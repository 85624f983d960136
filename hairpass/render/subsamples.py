"""The 32 points of a pixel that the hair's coverage masks are taken at (the A-buffer of
``glsl/render_resolve.comp.glsl``), and the table the ribbon pass reads its masks from.

The points are a Hammersley set, offsets from the pixel's centre in (-1/2, 1/2)²: point i at
x = (i + 1/2) / 32, y = (5-bit reversal of i + 1/2) / 32. A (0, 5, 2)-net in base 2: every box of the
pixel with dyadic sides and area 1/32 holds exactly one, so the share of points a straight band covers
is near its area at any angle, and every row and column of the 32 x 32 grid holds one.

The ribbon's fragment shader builds a fragment's mask from half-planes: the band between its two
edges, cut by the root and tip ends, is the AND of four. :func:`half_plane_masks` tabulates the mask of
the half-plane ``{o : o . n + d >= 0}`` for ``ANGLES`` directions n = (cos a, sin a), a = 2 pi k / ANGLES,
and ``OFFSETS`` offsets d evenly over [-REACH, REACH] (beyond: every point, or none). Looking the mask up
moves an edge by at most half a step, REACH / (OFFSETS - 1) + REACH pi / ANGLES = 0.020 px; the masks
only say how fragments of a pixel overlap, each fragment's own area is exact
(``glsl/render_ribbon.frag.glsl``).
"""

from __future__ import annotations

import numpy as np

COUNT = 32
ANGLES = 256
OFFSETS = 64
REACH = float(np.sqrt(0.5))   # the farthest a point of the pixel is from its centre


def points() -> np.ndarray:
    """(32, 2) float64 offsets from the pixel's centre; point i is bit i of a mask."""
    i = np.arange(COUNT)
    rev = np.array([int(f"{k:05b}"[::-1], 2) for k in i])
    return np.stack([(i + 0.5) / COUNT, (rev + 0.5) / COUNT], axis=1) - 0.5


def half_plane_masks() -> np.ndarray:
    """(ANGLES, OFFSETS) uint32: bit i set where point i lies in ``{o : o . n + d >= 0}``."""
    a = 2.0 * np.pi * np.arange(ANGLES) / ANGLES
    n = np.stack([np.cos(a), np.sin(a)], axis=1)                      # (A, 2)
    d = np.linspace(-REACH, REACH, OFFSETS)                           # (D,)
    inside = (points() @ n.T)[None, :, :] + d[:, None, None] >= 0.0   # (D, 32, A)
    bits = np.left_shift(np.uint64(1), np.arange(COUNT, dtype=np.uint64))
    return (inside.transpose(2, 0, 1).astype(np.uint64) * bits).sum(axis=2).astype(np.uint32)


class MaskTable:
    """:func:`half_plane_masks` as an R32UI texture (OFFSETS wide, ANGLES high) for the ribbon pass."""

    def __init__(self, ctx):
        self.texture = ctx.texture((OFFSETS, ANGLES), 1, half_plane_masks().tobytes(), dtype="u4")

    def use(self, unit: int):
        self.texture.use(location=unit)

    def release(self):
        self.texture.release()


# A band that holds no point is widened for its mask (glsl/render_ribbon.frag.glsl): to this
# half-width, about half the points' spacing (1 / sqrt(32) = 0.18 px), or, where its centre line misses
# the pixel, to reach this far into the pixel's side it grazes (a corner's triangle that deep holds
# 32 x 0.25² / 1 = 2 points on average), so that it takes the points nearest it
MIN_HALF_WIDTH = 0.1
GRAZE_DEPTH = 0.25

DEFINES = {"HP_MASK_ANGLES": ANGLES, "HP_MASK_OFFSETS": OFFSETS, "HP_MASK_REACH": REACH,
           "HP_MASK_MIN": MIN_HALF_WIDTH, "HP_MASK_DEPTH": GRAZE_DEPTH}
