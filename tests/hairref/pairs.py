"""The hot loop: expand (ray, chord) pairs from their compact description and test every pair with
``geometry.closest`` / ``tube_verdict``. Two backends run the same definition on the same pairs:

- ``numpy``: plain arrays, the readable one;
- ``drjit``: Dr.Jit's LLVM backend (through ``hairpass.jit``, which picks an LLVM ≥ 16), one fused
  kernel a chunk — about 8 times the speed on two cores. Its float64 arithmetic may contract a·b + c
  into a fused multiply-add, so a ray lying within ~1e-16 of a tube's edge may be judged differently
  (tested: the coverage of a random scene is the same to 1e-6).

``HAIRREF_BACKEND=numpy`` in the environment forces numpy; ``auto`` (the default) takes Dr.Jit when it
loads. Each function returns only the pairs that hit.
"""

from __future__ import annotations

import os

import numpy as np

from .curves import chord_to_curve, lerp
from .geometry import closest, end_ok, ray_tube_hit, tube_verdict

_JIT = None


def backend() -> str:
    """'drjit' or 'numpy', as chosen by HAIRREF_BACKEND (auto: drjit when it loads)."""
    global _JIT
    want = os.environ.get("HAIRREF_BACKEND", "auto")
    if want == "numpy":
        return "numpy"
    if _JIT is None:
        try:
            from hairpass.jit import drjit

            _JIT = drjit()
        except Exception as e:                       # noqa: BLE001 - any failure means: no Dr.Jit
            if want == "drjit":
                raise RuntimeError(f"HAIRREF_BACKEND=drjit but Dr.Jit did not load: {e}") from e
            _JIT = False
    return "drjit" if _JIT else "numpy"


def expand(n):
    """For counts n (N,): (group, k) with group i repeated n[i] times and k = 0..n[i]−1 within it."""
    group = np.repeat(np.arange(len(n), dtype=np.int64), n)
    return group, np.arange(len(group), dtype=np.int64) - np.repeat(np.cumsum(n) - n, n)


class Chords:
    """The chords' arrays for the chosen backend (uploaded once for Dr.Jit)."""

    def __init__(self, seg, which: str):
        self.seg = seg
        self.which = which
        if which == "drjit":
            from drjit.llvm import Bool, Float64, UInt32

            f = lambda a: Float64(np.ascontiguousarray(a, np.float64))
            self.A = tuple(f(seg.A[:, i]) for i in range(3))
            self.B = tuple(f(seg.B[:, i]) for i in range(3))
            self.tA, self.tB, self.u1, self.u2, self.rA, self.rB = (
                f(x) for x in (seg.tA, seg.tB, seg.u1, seg.u2, seg.rA, seg.rB))
            self.near0, self.near1 = Bool(seg.near0), Bool(seg.near1)
            self.hair = UInt32(seg.hair.astype(np.uint32))
            # per hair: root point, root tangent, tip point, tip tangent, 3 components each
            self.ends = [tuple(f(seg.ends[:, k, j, i]) for i in range(3)) for k in (0, 1) for j in (0, 1)]


def _jit_expand(counts):
    """Dr.Jit (group, k) of counts (all > 0): group by an inclusive prefix sum of marks at the starts."""
    dr = _JIT
    from drjit.llvm import UInt32

    starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.uint32)
    total = int(np.sum(counts))
    marks = dr.zeros(UInt32, total)
    if len(starts) > 1:
        dr.scatter_add(marks, UInt32(1), UInt32(starts[1:]))
    group = dr.cumsum(marks)
    k = dr.arange(UInt32, total) - dr.gather(UInt32, UInt32(starts), group)
    return group, k


def _jit_test(ch: Chords, o, d, s_lo, s_hi, sg):
    """``geometry.ray_tube_hit`` in Dr.Jit: the same functions on gathered components."""
    dr = _JIT
    from drjit.llvm import Bool, Float64, UInt32

    g = lambda c: dr.gather(Float64, c, sg)
    dist2, s, u = closest(dr.select, o, d, s_lo, s_hi, tuple(map(g, ch.A)), tuple(map(g, ch.B)))
    tA, tB = g(ch.tA), g(ch.tB)
    t = tA + chord_to_curve(dr.select, u, g(ch.u1), g(ch.u2)) * (tB - tA)
    r = lerp(g(ch.rA), g(ch.rB), tA, tB, t)
    near0, near1 = dr.gather(Bool, ch.near0, sg), dr.gather(Bool, ch.near1, sg)
    h = dr.gather(UInt32, ch.hair, sg)
    end = lambda k, active: tuple(dr.gather(Float64, c, h, active) for c in ch.ends[k])
    ok0 = end_ok(o, d, end(0, near0), end(1, near0))
    ok1 = end_ok(o, d, end(2, near1), end(3, near1))
    hit = tube_verdict(dist2, r, near0, near1, ok0, ok1)
    return hit, s, t


