"""One frame in three steps (after PyTorch3D's rasterizer → fragments → shader):

1. :func:`plan`, on the host: the frame's hair and skin, the view, the layers, and the tiles the
   fragment pool allows (from each hair's estimated fragments) — a frozen :class:`FramePlan`;
2. :func:`allocate`, the GL objects the draw reads and writes — the holdout depth, the shading maps'
   textures, the shadow maps (built, or read from the cache), the hair texture, the ribbon and
   resolve programs, the fragment lists — as :class:`FrameObjects`, released on leaving;
3. :func:`draw_skin` then :func:`draw_hair`: the skin pass fills the holdout depth and the skin's
   layers; the hair's ribbons go into per-pixel fragment lists tile by tile, each tile resolved into
   the passes' channels.

:func:`render_frame` runs the three and splits the channels into the EXR's layers (``passes.py``).
"""

from __future__ import annotations

import logging
import time
from contextlib import contextmanager
from dataclasses import dataclass, field

import moderngl
import numpy as np

from .. import __version__, exr, gl, limits, shadow
from ..model import Hairs, Mesh
from ..scene import RenderSettings, Scene
from . import camera as camera_mod
from . import oit, passes, ribbons, sources
from .camera import View
from .skin import SkinInputs, render_skin
from .uniforms import ShadingInputs, ShadingMaps

log = logging.getLogger("hairpass.render")

HAIR_UNIT = 0   # texture unit of the hair texture; shadow maps and shading maps follow


@dataclass(frozen=True)
class FramePlan:
    """What one frame draws, decided on the host before any GL object is made.

    scene, frame, settings: what is rendered and how; hairs: the frame's :class:`~hairpass.model.Hairs`;
    skin: its posed :class:`~hairpass.model.Mesh` or None; view: the camera's :class:`View` (window and
    scale applied); layers: the extra layers written (``[render] layers``); channels: the resolve's
    float channels per pixel; capacity: fragment nodes in a tile's pool; tiles: (x, y, w, h) GL pixels
    (y up) covering the image; bounds: (H, 4) float32 each hair's screen bounds
    (:func:`ribbons.footprint`); estimate: where the fragments will be; load_s: seconds spent loading.
    """

    scene: Scene
    frame: int | None
    settings: RenderSettings
    hairs: Hairs
    skin: Mesh | None
    view: View
    layers: tuple[str, ...]
    channels: int
    capacity: int
    tiles: tuple[tuple[int, int, int, int], ...]
    bounds: np.ndarray
    estimate: oit.FragmentEstimate
    load_s: float = 0.0

    @property
    def resolution(self) -> tuple[int, int]:
        return self.view.resolution

    @property
    def max_tile(self) -> int:
        """The most pixels of any tile (the size of the per-tile buffers)."""
        return max(t[2] * t[3] for t in self.tiles)

    @property
    def culled(self) -> bool:
        """Whether each tile draws only the hairs whose bounds meet it (an index buffer per tile)."""
        return len(self.tiles) > 1 or len(self.hairs) > self.settings.chunk


