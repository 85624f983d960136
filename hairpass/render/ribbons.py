"""Hair on the GPU: the frame's hairs in one texture (uploaded chunk by chunk), drawn as ribbons
tessellated on the GPU by flatness, one pass per hair, and filled either by a compute pass that walks
each ribbon's pixels (``glsl/render_ribbon_raster.comp.glsl``, ``[render] rasteriser = "compute"``, the
default) or by a geometry shader and the GPU's rasteriser (``glsl/render_ribbon.*.glsl``, ``"gl"``);
the fragment's coverage, mask and append are one piece of code for both
(``glsl/render_ribbon_cover.glsl``).

Why per hair on the GPU: no intermediate vertex buffer (tessellated strips would need ~2 x 17
vertices x 32 bytes per hair, 3 GB for 3 M hairs), the segment count adapts per hair to its projected
length, and the same shaders run on llvmpipe and on NVIDIA's EGL. Why the compute pass by default: on
llvmpipe the rasteriser's path spends most of its time on the set-up and binning of millions of thin
triangles on the one thread that issues the draws (docs/render.md, *How it works*). The hair data
lives in a texture rather than a storage buffer because llvmpipe caps a storage block at 128 MiB; the
resolve pass reads the same texture to shade.
"""

from __future__ import annotations

import math

import moderngl
import numpy as np

from .. import glsl, parallel
from ..errors import RenderError
from ..model import Hairs
from ..shading import per_hair
from ..shadow.cull import max4, min4
from ..gl import max_texture_size, run_compute, set_uniform
from . import subsamples

TEXELS_PER_HAIR = 8
MASK_UNIT = 15   # texture unit of the coverage-mask table: above every unit the resolve binds
DEPTH_UNIT = 13  # the skin's depth, for the compute rasteriser's hold-out (below frame.MOTION_UNIT)
GROUP = 64       # hairs per work group of the compute rasteriser


TEXELS_NEXT = 4       # the motion texture: the next frame's control points


def pack(hairs: Hairs, shading=None, maps: dict | None = None, group: np.ndarray | None = None,
         looks=None, out: np.ndarray | None = None) -> np.ndarray:
    """(H, 8, 4) float32 texels of ``glsl/render_hair.glsl``'s record. The colours are the hair's
    shaded ones at its root and tip, and the shift offset and the maps' factors are its own
    (:func:`hairpass.shading.per_hair` with the scene's ``shading`` and the maps' pictures ``maps``): the
    resolve blends and reads them per fragment instead of computing the noise and the map lookups there.

    With named groups, ``group`` (H,) is each hair's group (P3.w) and ``looks`` each group's
    (shading, maps): every group's hairs are shaded on the host with its own. ``out``: an (N >= H, 8, 4)
    float32 block to pack into (its first H rows, every value written), else a new array."""
    H = len(hairs)
    t = np.empty((H, TEXELS_PER_HAIR, 4), np.float32) if out is None else out[:H]
    t[:, 0:4, 0:3] = hairs.P
    t[:, 0, 3] = hairs.surface_uv[:, 0]
    t[:, 1, 3] = hairs.surface_uv[:, 1]
    t[:, 2, 3] = hairs.rand
    t[:, 4, 0:2] = hairs.width
    t[:, 4, 2:4] = hairs.opacity
    if group is None:
        t[:, 3, 3] = 0.0
        _shade(t, hairs, shading, maps)
    else:
        t[:, 3, 3] = group
        for g in np.unique(group):
            at = np.nonzero(group == g)[0]
            part = t[at]
            _shade(part, hairs.take(at), *looks[int(g)])
            t[at] = part
    t[:, 7, 0:3] = hairs.surface_normal
    return t


def _shade(t: np.ndarray, hairs: Hairs, shading, maps) -> None:
    """Texels 5-7 (w, and the colours) of ``hairs``: their per-hair shading."""
    ph = per_hair(hairs.colour, hairs.surface_uv, hairs.rand, shading, maps)
    t[:, 5, 0:3], t[:, 5, 3] = ph.root_colour, ph.offset
    t[:, 6, 0:3], t[:, 6, 3] = ph.tip_colour, ph.kd_factor
    t[:, 7, 3] = ph.ks_factor


