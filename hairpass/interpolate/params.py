"""Parameter-space interpolation (thesis §5.4, Fig. 5.2): grow every hair at render time.

Interpolating control points makes a hair between a randomly bent control hair and straight ones
bent in proportion to its barycentric weight (Fig. 5.2): the control hair's randomness leaks into its
neighbours. This mode instead interpolates the groom's parameters *before* their randomness, draws
each hair's own randomness, and grows the hair with the groom's own function
(:func:`hairpass.groom.grow`), "doing what Houdini does to create the control hairs but doing it at
render time".

Per point the groom saves (``ControlHairs.params``, with ``save_params = true`` in ``[groom]``): ``length_value`` (Lmax),
``length_random``, ``bend_value``, ``bend_random``, ``bend_rolloff``, ``twist_value``, ``twist_random``,
``twist_rolloff``, ``orientation_value``, ``orientation_random``, ``direction`` and ``bend_direction``
(the combed growth and the bend direction in the point's local frame) and ``frame`` (that local frame
in this frame's pose: rows tangent, bitangent, normal). Per hair, with barycentric weights w:

| quantity | formula |
|---|---|
| scalars (Lmax, R, bend, …) | `v = Σ wᵢ vᵢ` (float64) |
| directions | each point's growth and bend directions turned by its base orientation about its normal, taken to object space, `d = Σ wᵢ dᵢ`; the normal `n = normalize(Σ wᵢ nᵢ)` |
| own randomness | `r = u(pcg4d(fold(id), seed, k, PARAM))`: 4 uniforms per hair k of triangle id |
| length | `L = Lmax − r.x · R_len · Lmax` (the groom's formula, DESIGN) |
| bend, twist | `b = bend · (1 − r.y · R_bend)`, `t = twist · (1 − r.z · R_twist)` |
| orientation | `o = (r.w − ½) · R_orient` about n (the base orientation is in d already) |
| the hair | `root + grow(L, b, ρ_b, t, ρ_t, o, d, bend dir) ` in the frame (e₁, e₂, n) at the root |

The root is the hair's interpolated root (the same point the control-point mode uses, so smooth roots,
clumping and level of detail apply after growing). ``grow`` is rotation-equivariant, so the frame's
tangent is arbitrary: ``(e₁, e₂)`` is Duff et al. 2017's orthonormal basis of n. With zero randomness a
hair at a control hair's root (w = 1) is that control hair (tests: within 1e-5 of its length).

The interpolation of the parameters is numpy on both backends (its inputs, barycentrics and draws,
are the same bits on both). The growing is the groom's numpy ``grow`` on the "numpy" backend (the
reference) and :func:`grow_jit`, the same function as one Dr.Jit kernel in float32, on "jit": the two
agree to 2e-5 of a hair's length over the groom's whole parameter range (1e-6 for ordinary fur), not
bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import random as rnd
from ..errors import InputError
from ..groom import deform
from ..groom import grow as grow_numpy
from ..jit import drjit
from ..model import ControlHairs

SCALARS = ("length_value", "length_random", "bend_value", "bend_random", "bend_rolloff", "twist_value",
           "twist_random", "twist_rolloff", "orientation_random")
REQUIRED = SCALARS + ("orientation_value", "direction", "bend_direction", "frame")
WIDTH = {"direction": 3, "bend_direction": 3, "frame": 9}
CHUNK = 32768   # hairs per call of grow: its (n, 33, 3) float64 temporaries stay ~25 MB
# how far a grown hair's CVs reach from its root, in hair lengths: the centreline stays within L, the
# fitted inner CVs overshoot for tight curls; the worst over a grid of the groom's ranges (bend ±2,
# twist ±4 turns, roll-offs 0..20) is 2.30
REACH = 2.5


@dataclass(frozen=True)
class ParamTable:
    """What each control point's hairs grow from, in this frame's pose.

    scalar: (N, 9) float64 the SCALARS, in that order
    normal: (N, 3) float64 unit surface normal of the local frame (this pose)
    direction: (N, 3) float64 unit growth direction, object space, base orientation applied
    bend_axis: (N, 3) float64 bend direction ⊥ direction (the groom's length), object space, base orientation applied
    max_length: float the longest hair this table can grow (for bounds)
    """

    scalar: np.ndarray
    normal: np.ndarray
    direction: np.ndarray
    bend_axis: np.ndarray
    max_length: float


def _unit(v):
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-300)


def _perpendicular(x, z):
    """``x`` made perpendicular to unit ``z``, with grow's choice where x ∥ z. Not normalised: a
    point whose bend direction is only the groom's tie-breaker (comb along the normal) then weighs
    little in the interpolated direction."""
    x = x - np.sum(x * z, axis=1, keepdims=True) * z
    bad = np.linalg.norm(x, axis=1) < 1e-9
    if bad.any():
        alt = np.where(np.abs(z[bad, 0:1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
        x[bad] = alt - np.sum(alt * z[bad], axis=1, keepdims=True) * z[bad]
    return x


def onb(n: np.ndarray) -> np.ndarray:
    """(H, 3, 3) rows e₁, e₂, n: a right-handed orthonormal frame around unit n (Duff et al. 2017)."""
    s = np.where(n[:, 2] >= 0, 1.0, -1.0)
    a = -1.0 / (s + n[:, 2])
    b = n[:, 0] * n[:, 1] * a
    e1 = np.stack([1 + s * n[:, 0] ** 2 * a, s * b, -s * n[:, 0]], axis=1)
    e2 = np.stack([b, s + n[:, 1] ** 2 * a, -n[:, 1]], axis=1)
    return np.stack([e1, e2, n], axis=1)


def table(ch: ControlHairs) -> ParamTable:
    """The per-point table of ``ch.params``; an InputError naming what is missing or malformed."""
    N = ch.n_points
    missing = [k for k in REQUIRED if k not in ch.params]
    if missing:
        raise InputError(
            f"parameter-space interpolation needs the groom parameters per point, and this control file "
            f"lacks {', '.join(missing)}: groom it again with save_params = true in [groom], or leave "
            "--params off", ch.path or ch.meta.get("path") or None)
    p = {}
    for k in REQUIRED:
        a = np.asarray(ch.params[k], np.float64).reshape(len(ch.params[k]), -1)
        if a.shape != (N, WIDTH.get(k, 1)) or not np.isfinite(a).all():
            raise InputError(f"groom parameter {k}: shape {a.shape} or non-finite values, expected "
                             f"({N}, {WIDTH.get(k, 1)}) finite numbers (one row per point)", ch.path or None)
        p[k] = a
    F = p["frame"].reshape(N, 3, 3)
    z = _unit(p["direction"])
    x = _perpendicular(p["bend_direction"].copy(), z)
    th = np.radians(p["orientation_value"][:, 0])
    c, s = np.cos(th), np.sin(th)

    def turn(v):  # about the local z (the surface normal), as grow's orientation does
        return np.stack([c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1], v[:, 2]], axis=1)

    scalar = np.concatenate([p[k] for k in SCALARS], axis=1)
    return ParamTable(scalar=scalar, normal=_unit(F[:, 2]), direction=np.einsum("ni,nij->nj", turn(z), F),
                      bend_axis=np.einsum("ni,nij->nj", turn(x), F),
                      max_length=float(np.abs(p["length_value"]).max(initial=0.0)))


def draws(fid: np.ndarray, seed: int, k: np.ndarray):
    """Each hair's own 4 uniforms (length, bend, twist, orientation): stream PARAM of its triangle."""
    return rnd.uniform4(fid, seed, k, rnd.STREAM_PARAM)


def hair_params(tb: ParamTable, corners: np.ndarray, bary: np.ndarray, r) -> dict:
    """Per hair (H,): the grow arguments. corners (H, 3) point indices, bary (H, 3), r the 4 draws."""
    w = bary.astype(np.float64)

    def lerp(a):  # Σ wᵢ aᵢ, written out (numpy's einsum is several times slower here)
        return (w[:, 0:1] * a[corners[:, 0]] + w[:, 1:2] * a[corners[:, 1]]) + w[:, 2:3] * a[corners[:, 2]]

    v = dict(zip(SCALARS, lerp(tb.scalar).T))
    r = [np.asarray(x, np.float64) for x in r]
    return {"length": v["length_value"] * (1 - r[0] * v["length_random"]),
            "bend": v["bend_value"] * (1 - r[1] * v["bend_random"]),
            "bend_rolloff": v["bend_rolloff"],
            "twist": v["twist_value"] * (1 - r[2] * v["twist_random"]),
            "twist_rolloff": v["twist_rolloff"],
            "orientation": (r[3] - 0.5) * v["orientation_random"],
            "normal": _unit(lerp(tb.normal)), "direction": lerp(tb.direction), "bend_direction": lerp(tb.bend_axis)}


def grow_jit(length, bend, bend_rolloff, twist, twist_rolloff, orientation, direction, bend_direction):
    """:func:`hairpass.groom.grow` as one Dr.Jit kernel (float32): the same 33 samples, trapezoid sums
    and least-squares fit, with the linear steps (fit, length, orientation) applied once to the CVs.
    Agrees with grow to float32 rounding (2e-5 of the length at worst, see the tests), not bit for bit."""

    dr = drjit()   # imports Dr.Jit (~0.3 s) once its LLVM is found: only when the kernel runs
    from drjit.llvm import Float   # after drjit(): its LLVM found first

    H = len(np.atleast_1d(length))
    keep: list = []

    def f(a):
        # full size (a size-1 input would make another kernel) and 64-byte aligned: Dr.Jit maps numpy
        # memory and writes the alignment into the kernel, so a differently aligned input recompiles it
        buf = np.empty(H + 16, np.float32)
        off = (-buf.ctypes.data % 64) // 4
        buf[off:off + H] = np.broadcast_to(np.asarray(a, np.float32), (H,))
        keep.append(buf)                  # mapped, not copied: alive until the kernel has run
        return Float(buf[off:off + H])

    L, b, rb, tw, rt, o = (f(a) for a in (length, bend, bend_rolloff, twist, twist_rolloff, orientation))
    z = [f(direction[:, i]) for i in range(3)]
    x = [f(bend_direction[:, i]) for i in range(3)]

    def dot(u, v):
        return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]

    def unit(u):
        n = dr.maximum(dr.sqrt(dot(u, u)), 1e-20)
        return [c / n for c in u]

    z = unit(z)
    d = dot(x, z)
    size = dr.sqrt(dot(x, x))
    x = [x[i] - d * z[i] for i in range(3)]
    # bend along the growth: grow's choice of perpendicular (its 1e-9 in float64 ~ float32's rounding)
    bad = dr.sqrt(dot(x, x)) < 1e-9 + 1e-6 * size
    far = dr.abs(z[0]) < 0.9
    zero, one = dr.zeros(Float, H), dr.full(Float, 1.0, H)
    alt = [dr.select(far, one, zero), dr.select(far, zero, one), zero]
    da = dot(alt, z)
    x = unit([dr.select(bad, alt[i] - da * z[i], x[i]) for i in range(3)])
    y = [z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2], z[0] * x[1] - z[1] * x[0]]

    S, FIT, B3 = deform._S, deform._FIT, deform._B[:, 3]
    ds = float(S[1] - S[0])
    eb, et = 1.0 + rb, 1.0 + rt
    a = c = sa_prev = zero
    ca_prev = one
    acc = [[zero] * 3 for _ in range(2)]                         # Σ FIT[k, m] · (a cos ψ, a sin ψ, c)_m
    for m in range(1, len(S)):                                   # sample 0 is the root, (0, 0, 0)
        lg = float(np.log2(1.0 - S[m])) if S[m] < 1 else None
        wb = 1.0 - dr.exp2(eb * lg) if lg is not None else one
        wt = 1.0 - dr.exp2(et * lg) if lg is not None else one
        sa, ca = dr.sincos(b * (np.pi / 2) * wb)
        a = a + 0.5 * (sa + sa_prev) * ds
        c = c + 0.5 * (ca + ca_prev) * ds
        sa_prev, ca_prev = sa, ca
        sp, cp = dr.sincos(2 * np.pi * tw * wt)
        canon = (a * cp, a * sp, c)
        for k in range(2):
            for j in range(3):
                acc[k][j] = acc[k][j] + float(FIT[k, m]) * canon[j]
    tip = canon                                                   # the last sample: the tip
    fb = [float(FIT[k] @ B3) for k in range(2)]                   # the tip's share of the fit, pinned out
    canon_cvs = [[acc[k][j] - fb[k] * tip[j] for j in range(3)] for k in range(2)] + [list(tip)]
    so, co = dr.sincos(o * (np.pi / 180))
    out = []
    for cv in canon_cvs:
        p = [L * (cv[0] * x[i] + cv[1] * y[i] + cv[2] * z[i]) for i in range(3)]
        out += [co * p[0] - so * p[1], so * p[0] + co * p[1], p[2]]
    dr.eval(*out)
    res = np.zeros((H, 4, 3), np.float32)
    res[:, 1:, :] = np.stack([np.asarray(v) for v in out], axis=1).reshape(H, 3, 3)
    return res