def plan(ctx, scene: Scene, frame=None, *, hairs=None, skin=None, window=None, scale: int = 1,
         settings: RenderSettings | None = None) -> FramePlan:
    """The :class:`FramePlan` of ``frame``: its hair and skin loaded unless given; ``window``, ``scale``,
    ``settings`` as :func:`render_frame`'s. Reads ``ctx``'s limits, makes no GL object."""
    settings = settings or scene.render
    t0 = time.perf_counter()
    if hairs is None:
        hairs = sources.load_hairs(scene, frame)
    if skin is None:
        skin = sources.load_skin(scene, frame)
    load_s = time.perf_counter() - t0
    view = camera_mod.make_view(scene.camera, window, scale)
    W, H = view.resolution
    passes.layer_names(scene, settings.layers)   # fails early on clashing light names
    n_ch = passes.channels(len(scene.lights))
    block = gl.max_storage_block(ctx)
    capacity = max(1, min(int(settings.pool_mb * (1 << 20)), block) // oit.NODE_BYTES)
    max_pixels = max(1, block // (4 * n_ch))
    bounds, frags = ribbons.footprint(hairs, view, settings.min_width)
    estimate = oit.FragmentEstimate(W, H, bounds, frags)
    limits.check("fragments", estimate.total, f"{'the still' if frame is None else f'frame {frame}'} would draw about",
                 scene.path or None)
    tiles = oit.plan_tiles_estimated(W, H, max_pixels, capacity, estimate, settings.tile)
    return FramePlan(scene, frame, settings, hairs, skin, view, settings.layers, n_ch, capacity, tuple(tiles),
                     bounds, estimate, load_s)


@dataclass
class FrameObjects:
    """The GL objects of one frame (released together, last made first).

    depth: the (W, H) depth texture the skin fills and the hair is held out against; maps: the shading
    maps' textures; shadows: the frame's shadow maps; shading: what the skin and the resolve are shaded
    with; hair: the hairs' texture; ribbons: the program drawing them into the lists; resolve: the
    compute pass turning a tile's lists into channels; lists: the per-pixel fragment lists of a tile;
    fbo: the hair's framebuffer (the holdout depth, tested, not written).
    """

    depth: moderngl.Texture | None = None
    maps: ShadingMaps | None = None
    shadows: shadow.ShadowMaps | None = None
    shading: ShadingInputs | None = None
    hair: ribbons.HairTexture | None = None
    ribbons: ribbons.RibbonPass | None = None
    resolve: oit.ResolvePass | None = None
    lists: oit.FragmentLists | None = None
    fbo: moderngl.Framebuffer | None = None
    made: list = field(default_factory=list)

    def keep(self, name: str, obj):
        setattr(self, name, obj)
        self.made.append(obj)
        return obj

    def release(self):
        for o in reversed(self.made):
            o.release()
        self.made.clear()


@contextmanager
def allocate(ctx, p: FramePlan, shadow_cache=None):
    """Make the frame's :class:`FrameObjects` (see :func:`hairpass.shadow.build` for ``shadow_cache``);
    released, with a parked framebuffer bound, on leaving."""
    objs = FrameObjects()
    scene, settings = p.scene, p.settings
    try:
        gl.park(ctx)
        objs.keep("depth", ctx.depth_texture(p.resolution))
        objs.keep("maps", ShadingMaps.from_scene(ctx, scene))
        objs.keep("shadows", shadow.build(ctx, scene, p.hairs, p.skin, p.frame, cache=shadow_cache))
        gl.park(ctx)   # the shadow stage may leave a released framebuffer bound
        objs.shading = ShadingInputs.of(scene, objs.maps, objs.shadows, HAIR_UNIT + 1)
        hair = objs.keep("hair", ribbons.HairTexture(ctx, p.hairs, settings.chunk))
        objs.keep("ribbons", ribbons.RibbonPass(ctx, settings, hair.per_row))
        objs.keep("resolve", oit.ResolvePass(ctx, len(scene.lights), p.channels, hair.per_row, settings.batch,
                                             p.max_tile, shadowed=objs.shadows.shadowed(),
                                             map_flags=objs.maps.flags))
        objs.keep("lists", oit.FragmentLists(ctx, p.max_tile, p.capacity))
        objs.keep("fbo", ctx.framebuffer(depth_attachment=objs.depth))
        yield objs
    finally:
        gl.park(ctx)
        objs.release()


def draw_skin(ctx, p: FramePlan, objs: FrameObjects) -> dict:
    """The skin pass: fills ``objs.depth`` and returns the skin's layers (GL orientation; zeros where
    the scene has a ``[skin]`` but the frame's mesh has no triangles)."""
    scene = p.scene
    layers = render_skin(ctx, SkinInputs(p.skin, p.view, objs.depth, objs.shading, p.settings.skin_samples))
    if scene.skin is not None and not layers:
        W, H = p.resolution
        layers = {"skin": np.zeros((H, W, 4), np.float32)}
        for l in scene.lights:
            layers[f"skin_{l.name}"] = np.zeros((H, W, 3), np.float32)
            layers[f"skin_shadow_{l.name}"] = np.zeros((H, W, 1), np.float32)
    return layers


def draw_hair(ctx, p: FramePlan, objs: FrameObjects) -> tuple[np.ndarray, oit.TileStats]:
    """Every tile's fragments drawn and resolved: (H, W, channels) float32, row 0 at the top."""
    rib, res, fbo = objs.ribbons, objs.resolve, objs.fbo
    objs.hair.use(HAIR_UNIT)
    rib.set_view(p.view, HAIR_UNIT)
    if p.culled:
        rib.cull_with(p.bounds)
    gl.set_uniform(res.program, "hp_hairs", HAIR_UNIT)
    gl.set_uniform(res.program, "hp_min_transmittance", float(p.settings.min_transmittance))
    objs.shading.bind(res.program)
    fbo.use()
    fbo.viewport = (0, 0, *p.resolution)
    ctx.enable(moderngl.DEPTH_TEST)
    ctx.disable(moderngl.BLEND | moderngl.CULL_FACE)
    ctx.depth_func = "<"
    fbo.depth_mask = False
    objs.lists.bind()
    out = oit.render_tiles(ctx, fbo, rib, objs.lists, res, len(p.hairs), p.resolution, list(p.tiles),
                           p.settings.chunk)
    fbo.depth_mask = True
    return out


def render_frame(scene, frame=None, ctx=None, *, hairs=None, skin=None, window=None, scale: int = 1,
                 settings: RenderSettings | None = None, stats: dict | None = None,
                 shadow_cache=None) -> exr.Image:
    """Render ``frame`` of ``scene`` (its hair and skin loaded unless given) into an
    :class:`~hairpass.exr.Image`: the layers of :func:`hairpass.render.passes.layer_names`, row 0 at
    the top, and the metadata of the EXR.

    ``window`` (x0, y0, w, h pixels of the full frame) and ``scale`` render a crop at ``scale`` x
    ``scale`` the pixels (a supersampled reference); ``settings`` overrides ``[render]``; ``stats``,
    if given, is filled with timings and tile statistics; ``shadow_cache``: where the shadow maps are
    reused from or saved to (a path or a cache folder, see :func:`hairpass.shadow.build`).
    """
    t0 = time.perf_counter()
    with gl.context(ctx) as ctx:
        p = plan(ctx, scene, frame, hairs=hairs, skin=skin, window=window, scale=scale, settings=settings)
        with allocate(ctx, p, shadow_cache) as objs:
            t_skin0 = time.perf_counter()
            skin_layers = draw_skin(ctx, p, objs)
            t_skin = time.perf_counter()
            hair_out, tstats = draw_hair(ctx, p, objs)
            t_hair = time.perf_counter()
        renderer = gl.renderer(ctx)
    layers = passes.split_layers(scene, hair_out, skin_layers, p.layers)
    meta = {**camera_mod.metadata(scene.camera), "glRenderer": renderer, "hairpassVersion": __version__,
            "sceneHash": scene.digest(), "hairCount": len(p.hairs)}
    if frame is not None:
        meta["frame"] = int(frame)
    if stats is not None:
        stats.update(load_s=p.load_s, skin_s=t_skin - t_skin0, hair_s=t_hair - t_skin,
                     total_s=t_hair - t0, tiles=tstats.tiles, tiles_redone=tstats.redone,
                     fragments=tstats.fragments, max_tile_fragments=tstats.max_fragments,
                     estimated_fragments=p.estimate.total, capacity=p.capacity, renderer=renderer)
    log.info("%s: %d hairs, %d tiles (%d redone), %d fragments, %.2f s (%s)",
             "still" if frame is None else f"frame {frame}", len(p.hairs),
             tstats.tiles, tstats.redone, tstats.fragments, t_hair - t0, renderer)
    return exr.Image(layers, meta)


def write_frame(scene, frame, path, ctx=None, **kw):
    """Render ``frame`` and write it as one lossless multi-layer EXR (temporary name, then renamed)."""
    settings = kw.get("settings") or scene.render
    kw["settings"] = settings
    img = render_frame(scene, frame, ctx, **kw)
    exr.write(path, img.layers, img.meta, compression=settings.compression)
    return img
