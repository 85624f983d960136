"""Coverage from the camera, visibility toward a light, and the hair's shadow on a receiver, by rays.

Every answer is a mean over jittered rays, each tested exactly (``geometry``) against the flattened
hairs (``curves``); which (ray, chord) pairs are tested is decided conservatively — for camera rays by
the strata cells (one sample each) a chord's box meets, screen tile by screen tile; for shadow rays by
a bin grid in the light's view (``grid``) — and never changes an answer, only the work. The pairs are
tested ``chunk_pairs`` at a time (four times that on Dr.Jit, ``pairs``), so memory stays bounded —
about 0.3 KB a pair on numpy, ~0.6 GB at the default 2 M — whatever the scene.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .camera import Camera
from .curves import Segments, flatten
from . import pairs
from .geometry import ray_triangle
from .grid import Grid
from .pairs import expand
from .sampling import pixel_samples, strata

CHUNK_PAIRS = 2_000_000


# ---------------------------------------------------------------------------------------- inputs

@dataclass(frozen=True)
class HairArrays:
    """P: (H, 4, 3) float64 Bezier control points, root first (world); width: (H, 2) float64 root/tip
    diameter; opacity: (H, 2) float64 root/tip opacity in [0, 1]. Width and opacity are linear in t."""

    P: np.ndarray
    width: np.ndarray
    opacity: np.ndarray

    @staticmethod
    def of(hairs) -> "HairArrays":
        """From a ``HairArrays``, anything with ``.P``, ``.width``, ``.opacity`` (``hairpass.model.Hairs``)
        or a tuple (P, width[, opacity]); a width or opacity of shape (H,) or () is both ends'."""
        if isinstance(hairs, HairArrays):
            return hairs
        if isinstance(hairs, tuple):
            P, width, opacity = (tuple(hairs) + (1.0,))[:3]
        else:
            P, width, opacity = hairs.P, hairs.width, hairs.opacity
        P = np.asarray(P, np.float64).reshape(-1, 4, 3)
        n = len(P)

        def ends(x):
            x = np.asarray(x, np.float64)
            if x.ndim == 2:
                return x.reshape(n, 2)
            return np.broadcast_to(x.reshape(-1, 1) if x.ndim == 1 else x, (n, 2)).astype(np.float64)

        return HairArrays(P, ends(width), np.clip(ends(opacity), 0.0, 1.0))

    def select(self, m) -> "HairArrays":
        return HairArrays(self.P[m], self.width[m], self.opacity[m])


@dataclass(frozen=True)
class DistantLight:
    """direction: (3,) the direction the light travels (as the scene's ``direction``)."""

    direction: np.ndarray


@dataclass(frozen=True)
class SpotLight:
    """position: (3,) world. Only the position matters for visibility (not the cone)."""

    position: np.ndarray


def light_of(light):
    """A ``DistantLight``/``SpotLight``, or the same from a scene light (``.type``, ``.direction``,
    ``.position``)."""
    if isinstance(light, (DistantLight, SpotLight)):
        return light
    if light.type == "distant":
        return DistantLight(np.asarray(light.direction, np.float64))
    if light.type == "spot":
        return SpotLight(np.asarray(light.position, np.float64))
    raise ValueError(f"light type {light.type!r}: the reference knows 'distant' and 'spot'")


def _triangles(receiver):
    """(T, 3, 3) float64 triangle corners from (V (N, 3), tris (T, 3)), a mesh with .P/.triangles, or
    corners (T, 3, 3)."""
    if isinstance(receiver, tuple):
        V, T = receiver
        return np.asarray(V, np.float64)[np.asarray(T, np.int64)]
    if hasattr(receiver, "triangles"):
        return np.asarray(receiver.P, np.float64)[np.asarray(receiver.triangles, np.int64)]
    return np.asarray(receiver, np.float64).reshape(-1, 3, 3)


# ----------------------------------------------------------------------------------- the results

@dataclass(frozen=True)
class Coverage:
    """alpha: (h, w) float64, per pixel the mean over its samples of 1 − Π(1 − opacity) of the hairs
    each sample's ray meets (row 0 at the top); window: (x0, y0, w, h) full-frame pixels; stats: counts
    and seconds."""

    alpha: np.ndarray
    window: tuple
    spp: int
    seed: int
    stats: dict = field(default_factory=dict)


