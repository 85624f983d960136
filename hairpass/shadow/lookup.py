"""The shadow lookup on the CPU: ``glsl/shadow_lookup.glsl``'s hp_visibility in numpy, for tests and
tools. Same filter, same bias, same modes, in float64 (the GPU's float32 differs by rounding only).
"""

from __future__ import annotations

import numpy as np

from .deep import STEP, Z_LEVELS
from .maps import LightMap


MAX_FOOTPRINT = 64.0  # HP_SHADOW_MAX_FOOTPRINT: texels
TAPS = 10             # HP_SHADOW_TAPS: texels read a side at most (a wider filter reads every s-th)


def visibility(m: LightMap, P, is_hair: bool = True, size=None) -> np.ndarray:
    """(N,) visibility of world points P (N, 3); ``size`` (N,) or a number: each receiver's width in
    world units (``hp_visibility_size``: the filter widened to its footprint), None: at the point."""
    P = np.asarray(P, np.float64).reshape(-1, 3)
    n = len(P)
    out = np.ones(n)
    if m.mode == "none" or m.index is None:
        return out
    f = m.frame
    res = f.resolution
    x, y, depth = f.project(P)
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(x) & (x >= 0) & (x <= res) & (y >= 0) & (y <= res)
    z = depth - (m.bias if is_hair else m.skin_bias) * f.texel(depth)
    ok &= z >= f.zmin
    zq = np.clip((z - f.zmin) / (f.zmax - f.zmin), 0, 1) * float(Z_LEVELS)
    idx = np.nonzero(ok)[0]
    if not len(idx):
        return out
    px, py, z, zq = x[idx] - 0.5, y[idx] - 0.5, z[idx], zq[idx]
    r = float(m.filter)
    if r <= 0:
        out[idx] = _texel(m, np.floor(px + 0.5).astype(np.int64), np.floor(py + 0.5).astype(np.int64), z, zq)
        return out
    # the tent's radius widened to the footprint: sqrt(r^2 + 2 h^2), h its half-width in texels
    h = np.zeros(len(idx)) if size is None else np.minimum(
        0.5 * np.broadcast_to(np.asarray(size, np.float64), (n,))[idx] / f.texel(depth[idx]), MAX_FOOTPRINT)
    Rt = np.sqrt(r * r + 2.0 * h * h)
    step = np.maximum(1, np.ceil(2.0 * Rt / TAPS)).astype(np.int64)
    ax, ay = np.ceil(px - Rt).astype(np.int64), np.ceil(py - Rt).astype(np.int64)
    bx, by = np.floor(px + Rt).astype(np.int64), np.floor(py + Rt).astype(np.int64)
    n_side = int(((np.maximum(bx - ax, by - ay)) // step).max()) + 1
    s = np.zeros(len(idx))
    ws = np.zeros(len(idx))
    for j in range(n_side):
        ty = ay + j * step
        wy = np.where(ty <= by, 1.0 - np.abs(ty - py) / Rt, 0.0)
        for i in range(n_side):
            tx = ax + i * step
            w = wy * np.where(tx <= bx, 1.0 - np.abs(tx - px) / Rt, 0.0)
            use = (wy > 0) & (w > 0)
            if not use.any():
                continue
            v = _texel(m, tx[use], ty[use], z[use], zq[use])
            s[use] += w[use] * v
            ws[use] += w[use]
    out[idx] = np.where(ws > 0, s / np.maximum(ws, 1e-300), 1.0)
    return out


def _texel(m: LightMap, tx, ty, z, zq) -> np.ndarray:
    res = m.frame.resolution
    v = np.ones(len(tx))
    inside = (tx >= 0) & (ty >= 0) & (tx < res) & (ty < res)
    if not inside.any():
        return v
    e = m.index[ty[inside], tx[inside]]
    zi, zqi = z[inside], zq[inside]
    if m.mode == "deep":
        v[inside] = _deep(m.pool, e[:, 0].astype(np.int64), e[:, 1].astype(np.int64), zqi)
    elif m.mode == "depth":
        v[inside] = (zi <= e[:, 0].view(np.float32)).astype(np.float64)
    else:
        v[inside] = _opacity(m, e, (ty[inside] * res + tx[inside]).astype(np.int64), zi)
    return v


def _deep(pool, off, cnt, zq) -> np.ndarray:
    lo = np.zeros_like(cnt)
    hi = cnt.copy()
    while True:
        active = lo < hi
        if not active.any():
            break
        mid = (lo + hi) >> 1
        node = pool[np.where(active, off + mid, 0)] if len(pool) else np.zeros(len(mid), np.uint32)
        deeper = (node >> 9).astype(np.float64) > zq
        hi = np.where(active & deeper, mid, hi)
        lo = np.where(active & ~deeper, mid + 1, lo)
    v = np.ones(len(cnt))
    has = lo > 0
    a = pool[np.where(has, off + lo - 1, 0)] if len(pool) else np.zeros(len(lo), np.uint32)
    va = (a & 255).astype(np.float64) / 255.0
    v = np.where(has, va, 1.0)
    mid = has & (lo < cnt)
    if mid.any():   # between two nodes: linear, or held up to a step node
        b = pool[off[mid] + lo[mid]]
        za, zb = (a[mid] >> 9).astype(np.float64), (b >> 9).astype(np.float64)
        lin = va[mid] + ((b & 255) / 255.0 - va[mid]) * (zq[mid] - za) / (zb - za)
        v[mid] = np.where((b & STEP) != 0, va[mid], lin)
    return v


def _opacity(m: LightMap, e, texel, z) -> np.ndarray:
    front = e[:, 0].view(np.float32).astype(np.float64)
    skin = e[:, 1].view(np.float32).astype(np.float64)
    layers = m.pool.view(np.float32).reshape(-1, 4)[texel].astype(np.float64)
    ends = m.layers.astype(np.float64)
    starts = np.concatenate([[0.0], ends[:-1]])
    dz = z - front
    tau = np.zeros(len(z))
    for k in range(4):
        frac = np.clip((dz - starts[k]) / max(ends[k] - starts[k], 1e-20), 0, 1)
        if k == 3:
            frac = np.where(dz >= starts[k], np.clip((dz - starts[k]) / max(ends[k] - starts[k], 1e-20), 0, 1), 0)
        tau += layers[:, k] * frac
    v = np.exp(-tau)
    v = np.where(z <= front, 1.0, v)
    return np.where(z >= skin, 0.0, v)
