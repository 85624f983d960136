"""Whole hairs behind the skin left out of the camera's ribbon pass (host side, numpy).

The ribbon pass holds each hair fragment out against the skin's depth (the skin pass's holdout, window
z; the compute rasteriser's per-pixel test, the rasteriser's early depth test): a fragment at or behind
it is dropped before its coverage is taken, but its hair's rows are still made and its pixels walked.
On a furred creature about 40 % of the hairs are on the far side (Spot at 300k hairs: 41 %). A hair
none of whose fragments can pass is left out of every tile's draw instead, as the deep shadow pass
leaves out the hairs behind the skin from the light (:mod:`hairpass.shadow.cull`, whose depth pyramid
this uses):

* its fragments lie in its screen bounds (:func:`hairpass.render.ribbons.footprint`, which the tiles'
  cull trusts already), taken one pixel wider for the pixel a centre on the bound falls in;
* a fragment's window depth is interpolated between its rows' (weights in [0, 1]), and a row's is that
  of a point of the curve (inside its control points' hull, so its clip w is at least theirs least)
  moved toward the eye by the depth bias, ``depth_bias x max(w sqrt(1 + off^2), min_width w_clip /
  f)`` in world units (``render_ribbon_rows.glsl``; ``off`` at most the bounds' farthest corner from
  the principal point over f), which lowers clip w by at most that times ``|view_proj[3, :3]|``;
* the projection's window depth is ``0.5 (A + B / w) + 0.5`` with B < 0 (a perspective camera:
  ``view_proj``'s depth row is A times its w row plus B), increasing in w; so every fragment is at
  least as deep as that of the least w.

The hair is left out where that depth is beyond the most the skin's depth reaches over its bounds
(:func:`hairpass.shadow.cull.rect_max`) by more than :data:`EPS` (float32 rounding on the GPU is
~1e-7 there, a 24-bit depth step 6e-8): each hair left out could only have made fragments the holdout
drops, so the lists, and every pixel, are the same (``tests/test_render_holdout.py``; the benchmark's
300k frame compared layer for layer too).
"""

from __future__ import annotations

import numpy as np

from .. import parallel
from ..shadow import cull

EPS = 1e-6   # window depth: the margin past the skin's most before a hair is left out (16 steps of a 24-bit depth)


def hidden(P: np.ndarray, width: np.ndarray, bounds: np.ndarray, view, depth: np.ndarray, depth_bias: float,
           min_width: float) -> np.ndarray:
    """(H,) bool: the hairs that can only make fragments the skin holds out.

    P: (H, 4, 3) control points; width: (H, 2) root and tip widths; bounds: (H, 4) their
    :func:`~hairpass.render.ribbons.footprint` bounds (GL pixels, y up; empty where the ribbon pass
    culls the hair itself); view: the camera's View; depth: (h, w) the skin's window depth, GL
    orientation, 1 where there is none, the frame's pixels from (0, 0); ``depth_bias``, ``min_width``:
    ``[render]``'s. All False where the camera is not a perspective one or there is no skin."""
    M = np.asarray(view.view_proj, np.float64)
    wrow = M[3, :3]
    A = float(M[2, :3] @ wrow / max(float(wrow @ wrow), 1e-300))
    B = float(M[2, 3] - A * M[3, 3])
    if len(P) == 0 or not np.allclose(M[2, :3], A * wrow, rtol=1e-9, atol=1e-12) or B >= 0 or depth.min() >= 1.0:
        return np.zeros(len(P), bool)
    levels = cull.pyramid(depth)
    Hd, Wd = depth.shape

    def part(lo, hi):   # a core's hairs, cull.CHUNK at a time (the float64 temporaries stay small)
        return np.concatenate([_hidden(P[i:min(i + cull.CHUNK, hi)], width[i:min(i + cull.CHUNK, hi)],
                                       bounds[i:min(i + cull.CHUNK, hi)], view, M, A, B, levels, (Wd, Hd),
                                       depth_bias, min_width) for i in range(lo, hi, cull.CHUNK)])
    return np.concatenate(parallel.map_parts(len(P), part, min_part=1 << 15))


def _hidden(P, width, bounds, view, M, A, B, levels, size, depth_bias, min_width) -> np.ndarray:
    """:func:`hidden` of one part of the hairs."""
    Wd, Hd = size
    f = float(view.focal_px)
    px, py = (float(v) for v in view.principal_px)
    P = np.asarray(P, np.float64)
    w = P[..., 0] * M[3, 0] + P[..., 1] * M[3, 1] + P[..., 2] * M[3, 2] + M[3, 3]   # (n, 4) clip w
    w_lo, w_hi = cull.min4(w), cull.max4(w)
    b = np.asarray(bounds, np.float64)
    dx = np.maximum(np.abs(b[:, 0] - px), np.abs(b[:, 2] - px))
    dy = np.maximum(np.abs(b[:, 1] - py), np.abs(b[:, 3] - py))
    stretch = np.sqrt(1.0 + (dx * dx + dy * dy) / (f * f))
    widest = np.asarray(width, np.float64).max(axis=1)
    bias = depth_bias * np.maximum(widest * stretch, min_width * w_hi / f)
    w_lo = w_lo - (1.0 + 1e-6) * float(np.linalg.norm(M[3, :3])) * bias
    ok = (w_lo > 1e-6) & (b[:, 0] <= b[:, 2]) & np.isfinite(b).all(axis=1)
    out = np.zeros(len(P), bool)
    if not ok.any():
        return out
    z = 0.5 * (A + B / w_lo[ok]) + 0.5
    bb = b[ok]
    x0 = np.clip(np.floor(bb[:, 0]) - 1, 0, Wd - 1).astype(np.int32)
    x1 = np.clip(np.floor(bb[:, 2]), 0, Wd - 1).astype(np.int32)
    y0 = np.clip(np.floor(bb[:, 1]) - 1, 0, Hd - 1).astype(np.int32)
    y1 = np.clip(np.floor(bb[:, 3]), 0, Hd - 1).astype(np.int32)
    skin = cull.rect_max(levels, x0, y0, x1, y1).astype(np.float64)
    out[np.flatnonzero(ok)] = z > skin + EPS   # (a hair outside the frame is in no tile either way)
    return out