@dataclass(frozen=True)
class SkinShadow:
    """shadow: (h, w) float64, per pixel the mean of 1 − visibility over the samples whose camera ray
    meets the receiver (0 where none does); hit: (h, w) float64 the fraction of samples that meet it."""

    shadow: np.ndarray
    hit: np.ndarray
    window: tuple
    spp: int
    seed: int
    stats: dict = field(default_factory=dict)


# ------------------------------------------------------------------------------- shared machinery

TILE = 32   # pixels: the camera's work is done a screen tile at a time


def _window(camera: Camera, window):
    W, H = camera.resolution
    x0, y0, w, h = window if window is not None else (0, 0, W, H)
    if not (0 <= x0 and 0 <= y0 and w > 0 and h > 0 and x0 + w <= W and y0 + h <= H):
        raise ValueError(f"window {window} is not inside the {W}x{H} frame")
    return int(x0), int(y0), int(w), int(h)


def _blocks(weight: np.ndarray, budget: int):
    """Consecutive index ranges of ``weight`` each summing to about ``budget`` (at least one item)."""
    c = np.cumsum(weight)
    start = 0
    while start < len(weight):
        base = c[start - 1] if start else 0
        stop = max(int(np.searchsorted(c, base + budget, side="right")), start + 1)
        yield start, min(stop, len(weight))
        start = stop


