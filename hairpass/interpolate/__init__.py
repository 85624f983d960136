"""gerrycurl's interpolation (thesis ch. 5): control hairs → hundreds of thousands of hairs.

``interpolate(ch, options) -> Hairs`` for all at once; ``iter_interpolate`` yields the same hairs in
blocks of bounded size (what the RIB writer streams, so memory stays flat in the hair count). Hairs
come triangle after triangle in the control file's order, hair k of a triangle from counter k of the
triangle's own random stream; guard hairs (``ch.guard``) follow unchanged at the end.

Options: :class:`InterpolateOptions`, every one declared once there (docs/gerrycurl.md's table is made
from it).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, fields
from typing import ClassVar, Iterator

import numpy as np

from ..errors import InputError
from ..param import Parameters, param, same_as
from ..model import COORD_MAX, ControlHairs, Hairs
from ..scene.hair import Hair
from .. import parallel
from . import kernel, modes, reference, sampling
from . import params as params_mode
from .sampling import counts

__all__ = ["InterpolateOptions", "interpolate", "iter_interpolate", "counts", "expected_count", "bound"]


@dataclass(frozen=True)
class InterpolateOptions(Parameters):
    """How gerrycurl interpolates (each option checked when the options are made)."""

    where: ClassVar[str] = "interpolation option"

    seed: int = param("int", 0, "global seed mixed into every triangle's stream (0: the file's own streams)",
                      cli="--seed")
    backend: str = param("str", "jit", "jit (the Dr.Jit LLVM kernel) or numpy (the reference; bit-identical)",
                         choices=("jit", "numpy"), cli="--numpy")
    block: int = param("int", 262144, "most hairs per block of `iter_interpolate` (memory stays flat)", lo=1)
    # the modes a scene's [hair] group may set too: declared once, with the group (hairpass.scene.Hair)
    smooth_roots: str = same_as(Hair, "smooth_roots")
    phong_alpha: float = same_as(Hair, "phong_alpha")
    clump: float = same_as(Hair, "clump")
    clump_size: float = same_as(Hair, "clump_size")
    clump_rate: float = same_as(Hair, "clump_rate")
    clump_noise: float = same_as(Hair, "clump_noise")
    lod_fraction: float | None = same_as(Hair, "lod_fraction")
    lod_hairs_per_pixel: float | None = same_as(Hair, "lod_hairs_per_pixel")
    lod_camera: object = param("object", None, "a `scene.Camera` that sees the hair: f per triangle from its "
                                               "view depth")
    lod_detail: float | None = param("float", None, "RunProgram's detail, the pixel area of the bound: one f for "
                                                    "all (target × detail / hairs)")
    lod_band: float = same_as(Hair, "lod_band")
    params: bool = param("bool", False, "parameter-space interpolation (§5.4): interpolate the groom's "
                                        "parameters, draw each hair's own randomness, grow it",
                         cli="--params")
    guard: bool = param("bool", True, "append the control file's guard hairs (off where they are written inline "
                                      "elsewhere)", cli="--no-guard")

    def validate(self):
        if self.lod_hairs_per_pixel is not None and self.lod_camera is None and self.lod_detail is None:
            raise InputError(f"interpolation option lod_hairs_per_pixel = {self.lod_hairs_per_pixel!r}: "
                             "needs lod_camera or lod_detail")

    def check(self) -> "InterpolateOptions":
        """The options (checked when they were made)."""
        return self


def expected_count(ch: ControlHairs) -> float:
    """Σ density × rest area: the expected number of interpolated hairs."""
    return float((ch.density.astype(np.float64) * ch.rest_area.astype(np.float64)).sum())


def _lod_per_triangle(ch: ControlHairs, o: InterpolateOptions, n: np.ndarray) -> np.ndarray | None:
    """(T,) f per triangle, or None when every hair is kept."""
    T = ch.n_triangles
    if o.lod_fraction is not None:
        return np.full(T, o.lod_fraction)
    if o.lod_hairs_per_pixel is None:
        return None
    if o.lod_camera is not None:
        centroid = ch.cvs[ch.triangles, 0, :].mean(axis=1)
        return modes.lod_fraction_camera(centroid, ch.density, o.lod_camera, o.lod_hairs_per_pixel)
    total = max(int(n.sum()), 1)
    return np.full(T, min(1.0, o.lod_hairs_per_pixel * max(o.lod_detail, 0.0) / total))


def iter_interpolate(ch: ControlHairs, options: InterpolateOptions | None = None) -> Iterator[Hairs]:
    """The hairs of ``interpolate`` in blocks of at most ``options.block`` (whole triangles; a triangle
    with more hairs than that is one block), then the guard hairs."""
    o = (options or InterpolateOptions()).check()
    n = counts(ch, o.seed)
    pk = sampling.pack(ch)
    lod_f = _lod_per_triangle(ch, o, n)
    vnormal = modes.vertex_normals(ch) if o.smooth_roots else None
    clump_steps = modes.clump_n(ch.rest_area, o.clump_size) if o.clump > 0 else None
    grow = None
    if o.params:
        # §5.4: grow each hair from the interpolated groom parameters and its own draws
        tb = params_mode.table(ch)

        def grow(P, tri, k, bary, corners):
            r = params_mode.draws(pk.fid[tri], o.seed, k)
            return params_mode.grow_hairs(tb, P[:, 0, :], corners, bary, r, backend=o.backend)
    need_bary = bool(o.smooth_roots) or o.clump > 0 or grow is not None
    if o.backend == "jit":
        def base(tri, k):
            return kernel.base(pk, tri, k, o.seed, want_bary=need_bary)
    else:
        def base(tri, k):
            return reference.base(pk, tri, k, o.seed)

    def block(rows) -> Hairs:
        tri, k = sampling.hair_index(n, rows)
        weight = None
        if lod_f is not None:
            rank = reference.barycentric(pk.fid[tri], o.seed, k)[4]
            weight = modes.lod_weight(rank, lod_f[tri], o.lod_band)
            keep = weight > 0
            tri, k, weight = tri[keep], k[keep], weight[keep]
        f, bary = base(tri, k)
        P, width = f["P"], f["width"]
        corners = pk.corners[tri]
        if grow is not None:
            P = grow(P, tri, k, bary, corners)
        if clump_steps is not None:
            P = modes.clump(P, ch.cvs[corners], bary, clump_steps[tri], pk.fid[tri], o.seed,
                            o.clump, o.clump_rate, o.clump_noise)
        if vnormal is not None:
            offset = modes.smooth_root_offset(ch.cvs[corners, 0, :], vnormal[corners], bary,
                                              o.smooth_roots, o.phong_alpha)
            P = P + offset[:, None, :]
        if weight is not None:
            width = width * weight[:, None]
        far = ~(np.abs(P) <= COORD_MAX).all(axis=(1, 2))
        if far.any():   # grown (parameter space, clumps) out of any picture: refused, not drawn as NaN
            i = int(np.flatnonzero(far)[0])
            raise InputError(f"triangle {int(ch.triangle_id[tri[i]])} grows a hair beyond ±{COORD_MAX:g} (or not "
                             "finite): check its control hairs' cvs and groom parameters", ch.path or None)
        return Hairs(P=P, width=width, colour=f["colour"], opacity=f["opacity"],
                    surface_normal=f["surface_normal"], surface_uv=f["surface_uv"],
                    triangle_id=ch.triangle_id[tri], rand=f["rand"])

    if o.backend == "jit":
        for rows in sampling.blocks(n, o.block):
            yield block(rows)
    else:
        # the numpy reference on every core: blocks of about a core's share (each hair's values are its
        # own, whatever block it falls in), at most one a core in flight (memory stays flat), in order
        size = min(o.block, max(parallel.MIN_PART, -(-int(n.sum()) // parallel.WORKERS)))
        runs = list(sampling.blocks(n, size))
        for i in range(0, len(runs), parallel.WORKERS):
            window = runs[i:i + parallel.WORKERS]
            yield from parallel.map_parts(len(window), lambda lo, hi, w=window: block(w[lo]), count=len(window),
                                          min_part=1)
    if o.guard and ch.guard is not None and len(ch.guard):
        yield ch.guard


def interpolate(ch: ControlHairs, options: InterpolateOptions | None = None) -> Hairs:
    """Every hair of the control hairs (DESIGN: same file → same hairs in the same order): the blocks of
    :func:`iter_interpolate` one after the other. More than one go straight into arrays of the most
    hairs the groom grows (its triangles' counts and its guard hairs; a level of detail may keep fewer:
    the arrays' tail, never written, is never paged in), not into a list of blocks copied whole at the
    end (3M hairs: 0.4 s and 360 MB less at the peak)."""
    o = (options or InterpolateOptions()).check()
    blocks = iter_interpolate(ch, o)
    first = next(blocks, None)
    if first is None:
        return Hairs.empty()
    second = next(blocks, None)
    if second is None:
        return first
    most = int(counts(ch, o.seed).sum()) + (len(ch.guard) if o.guard and ch.guard is not None else 0)
    names = [f.name for f in fields(Hairs)]
    out = {k: np.empty((most, *getattr(first, k).shape[1:]), getattr(first, k).dtype) for k in names}
    n = 0
    for part in itertools.chain((first, second), blocks):
        m = len(part)
        for k in names:
            a = getattr(part, k)
            if np.result_type(out[k], a) != out[k].dtype:   # as np.concatenate would: the wider type
                out[k] = out[k].astype(np.result_type(out[k], a))
            out[k][n:n + m] = a
        n += m
    return Hairs(**{k: a[:n] for k, a in out.items()})


def bound(ch: ControlHairs, options: InterpolateOptions | None = None) -> np.ndarray:
    """(2, 3) float32 box holding every hair ``iter_interpolate(ch, options)`` makes, its widths
    included: RenderMan's procedural bound for RunProgram, whatever the mode.

    Per triangle: the hull of its corners' control hairs (an interpolated hair is a convex combination
    of them, and a clumped one is pulled toward another such combination), or in parameter space its
    roots grown by :data:`params.REACH` × the longest hair; then the smooth roots' displacement
    (:func:`modes.smooth_root_reach`); then half the widest corner width, widened as level of detail
    widens (up to 1 / f). The union over the triangles, with the guard hairs' box, padded by two
    float32 steps (the hairs are made in float32)."""
    o = (options or InterpolateOptions()).check()
    boxes = [ch.guard.bound()] if o.guard and ch.guard is not None and len(ch.guard) else []
    if ch.n_triangles:
        tri = ch.triangles
        if o.params:
            reach = params_mode.REACH * params_mode.table(ch).max_length
            roots = ch.cvs[tri, 0, :].astype(np.float64)
            lo, hi = roots.min(1) - reach, roots.max(1) + reach
        else:
            cv = ch.cvs[tri].astype(np.float64)                        # (T, 3, 4, 3)
            lo, hi = cv.min(axis=(1, 2)), cv.max(axis=(1, 2))
        if o.smooth_roots:
            dlo, dhi = modes.smooth_root_reach(ch.cvs[tri, 0, :], modes.vertex_normals(ch)[tri], o.smooth_roots,
                                               o.phong_alpha)
            lo, hi = lo + dlo, hi + dhi
        width = np.maximum(ch.root_width[tri], ch.tip_width[tri]).max(axis=1).astype(np.float64)
        lod_f = _lod_per_triangle(ch, o, counts(ch, o.seed))
        if lod_f is not None:
            width = width / np.clip(lod_f, 1e-6, 1.0)                  # modes.lod_weight's widest
        lo, hi = lo - 0.5 * width[:, None], hi + 0.5 * width[:, None]
        boxes.append(np.stack([lo.min(0), hi.max(0)]))
    if not boxes:
        return np.zeros((2, 3), np.float32)
    lo = np.min([b[0] for b in boxes], axis=0)
    hi = np.max([b[1] for b in boxes], axis=0)
    lo, hi = lo.astype(np.float32), hi.astype(np.float32)
    for _ in range(2):   # two float32 steps out: the rounding of the hairs' float32 arithmetic
        lo, hi = np.nextafter(lo, np.float32(-np.inf)), np.nextafter(hi, np.float32(np.inf))
    return np.stack([lo, hi]).astype(np.float32)
