"""A 2-D bin grid that only prunes work: which primitives a query point needs to be tested against.

Primitives (hair chords, triangles) are registered, by a conservative 2-D box in the projection the
query uses (the image for camera rays, the light's view for shadow rays), in every cell the box meets.
A ray through query point q can only meet a primitive whose box contains q, so testing a point against
the primitives of its cell loses nothing: the grid changes how much is tested, never the answer.
"""

from __future__ import annotations

import numpy as np


class Grid:
    """Cells of side ``cell`` from ``origin``, ``shape`` = (nx, ny) cells; primitives by their boxes
    lo, hi: (N, 2). ``prim[start[c]:start[c + 1]]`` are the primitives registered in cell c, in
    increasing order (so one hair's chords lie together)."""

    def __init__(self, lo, hi, origin, cell: float, shape):
        self.origin = np.asarray(origin, np.float64)
        self.cell = float(cell)
        self.nx, self.ny = int(shape[0]), int(shape[1])
        lo = (np.asarray(lo, np.float64) - self.origin) / self.cell
        hi = (np.asarray(hi, np.float64) - self.origin) / self.cell
        i0 = np.clip(np.floor(lo[:, 0]), 0, self.nx).astype(np.int64)
        j0 = np.clip(np.floor(lo[:, 1]), 0, self.ny).astype(np.int64)
        i1 = np.clip(np.floor(hi[:, 0]) + 1, 0, self.nx).astype(np.int64)   # exclusive
        j1 = np.clip(np.floor(hi[:, 1]) + 1, 0, self.ny).astype(np.int64)
        w = np.maximum(i1 - i0, 0)
        h = np.maximum(j1 - j0, 0)
        n = w * h
        prim = np.repeat(np.arange(len(n), dtype=np.int64), n)
        k = np.arange(n.sum(), dtype=np.int64) - np.repeat(np.cumsum(n) - n, n)
        ci = i0[prim] + k % np.maximum(w[prim], 1)
        cj = j0[prim] + k // np.maximum(w[prim], 1)
        cid = cj * self.nx + ci
        order = np.argsort(cid, kind="stable")
        self.prim = prim[order]
        self.start = np.searchsorted(cid[order], np.arange(self.nx * self.ny + 1))
        self.count = np.diff(self.start)

    def cells(self, q: np.ndarray) -> np.ndarray:
        """(N,) int64 cell index of points q (N, 2); −1 outside the grid."""
        f = (np.asarray(q, np.float64) - self.origin) / self.cell
        i = np.floor(f[:, 0]).astype(np.int64)
        j = np.floor(f[:, 1]).astype(np.int64)
        inside = (i >= 0) & (i < self.nx) & (j >= 0) & (j < self.ny)
        return np.where(inside, j * self.nx + i, -1)

    def pairs_per_point(self, cell_of_point: np.ndarray) -> np.ndarray:
        c = np.asarray(cell_of_point, np.int64)
        return np.where(c >= 0, self.count[np.maximum(c, 0)], 0)