class _Screen:
    """The camera's samples over a window, as strata cells of m samples each (m = 1 when stratified):
    the j-th sample of the cell in stratum column X, row Y of a tile is sample
    k = ((Y mod ny)·nx + X mod nx)·m + j of the tile's pixel (X div nx, Y div ny) — the sample
    ``pixel_samples`` makes. Primitives are paired with the samples of the cells their boxes meet, so
    every sample that can meet a primitive is tested against it, and few others."""

    def __init__(self, camera: Camera, window, spp, seed, triangles=None, stratified=True):
        self.camera = camera
        self.x0, self.y0, self.w, self.h = _window(camera, window)
        self.spp, self.seed = int(spp), int(seed)
        self.nx, self.ny = strata(self.spp) if stratified else (1, 1)
        self.m = self.spp // (self.nx * self.ny)
        self.tri = None
        if triangles is not None:             # (T, 3, 3) corners in camera coordinates
            tri = np.asarray(triangles, np.float64).reshape(-1, 3, 3)
            if np.any(tri[..., 2] <= 0):
                raise ValueError("a receiver triangle reaches behind the camera: not supported")
            pix = camera.image(tri)
            self.tri, self.tri_lo, self.tri_hi = tri, pix.min(1), pix.max(1)

    def tiles(self):
        """(x, y, w, h) pixel rectangles of the window's tiles, row-major."""
        for ty in range(self.y0, self.y0 + self.h, TILE):
            for tx in range(self.x0, self.x0 + self.w, TILE):
                yield tx, ty, min(TILE, self.x0 + self.w - tx), min(TILE, self.y0 + self.h - ty)

    def by_tile(self, lo, hi):
        """dict tile rectangle -> indices of the boxes (lo, hi: (N, 2) pixels) that meet it."""
        i0 = np.floor((lo[:, 0] - self.x0) / TILE).astype(np.int64)
        j0 = np.floor((lo[:, 1] - self.y0) / TILE).astype(np.int64)
        i1 = np.floor((hi[:, 0] - self.x0) / TILE).astype(np.int64)
        j1 = np.floor((hi[:, 1] - self.y0) / TILE).astype(np.int64)
        ntx, nty = -(-self.w // TILE), -(-self.h // TILE)
        i0, j0 = np.clip(i0, 0, ntx), np.clip(j0, 0, nty)
        i1, j1 = np.clip(i1, -1, ntx - 1), np.clip(j1, -1, nty - 1)
        cw, ch = np.maximum(i1 - i0 + 1, 0), np.maximum(j1 - j0 + 1, 0)
        item, k = expand(cw * ch)
        tid = (j0[item] + k // np.maximum(cw[item], 1)) * ntx + i0[item] + k % np.maximum(cw[item], 1)
        order = np.argsort(tid, kind="stable")
        item, tid = item[order], tid[order]
        bounds = np.searchsorted(tid, np.arange(ntx * nty + 1))
        out = {}
        for n, rect in enumerate(self.tiles()):
            if bounds[n + 1] > bounds[n]:
                out[rect] = item[bounds[n]:bounds[n + 1]]
        return out

    def samples(self, rect, camera_space=True):
        """The tile's sample directions (tw·th·spp, 3), pixel-major, in camera coordinates (or world)."""
        tx, ty, tw, th = rect
        p = np.arange(tw * th)
        x, y = pixel_samples(tx + p % tw, ty + p // tw, self.camera.resolution[0], self.spp, self.seed,
                             (self.nx, self.ny))
        f = self.camera.camera_directions if camera_space else self.camera.directions
        return f(x.ravel(), y.ravel())

    def cell_counts(self, lo, hi, rect):
        """Strata cells of tile ``rect`` each box meets: (X0, Y0, nX, nY), (N,) int64 each."""
        tx, ty, tw, th = rect
        X0 = np.clip(np.floor((lo[:, 0] - tx) * self.nx), 0, tw * self.nx).astype(np.int64)
        Y0 = np.clip(np.floor((lo[:, 1] - ty) * self.ny), 0, th * self.ny).astype(np.int64)
        X1 = np.clip(np.floor((hi[:, 0] - tx) * self.nx) + 1, 0, tw * self.nx).astype(np.int64)
        Y1 = np.clip(np.floor((hi[:, 1] - ty) * self.ny) + 1, 0, th * self.ny).astype(np.int64)
        return X0, Y0, np.maximum(X1 - X0, 0), np.maximum(Y1 - Y0, 0)

    def pairs(self, cells, rect):
        """(item, sample) pairs of boxes with the tile's samples in the strata cells they meet."""
        tx, ty, tw, th = rect
        X0, Y0, nX, nY = cells
        item, k = expand(nX * nY * self.m)
        j, k = k % self.m, k // self.m
        X = X0[item] + k % np.maximum(nX[item], 1)
        Y = Y0[item] + k // np.maximum(nX[item], 1)
        return item, ((Y // self.ny) * tw + X // self.nx) * self.spp \
            + ((Y % self.ny) * self.nx + X % self.nx) * self.m + j

    def receiver_hits(self, rect, d, chunk_pairs, tri_idx):
        """Nearest receiver hit of each of the tile's camera rays d: s (N,) float64 (+inf: none)."""
        s_best = np.full(len(d), np.inf)
        if self.tri is None or tri_idx is None:
            return s_best
        eye = np.zeros(3)
        lo, hi = self.tri_lo[tri_idx], self.tri_hi[tri_idx]
        cells = self.cell_counts(lo, hi, rect)
        for a, b in _blocks(cells[2] * cells[3] * self.m, chunk_pairs):
            it, smp = self.pairs(tuple(c[a:b] for c in cells), rect)
            T = self.tri[tri_idx[a:b][it]]
            s = ray_triangle(np.broadcast_to(eye, (len(smp), 3)), d[smp], T[:, 0], T[:, 1], T[:, 2])
            np.minimum.at(s_best, smp, s)
        return s_best


def _transmittance(n, pt, sg, hit, t, seg: Segments, n_hairs):
    """Per point, Π over the hairs its ray meets of (1 − opacity at the meeting): a hair met through
    several of its chords (neighbours at a joint, both sides of a bend) counts once, at the first.
    pt, sg: (P,) the pairs' point and chord; hit, t: (P,) their test's result and the hair's t there."""
    T = np.ones(n)
    if not np.any(hit):
        return T
    pt, sg, t = pt[hit], sg[hit], t[hit]
    key = pt * np.int64(n_hairs) + seg.hair[sg]
    order = np.argsort(key)
    ks = key[order]
    first = order[np.concatenate([[True], ks[1:] != ks[:-1]])]    # one hit of each (point, hair)
    pt, sid, tt = pt[first], sg[first], t[first]
    alpha = seg.opacity(sid, tt)
    with np.errstate(divide="ignore"):
        logT = np.bincount(pt, weights=np.log1p(-np.minimum(alpha, 1.0)), minlength=n)
    return np.exp(logT)


# ---------------------------------------------------------------------------------------- coverage

@dataclass(frozen=True)
class CameraHairs:
    """Hairs flattened for one camera and window (what ``coverage`` traces; make it once with
    ``prepare`` to trace several seeds). Everything is in the camera's coordinates (``Camera``:
    right, image-up, forward; the eye at the origin): seg: the chords; pA, pB: (S, 2) their ends'
    pixels; margin: (S,) pixels; lo, hi: (S, 2) the chords' conservative boxes in pixels."""

    camera: Camera
    window: tuple
    tol_px: float
    seg: Segments
    pA: np.ndarray
    pB: np.ndarray
    margin: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    n_hairs: int
    stats: dict


def prepare(hairs, camera: Camera, window=None, tol_px: float = 1e-3) -> CameraHairs:
    """Flatten ``hairs`` for ``camera`` (see ``coverage``). Hairs whose control polygon's image (which
    holds the curve's image and, widened by the margin below, its tube's) misses the window are left
    out; so are hairs with a control point behind the eye (depth ≤ twice their width), counted in
    ``stats['hairs_dropped']``."""
    t0 = time.perf_counter()
    hair = HairArrays.of(hairs)
    x0, y0, w, h = _window(camera, window)
    F = camera.focal_px
    cc = camera.to_camera(hair.P)                         # affine: de Casteljau commutes with it
    z = cc[..., 2]
    front = z.min(1) > 2.0 * hair.width.max(1)
    dropped = int((~front).sum())
    q2 = (np.einsum("hki,hki->hk", cc[..., :2], cc[..., :2]) / np.where(front[:, None], z, 1.0) ** 2).max(1)
    rmax = 0.5 * hair.width.max(1)
    img = camera.image(cc)
    m = F * rmax * np.sqrt(1.0 + q2) / np.where(front, z.min(1) - rmax, 1.0)
    inside = front & (img[..., 0].max(1) + m >= x0) & (img[..., 0].min(1) - m <= x0 + w) \
        & (img[..., 1].max(1) + m >= y0) & (img[..., 1].min(1) - m <= y0 + h)
    cc, z, q2 = cc[inside], z[inside], q2[inside]
    width, opacity = hair.width[inside], hair.opacity[inside]
    # The 3-D chord error bounds the image's: a displacement e at depth >= z - e moves the image by at
    # most F e sqrt(1 + |q|^2) / (z - e) pixels (the margin's bound below). Bounding it in 3-D, not
    # only in the image, keeps the polyline true in depth as well (where along a ray it is met: the
    # holdout's test), for ~20 % more chords on point 1's fur.
    zmin = z.min(1)
    tol_world = tol_px * zmin / (F * np.sqrt(1.0 + q2) + tol_px)
    seg = flatten(cc, width, opacity, tol_world)
    err_px = F * seg.chord_error * np.sqrt(1.0 + q2[seg.hair]) / (zmin[seg.hair] - seg.chord_error)
    pA, pB = camera.image(seg.A), camera.image(seg.B)
    r = np.maximum(seg.rA, seg.rB)
    q2s = np.maximum(np.einsum("ij,ij->i", seg.A[:, :2], seg.A[:, :2]) / seg.A[:, 2] ** 2,
                     np.einsum("ij,ij->i", seg.B[:, :2], seg.B[:, :2]) / seg.B[:, 2] ** 2)
    # A point within r of the chord, at depth >= z - r, images within F r sqrt(1 + |q|^2) / (z - r)
    # pixels of the chord's image (|q| = tan of the angle off axis, convex along the chord's image):
    # |dq| <= (|d_xy| z + |c_xy| |d_z|) / (z' z) <= |d| |c| / (z' z) by Cauchy-Schwarz.
    margin = F * r * np.sqrt(1.0 + q2s) / (np.minimum(seg.A[:, 2], seg.B[:, 2]) - r)
    lo = np.minimum(pA, pB) - margin[:, None]
    hi = np.maximum(pA, pB) + margin[:, None]
    stats = dict(hairs=int(inside.sum()), hairs_dropped=dropped, segments=len(seg),
                 max_chord_error_px=float(err_px.max(initial=0)),
                 seconds_flatten=time.perf_counter() - t0)
    return CameraHairs(camera, (x0, y0, w, h), float(tol_px), seg, pA, pB, margin, lo, hi,
                       int(inside.sum()), stats)


def coverage(hairs, camera: Camera, spp: int = 64, seed: int = 0, *, window=None, skin=None,
             tol_px: float = 1e-3, stratified: bool = True, chunk_pairs: int = CHUNK_PAIRS) -> Coverage:
    """Hair coverage per pixel by ``spp`` stratified jittered camera rays a pixel (box filter).

    A ray meets a hair where it passes within r(t) = width(t)/2 of the hair's centre curve: the exact
    silhouette of the tube seen from the eye (``geometry``), ends cut flat. The curve is flattened
    until its polyline is within ``tol_px`` pixels' worth of it in 3-D, so within tol_px in the image
    (``curves``), the radius and opacity taken at the curve's own t. Per ray, transmittance = Π(1 − opacity(t)) over the hairs it meets (each hair
    once); pixel = mean over its rays of 1 − transmittance. ``skin`` (triangles: (V, tris), a mesh with
    .P/.triangles, or corners (T, 3, 3)) holds out: a hair counts for a ray only where its closest
    approach lies nearer along the ray than the skin's hit. ``hairs`` may be ``prepare``'s result for
    this camera and window (then ``tol_px`` is its own). ``stratified`` = False: plain uniform jitter
    over each pixel instead of one sample per stratum (a noisier reference, for comparison)."""
    t_start = time.perf_counter()
    if isinstance(hairs, CameraHairs):
        ch = hairs
        if ch.camera != camera and not _same_camera(ch.camera, camera):
            raise ValueError("coverage: the prepared hairs were made for another camera")
        if window is not None and _window(camera, window) != ch.window:
            raise ValueError(f"coverage: the prepared hairs were made for window {ch.window}, not {window}")
        window = ch.window
    else:
        ch = prepare(hairs, camera, window, tol_px)
    skin_cam = None if skin is None else camera.to_camera(_triangles(skin))
    scr = _Screen(camera, window, spp, seed, skin_cam, stratified)
    seg, lo, hi = ch.seg, ch.lo, ch.hi
    seg_tiles = scr.by_tile(lo, hi)
    tri_tiles = scr.by_tile(scr.tri_lo, scr.tri_hi) if scr.tri is not None else {}
    which = pairs.backend()
    chords = pairs.Chords(seg, which)
    budget = chunk_pairs * (4 if which == "drjit" else 1)
    alpha = np.zeros((scr.h, scr.w))
    n_pairs = hits = 0
    for rect, idx in seg_tiles.items():
        tx, ty, tw, th = rect
        d = scr.samples(rect)
        s_skin = scr.receiver_hits(rect, d, chunk_pairs, tri_tiles.get(rect))
        X0, Y0, nX, nY = scr.cell_counts(lo[idx], hi[idx], rect)
        found = []
        for a, b in _blocks(nX * nY * scr.m, budget):
            smp, sg, t, s = pairs.camera_hits(chords, d, idx[a:b], X0[a:b], Y0[a:b], nX[a:b], nY[a:b],
                                              rect, scr.nx, scr.ny, scr.m, spp)
            if scr.tri is not None:
                front = s < s_skin[smp]
                smp, sg, t = smp[front], sg[front], t[front]
            found.append((smp, sg, t))
            n_pairs += int((nX[a:b] * nY[a:b]).sum()) * scr.m
        smp, sg, t = (np.concatenate(x) for x in zip(*found))
        hits += len(smp)
        T = _transmittance(len(d), smp, sg, np.ones(len(smp), bool), t, seg, ch.n_hairs)
        alpha[ty - scr.y0:ty - scr.y0 + th, tx - scr.x0:tx - scr.x0 + tw] = \
            (1.0 - T).reshape(th, tw, spp).mean(2)
    stats = dict(ch.stats, pairs=n_pairs, hits=hits, backend=which, seconds_trace=time.perf_counter() - t_start)
    return Coverage(alpha, (scr.x0, scr.y0, scr.w, scr.h), int(spp), int(seed), stats)


def _same_camera(a: Camera, b: Camera) -> bool:
    return (np.array_equal(a.position, b.position) and np.array_equal(a.look_at, b.look_at)
            and np.array_equal(a.up, b.up) and a.fov == b.fov and a.resolution == b.resolution)


# -------------------------------------------------------------------------------------- visibility

class Occluders:
    """The hairs as seen from a light: flattened, binned in the light's 2-D view, ready for shadow rays.

    Distant light: the view is orthographic along the light's direction; spot: perspective from its
    position along ``axis`` (default: toward the middle of ``region_points``). ``region_points``
    (N, 3): points whose views bound every query point (e.g. a receiver's vertices). ``tol``: the
    polyline's and radius' error, world units (default: 1e-2 × the hair's thinner diameter, per hair:
    an edge of the shadow moves by at most that; 0.002 px of point 2's plane for its thinnest hair).
    ``eps``: the shadow ray from X toward the light starts at X + eps · (toward the light); hair
    whose tube the ray meets only before that does not count (so hair rooted on the receiver shadows the
    points its root covers, not the points it only touches at the start of the ray)."""

    def __init__(self, hairs, light, region_points, *, eps: float = 1e-4, tol=None, axis=None):
        t0 = time.perf_counter()
        hair = HairArrays.of(hairs)
        self.light = light_of(light)
        self.eps = float(eps)
        if tol is None:
            tol = 1e-2 * hair.width.min(1)
        self.n_hairs = len(hair.P)
        region_points = np.asarray(region_points, np.float64).reshape(-1, 3)
        if isinstance(self.light, DistantLight):
            w = self.light.direction / np.linalg.norm(self.light.direction)
        else:
            w = np.asarray(axis, np.float64) if axis is not None else \
                region_points.mean(0) - self.light.position
            w = w / np.linalg.norm(w)
        a = np.cross(w, [1.0, 0.0, 0.0] if abs(w[0]) < 0.9 else [0.0, 1.0, 0.0])
        a /= np.linalg.norm(a)
        self.basis = np.stack([a, np.cross(w, a), w])
        self.seg = seg = flatten(hair.P, hair.width, hair.opacity, tol)
        r = np.maximum(seg.rA, seg.rB)
        if isinstance(self.light, DistantLight):
            qA, qB = self.view(seg.A), self.view(seg.B)
            margin = r                               # orthographic projection is 1-Lipschitz
        else:
            zA = (seg.A - self.light.position) @ w
            zB = (seg.B - self.light.position) @ w
            behind = np.maximum(zA, zB) <= 0
            if np.any((np.minimum(zA, zB) <= r) & ~behind):
                raise ValueError("a hair reaches the spot light's plane: not supported by the reference")
            self.seg = seg = seg.select(~behind)    # behind the light: between it and nothing in front
            r, zA, zB = r[~behind], zA[~behind], zB[~behind]
            qA, qB = self.view(seg.A), self.view(seg.B)
            margin = r * (1.0 + np.maximum(np.linalg.norm(qA, axis=1), np.linalg.norm(qB, axis=1))) \
                / (np.minimum(zA, zB) - r)
        lo = np.minimum(qA, qB) - margin[:, None]
        hi = np.maximum(qA, qB) + margin[:, None]
        q = self.view(region_points)
        qlo, qhi = q.min(0), q.max(0)
        ext = np.maximum(qhi - qlo, 1e-12)
        size = 0.5 * np.median(np.sqrt(np.prod(hi - lo, axis=1))) if len(lo) else ext.max()
        cell = max(size, ext.max() / 4096.0, np.sqrt(ext[0] * ext[1] / 4e6))
        shape = np.ceil(ext / cell).astype(int) + 1
        self.grid = Grid(lo, hi, qlo, cell, shape)
        self.chords = None                 # the backend's copy, made on first use
        self.seconds_build = time.perf_counter() - t0

    def view(self, X):
        """(N, 3) world -> (N, 2) the light's view (orthographic world units, or spot tangents)."""
        if isinstance(self.light, DistantLight):
            return X @ self.basis[:2].T
        c = (X - self.light.position) @ self.basis.T
        if np.any(c[:, 2] <= 0):
            raise ValueError("a point lies behind the spot light's plane: not supported by the reference")
        return c[:, :2] / c[:, 2:3]

    def transmittance(self, X, chunk_pairs: int = CHUNK_PAIRS, stats: dict | None = None) -> np.ndarray:
        """(N,) float64: the fraction of light reaching each point X (N, 3) past the hair: the product of
        (1 − opacity) over the hairs its shadow ray meets."""
        X = np.asarray(X, np.float64).reshape(-1, 3)
        out = np.ones(len(X))
        if len(X) == 0 or len(self.seg) == 0:
            return out
        cells = self.grid.cells(self.view(X))
        if isinstance(self.light, DistantLight):
            d_all = -self.light.direction / np.linalg.norm(self.light.direction)
            s_hi_all = np.full(len(X), np.inf)
        else:
            v = self.light.position - X
            s_hi_all = np.linalg.norm(v, axis=1)
            d_all = v / s_hi_all[:, None]
        if self.chords is None:
            self.chords = pairs.Chords(self.seg, pairs.backend())
        budget = chunk_pairs * (4 if self.chords.which == "drjit" else 1)
        count = self.grid.pairs_per_point(cells)
        start = self.grid.start[np.maximum(cells, 0)]
        for a, b in _blocks(count, budget):
            p, sg, t = pairs.shadow_hits(self.chords, X[a:b], d_all if d_all.ndim == 1 else d_all[a:b],
                                         self.eps, s_hi_all[a:b], start[a:b], count[a:b], self.grid.prim)
            out[a:b] = _transmittance(b - a, p, sg, np.ones(len(p), bool), t, self.seg, self.n_hairs)
            if stats is not None:
                stats["shadow_pairs"] = stats.get("shadow_pairs", 0) + int(count[a:b].sum())
        return out


def visibility(X, hairs, light, *, eps: float = 1e-4, tol=None, chunk_pairs: int = CHUNK_PAIRS):
    """(N,) float64 transmittance from points X (N, 3) toward ``light`` through the hairs (1: lit,
    0: in full shadow). See ``Occluders`` for ``eps`` and ``tol``."""
    X = np.asarray(X, np.float64).reshape(-1, 3)
    return Occluders(hairs, light, X, eps=eps, tol=tol).transmittance(X, chunk_pairs)


def skin_shadow(hairs, camera: Camera, receiver, light, spp: int = 64, seed: int = 0, *, window=None,
                eps: float = 1e-4, tol=None, stratified: bool = True,
                chunk_pairs: int = CHUNK_PAIRS) -> SkinShadow:
    """The hair's shadow on ``receiver`` (triangles) per pixel, hair itself invisible: ``spp`` jittered
    camera rays a pixel meet the receiver (nearest hit, Möller–Trumbore); from each hit point a shadow
    ray toward ``light`` gives its visibility V (``Occluders``); shadow = mean of 1 − V over the
    samples that hit, and ``hit`` the fraction that did. The receiver does not shadow itself here."""
    t0 = time.perf_counter()
    tri = _triangles(receiver)
    scr = _Screen(camera, window, spp, seed, camera.to_camera(tri), stratified)
    occ = Occluders(hairs, light, tri.reshape(-1, 3), eps=eps, tol=tol)
    tri_tiles = scr.by_tile(scr.tri_lo, scr.tri_hi)
    eye = camera.position
    shadow = np.zeros((scr.h, scr.w))
    hit = np.zeros((scr.h, scr.w))
    stats = {"segments": len(occ.seg), "hairs": occ.n_hairs, "shadow_rays": 0}
    for rect, idx in tri_tiles.items():
        tx, ty, tw, th = rect
        d = scr.samples(rect)
        s = scr.receiver_hits(rect, d, chunk_pairs, idx)
        on = np.isfinite(s)
        V = np.ones(len(d))
        X = eye + s[on, None] * np.einsum("ij,jk->ik", d[on], camera.basis)   # camera -> world
        V[on] = occ.transmittance(X, chunk_pairs, stats)
        stats["shadow_rays"] += int(on.sum())
        n_on = on.reshape(th, tw, spp).sum(2)
        occl = np.where(on, 1.0 - V, 0.0).reshape(th, tw, spp).sum(2)
        win = np.s_[ty - scr.y0:ty - scr.y0 + th, tx - scr.x0:tx - scr.x0 + tw]
        shadow[win] = np.where(n_on > 0, occl / np.maximum(n_on, 1), 0.0)
        hit[win] = n_on / spp
    stats["seconds_build"] = occ.seconds_build
    stats["seconds"] = time.perf_counter() - t0
    return SkinShadow(shadow, hit, (scr.x0, scr.y0, scr.w, scr.h), int(spp), int(seed), stats)


# --------------------------------------------------------------------------------------- metrics

def mae(a, b, mask=None) -> float:
    """Mean absolute difference of two images (over ``mask`` where given)."""
    d = np.abs(np.asarray(a, np.float64) - np.asarray(b, np.float64))
    return float(d[mask].mean() if mask is not None else d.mean())