def camera_hits(ch: Chords, d, items, X0, Y0, nX, nY, rect, nx, ny, m, spp):
    """Camera rays (origin 0, directions d (N, 3) of a tile's samples) against chords ``items`` (M,),
    each with the m samples of each strata cell X0..X0+nX−1 × Y0..Y0+nY−1 of the tile its box meets
    (the sample numbering of ``trace._Screen``). Returns the hits' (sample, chord, t, s), numpy."""
    tx, ty, tw, th = rect
    keep = (nX > 0) & (nY > 0)
    items, X0, Y0, nX, nY = items[keep], X0[keep], Y0[keep], nX[keep], nY[keep]
    empty = (np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0), np.zeros(0))
    if len(items) == 0:
        return empty
    if ch.which == "numpy":
        g, k = expand(nX * nY * m)
        j, k = k % m, k // m
        X = X0[g] + k % nX[g]
        Y = Y0[g] + k // nX[g]
        sample = ((Y // ny) * tw + X // nx) * spp + ((Y % ny) * nx + X % nx) * m + j
        sg = items[g]
        h, s, t = ray_tube_hit(np.zeros((1, 3)), d[sample], 0.0, np.inf, ch.seg, sg)
        return sample[h], sg[h], t[h], s[h]
    dr = _JIT
    from drjit.llvm import Float64, UInt32

    u = lambda a: UInt32(np.ascontiguousarray(a, np.uint32))
    g, k = _jit_expand(nX * nY * m)
    j, k = k % m, k // m                     # m: a constant, so no division by a variable
    w = dr.gather(UInt32, u(nX), g)
    # k div w by floating point (exact for these small integers): an integer division by a variable
    # traps on the vector's idle lanes, where the gathered w is 0
    row = UInt32(dr.floor((Float64(k) + 0.5) / Float64(dr.maximum(w, 1))))
    X = dr.gather(UInt32, u(X0), g) + (k - row * w)
    Y = dr.gather(UInt32, u(Y0), g) + row
    sample = ((Y // ny) * tw + X // nx) * spp + ((Y % ny) * nx + X % nx) * m + j
    sg = dr.gather(UInt32, u(items), g)
    dj = tuple(Float64(np.ascontiguousarray(d[:, i])) for i in range(3))
    dd = tuple(dr.gather(Float64, c, sample) for c in dj)
    hit, s, t = _jit_test(ch, (0.0, 0.0, 0.0), dd, 0.0, float("inf"), sg)
    dr.eval(hit, s, t, sample, sg)
    idx = dr.compress(hit)
    out = [dr.gather(type(x), x, idx) for x in (sample, sg, t, s)]
    dr.eval(*out)
    return (out[0].numpy().astype(np.int64), out[1].numpy().astype(np.int64), out[2].numpy(), out[3].numpy())


def shadow_hits(ch: Chords, X, d, s_lo, s_hi, start, count, prim):
    """Shadow rays from points X (N, 3) along d (N, 3) or one direction (3,), s in [s_lo, s_hi (N,)],
    against the chords prim[start[i]:start[i] + count[i]] for point i. Returns the hits' (point, chord,
    t), numpy."""
    keep = count > 0
    pts = np.flatnonzero(keep)
    if len(pts) == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0)
    start, count = start[keep], count[keep]
    one_dir = np.ndim(d) == 1
    if ch.which == "numpy":
        g, k = expand(count)
        sg = prim[start[g] + k]
        p = pts[g]
        dd = np.asarray(d)[None] if one_dir else d[p]
        h, s, t = ray_tube_hit(X[p], dd, s_lo, s_hi[p], ch.seg, sg)
        return p[h], sg[h], t[h]
    dr = _JIT
    from drjit.llvm import Float64, UInt32

    u = lambda a: UInt32(np.ascontiguousarray(a, np.uint32))
    f = lambda a: Float64(np.ascontiguousarray(a, np.float64))
    g, k = _jit_expand(count)
    sg = dr.gather(UInt32, u(prim), dr.gather(UInt32, u(start), g) + k)
    o = tuple(dr.gather(Float64, f(X[pts, i]), g) for i in range(3))
    if one_dir:
        dd = tuple(float(x) for x in d)
    else:
        dd = tuple(dr.gather(Float64, f(d[pts, i]), g) for i in range(3))
    hi = dr.gather(Float64, f(s_hi[pts]), g)
    hit, _, t = _jit_test(ch, o, dd, float(s_lo), hi, sg)
    dr.eval(hit, t, g, sg)
    idx = dr.compress(hit)
    out = [dr.gather(type(x), x, idx) for x in (g, sg, t)]
    dr.eval(*out)
    return pts[out[0].numpy().astype(np.int64)], out[1].numpy().astype(np.int64), out[2].numpy()