def _rows(ctx, count: int, texels: int) -> tuple[int, int]:
    """(hairs a row, rows) of a texture of ``texels`` RGBA32F texels a hair."""
    max_side = max_texture_size(ctx)
    per_row = min(2048, max_side // TEXELS_PER_HAIR)
    rows = max(1, math.ceil(count / per_row))
    if rows > max_side:
        raise RenderError(f"{count} hairs exceed the hair texture ({per_row * max_side} at most "
                          f"on this GL); reduce the density or use level of detail")
    return per_row, rows


class HairTexture:
    """Every hair of the frame in an RGBA32F texture, ``per_row`` hairs a row, written ``chunk``
    hairs at a time (the host never packs more than one chunk at once); ``shading``, ``maps``,
    ``group``, ``looks``: as :func:`pack`'s."""

    def __init__(self, ctx, hairs: Hairs, chunk: int, shading=None, maps: dict | None = None,
                 group: np.ndarray | None = None, looks=None):
        self.count = len(hairs)
        self.per_row, rows = _rows(ctx, self.count, TEXELS_PER_HAIR)
        self.texture = ctx.texture((self.per_row * TEXELS_PER_HAIR, rows), 4, dtype="f4")
        self.texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        step = max(1, chunk // self.per_row) * self.per_row
        # one block for every chunk, whole rows (a fresh 34 MB array a chunk was paged in anew each time)
        block = np.empty((min(step, rows * self.per_row), TEXELS_PER_HAIR, 4), np.float32)
        for lo in range(0, self.count, step):
            n = min(step, self.count - lo)

            def part(a, b, lo=lo):   # hairs [lo + a, lo + b) into their rows of the block, on their own core
                pack(hairs.take(slice(lo + a, lo + b)), shading, maps,
                     None if group is None else group[lo + a:lo + b], looks, out=block[a:b])
            parallel.map_parts(n, part, min_part=16384)
            n_rows = math.ceil(n / self.per_row)
            block[n:n_rows * self.per_row] = 0.0   # the last row's rest
            self.texture.write(block[:n_rows * self.per_row],
                               viewport=(0, lo // self.per_row, self.per_row * TEXELS_PER_HAIR, n_rows))

    def use(self, unit: int):
        self.texture.use(location=unit)

    def release(self):
        self.texture.release()


class MotionTexture:
    """The same hairs on the next frame: each one's control points, ``TEXELS_NEXT`` RGBA32F texels a
    hair (xyz), as many hairs a row as the hair texture (``glsl/render_hair.glsl`` hp_fetch_next_cvs)."""

    def __init__(self, ctx, P: np.ndarray, per_row: int):
        n = len(P)
        rows = max(1, math.ceil(n / per_row))
        t = np.zeros((rows * per_row, TEXELS_NEXT, 4), np.float32)
        t[:n, :, 0:3] = P
        self.texture = ctx.texture((per_row * TEXELS_NEXT, rows), 4, t, dtype="f4")
        self.texture.filter = (moderngl.NEAREST, moderngl.NEAREST)

    def use(self, unit: int):
        self.texture.use(location=unit)

    def release(self):
        self.texture.release()


# the mean distance a pixel's square reaches from its centre across a ribbon, (|n.x| + |n.y|) / 2
# averaged over directions (2 / pi), pixels: the ribbon is drawn that much wider on each side
MEAN_REACH = 2.0 / np.pi


def footprint(hairs: Hairs, view, min_width: float, chunk: int = 262144) -> tuple[np.ndarray, np.ndarray]:
    """Each hair's place on screen, from its control points on the host (float32, like the GPU):

    * (H, 4) x0, y0, x1, y1 GL pixels (y up) that bound its ribbon (the control points' hull, padded
      by the widest drawn width and the pixel filter); empty (x0 > x1) for hairs the geometry shader
      culls (a control point behind the eye);
    * (H,) an estimate of the fragments it makes: the area of its drawn ribbon,
      (L + 2 r)(d + 2 r) with L the projected control polygon's length (>= the curve's), d the mean
      drawn width (at least ``min_width``) and r = 2 / pi the mean reach of a pixel's square.
    """
    bounds = np.empty((len(hairs), 4), np.float32)
    frags = np.empty(len(hairs), np.float32)
    M = view.view_proj.astype(np.float32)
    W, H = view.resolution
    half = (np.float32(0.5 * W), np.float32(0.5 * H))
    for lo in range(0, len(hairs), chunk):
        P = hairs.P[lo:lo + chunk]
        x, y, z = P[..., 0], P[..., 1], P[..., 2]           # (n, 4) each: elementwise is fastest here
        row = lambda r: x * M[r, 0] + y * M[r, 1] + z * M[r, 2] + M[r, 3]
        w = row(3)
        front = w > 1e-6
        ok = front[:, 0] & front[:, 1] & front[:, 2] & front[:, 3]
        w = np.where(front, w, np.float32(1.0))
        inv = 1.0 / w
        sx = (row(0) * inv + 1.0) * half[0]                 # pixels
        sy = (row(1) * inv + 1.0) * half[1]
        width = hairs.width[lo:lo + chunk]
        widest = np.maximum(width[:, 0], width[:, 1])[:, None]
        pad = np.maximum(widest * (view.focal_px * inv), min_width) * 0.5 + 1.0
        b = bounds[lo:lo + chunk]
        # the 4 points' extremes and the 3 sides' sum written out: numpy's reductions along a row of 4 cost
        # 10x an elementwise op (3M hairs: 0.75 s); min and max are exact, the sum in numpy's order
        b[:, 0] = min4(sx - pad)
        b[:, 1] = min4(sy - pad)
        b[:, 2] = max4(sx + pad)
        b[:, 3] = max4(sy + pad)
        b[~ok] = (1.0, 1.0, -1.0, -1.0)
        side = np.hypot(sx[:, 1:] - sx[:, :-1], sy[:, 1:] - sy[:, :-1])
        length = (side[:, 0] + side[:, 1]) + side[:, 2]
        drawn = 0.5 * (np.maximum(width[:, 0] * view.focal_px * inv[:, 0], min_width)
                       + np.maximum(width[:, 1] * view.focal_px * inv[:, 3], min_width))
        frags[lo:lo + chunk] = np.where(ok, (length + 2 * MEAN_REACH) * (drawn + 2 * MEAN_REACH), 0.0)
    return bounds, frags


def screen_bounds(hairs: Hairs, view, min_width: float, chunk: int = 262144) -> np.ndarray:
    """The bounds of :func:`footprint`."""
    return footprint(hairs, view, min_width, chunk)[0]


class RibbonPass:
    """The program that turns hairs into fragments appended to the per-pixel lists."""

    def __init__(self, ctx, settings, per_row: int):
        defines = {**subsamples.DEFINES, "HP_HAIRS_PER_ROW": per_row, "HP_FLATNESS": float(settings.flatness),
                   "HP_MAX_SEGMENTS": int(settings.max_segments),
                   "HP_MAX_VERTICES": 2 * (int(settings.max_segments) + 1)}
        if settings.segment_px > 0:
            defines["HP_SEGMENT_PX"] = float(settings.segment_px)
        if not settings.masks:
            defines["HP_NO_MASKS"] = 1
        self.ctx = ctx
        self.settings = settings
        self.compute = settings.rasteriser == "compute"
        if self.compute:
            self.program = glsl.compute(ctx, "render_ribbon_raster.comp.glsl", defines=defines)
            self.vao = None
        else:
            self.program = glsl.program(ctx, vertex="render_ribbon.vert.glsl", geometry="render_ribbon.geom.glsl",
                                        fragment="render_ribbon.frag.glsl", defines=defines)
            self.vao = ctx.vertex_array(self.program, [])
        self.masks = subsamples.MaskTable(ctx)
        self.bounds = None
        self.index = None

    def set_view(self, view, hair_unit: int, min_width: float | None = None):
        p = self.program
        set_uniform(p, "hp_view_proj", view.view_proj)
        set_uniform(p, "hp_eye", tuple(float(x) for x in view.eye))
        set_uniform(p, "hp_resolution", tuple(float(x) for x in view.resolution))
        set_uniform(p, "hp_focal_px", float(view.focal_px))
        set_uniform(p, "hp_principal_px", view.principal_px)
        set_uniform(p, "hp_min_width_px", float(self.settings.min_width if min_width is None else min_width))
        set_uniform(p, "hp_depth_bias", float(self.settings.depth_bias))
        set_uniform(p, "hp_hairs", hair_unit)
        set_uniform(p, "hp_mask_table", MASK_UNIT)

    def hold_out(self, depth):
        """The skin's depth texture, which holds hair out (the rasteriser's early depth test; the compute
        rasteriser reads it)."""
        if self.compute:
            depth.compare_func = ""   # read as values, not compared
            depth.use(location=DEPTH_UNIT)
            set_uniform(self.program, "hp_skin_depth", DEPTH_UNIT)

    def _run(self, first: int, count: int, ids=None):
        p = self.program
        set_uniform(p, "hp_first", int(first))
        set_uniform(p, "hp_n_hairs", int(count))
        set_uniform(p, "hp_use_ids", ids is not None)
        if ids is not None:
            ids.bind_to_storage_buffer(5)
        run_compute(p, count, GROUP)

    def cull_with(self, bounds: np.ndarray):
        """Draw only the hairs whose :func:`screen_bounds` meet the tile (an index buffer per tile). The
        bounds' four columns are kept contiguous: each tile compares every hair (3M hairs, 34 tiles:
        0.53 s on the (H, 4) array's strided columns, 0.16 s on contiguous ones)."""
        self.bounds = tuple(np.ascontiguousarray(bounds[:, i]) for i in range(4))

    def draw(self, n_hairs: int, tile, resolution, capacity: int, chunk: int):
        """Draw every hair, ``chunk`` per call, into the lists of ``tile`` (x, y, w, h, GL pixels)."""
        x, y, w, h = tile
        W, H = resolution
        p = self.program
        set_uniform(p, "hp_tile", (x, y, w, h))
        set_uniform(p, "hp_tile_ndc", (2.0 * x / W - 1, 2.0 * y / H - 1, 2.0 * (x + w) / W - 1, 2.0 * (y + h) / H - 1))
        set_uniform(p, "hp_capacity", int(capacity))
        self.masks.use(MASK_UNIT)
        if self.bounds is None:
            for lo in range(0, n_hairs, chunk):
                if self.compute:
                    self._run(lo, min(chunk, n_hairs - lo))
                else:
                    self.vao.render(moderngl.POINTS, vertices=min(chunk, n_hairs - lo), first=lo)
            return
        x0, y0, x1, y1 = self.bounds
        ids = np.nonzero((x0 < x + w) & (x1 > x) & (y0 < y + h) & (y1 > y))[0]
        if not len(ids):
            return
        # gl_VertexID of an indexed draw is the index itself: the hair's place in the texture
        ibo = self.ctx.buffer(np.ascontiguousarray(ids, np.uint32))
        if self.compute:
            try:
                for lo in range(0, len(ids), chunk):
                    self._run(lo, min(chunk, len(ids) - lo), ibo)
            finally:
                ibo.release()
            return
        vao = self.ctx.vertex_array(self.program, [], index_buffer=ibo, index_element_size=4)
        try:
            for lo in range(0, len(ids), chunk):
                vao.render(moderngl.POINTS, vertices=min(chunk, len(ids) - lo), first=lo)
        finally:
            vao.release()
            ibo.release()

    def release(self):
        if self.vao is not None:
            self.vao.release()
        self.masks.release()
        self.program.release()