def grow_hairs(tb: ParamTable, root: np.ndarray, corners: np.ndarray, bary: np.ndarray, r,
               backend: str = "numpy") -> np.ndarray:
    """(H, 4, 3) float32 hairs grown at ``root`` (H, 3) from the interpolated parameters and draws r;
    ``backend`` "numpy" grows with the groom's own grow, "jit" with :func:`grow_jit`."""

    grow = grow_jit if backend == "jit" else grow_numpy
    H = len(root)
    out = np.empty((H, 4, 3), np.float32)
    r = [np.asarray(x) for x in r]
    chunk = CHUNK if backend != "jit" else 8 * CHUNK
    for lo in range(0, H, chunk):
        sl = slice(lo, min(lo + chunk, H))
        q = hair_params(tb, corners[sl], bary[sl], [x[sl] for x in r])
        F = onb(q["normal"])                                      # rows e₁, e₂, n
        local = grow(q["length"], q["bend"], q["bend_rolloff"], q["twist"], q["twist_rolloff"],
                     q["orientation"], direction=(F @ q["direction"][:, :, None])[:, :, 0],
                     bend_direction=(F @ q["bend_direction"][:, :, None])[:, :, 0])
        out[sl] = root[sl, None, :].astype(np.float64) + local.astype(np.float64) @ F
    return out


def bound(ch: ControlHairs, tb: ParamTable | None = None) -> np.ndarray:
    """(2, 3) float32 box holding every hair this mode grows: the roots' box grown by REACH × the
    longest hair and half the widest width, guard hairs too."""
    tb = table(ch) if tb is None else tb
    if ch.n_points == 0:
        return np.zeros((2, 3), np.float32)
    pad = REACH * tb.max_length + 0.5 * float(max(ch.root_width.max(initial=0), ch.tip_width.max(initial=0)))
    roots = ch.cvs[:, 0, :]
    lo, hi = roots.min(0) - pad, roots.max(0) + pad
    if ch.guard is not None and len(ch.guard):
        g = ch.guard.bound()
        lo, hi = np.minimum(lo, g[0]), np.maximum(hi, g[1])
    return np.stack([lo, hi]).astype(np.float32)
