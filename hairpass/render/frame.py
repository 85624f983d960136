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

Named groups of hair are one frame's hair: their hairs are drawn together (one fragment list per
pixel, so a whisker in front of the mane is in front, and one shadow map per light, so they shadow
each other), each hair carrying its group's index for its shading, its matte and its lit layers.
With ``[render] motion_samples`` > 1, :func:`render_frame` renders the frame at each time sample across
the shutter, the hair and the skin moved between the frame and its neighbour, and averages them.
"""

from __future__ import annotations

import json
import logging
import time
from contextlib import contextmanager
from dataclasses import dataclass, field, replace

import moderngl
import numpy as np

from .. import __version__, cryptomatte, exr, gl, limits, shadow
from ..errors import InputError
from ..model import Hairs, Mesh
from ..scene import RenderSettings, Scene
from ..scene.render import half_channels
from . import camera as camera_mod
from . import holdout, oit, passes, ribbons, sources
from .camera import View
from .skin import SkinInputs, render_skin, screen_box
from .uniforms import ShadingInputs, ShadingMaps, load_maps

log = logging.getLogger("hairpass.render")

HAIR_UNIT = 0   # texture unit of the hair texture; shadow maps and shading maps follow
MOTION_UNIT = 14   # the next frame's hairs (the motion layer): below the ribbons' mask table (15)


@dataclass(frozen=True)
class FramePlan:
    """What one frame draws, decided on the host before any GL object is made.

    scene, frame, settings: what is rendered and how; hairs: the frame's :class:`~hairpass.model.Hairs`;
    skin: its posed :class:`~hairpass.model.Mesh` or None; view: the camera's :class:`View` (window and
    scale applied); layers: the extra layers written (``[render] layers``); channels: the resolve's
    float channels per pixel; capacity: fragment nodes in a tile's pool; tiles: (x, y, w, h) GL pixels
    (y up) covering the image; bounds: (H, 4) float32 each hair's screen bounds
    (:func:`ribbons.footprint`); estimate: where the fragments will be; load_s: seconds spent loading;
    group: (H,) uint16 each hair's group, or None for a scene of one; layout: where the optional
    channels go (:class:`passes.Layout`); next_P: (H, 4, 3) float32 the hairs' control points on the
    next frame (the motion layer), or None; skin_next: (V, 3) float32 the skin's vertices on the next
    frame (the motion layer, where the scene has a skin), or None; window: (x, y, w, h) GL pixels (y up)
    of the frame that anything is drawn in (:func:`content_window`): the layers are made this size.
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
    group: np.ndarray | None = None
    layout: passes.Layout | None = None
    next_P: np.ndarray | None = None
    skin_next: np.ndarray | None = None
    window: tuple[int, int, int, int] | None = None

    @property
    def resolution(self) -> tuple[int, int]:
        return self.view.resolution

    @property
    def box(self) -> tuple[int, int, int, int]:
        """:attr:`window`, or the whole frame."""
        return self.window if self.window is not None else (0, 0, *self.resolution)

    @property
    def max_tile(self) -> int:
        """The most pixels of any tile (the size of the per-tile buffers)."""
        return max(t[2] * t[3] for t in self.tiles)

    @property
    def opaque(self) -> bool:
        """Whether every hair's opacity is 1 (the resolve's A-buffer then keeps a bit a point)."""
        return bool(len(self.hairs)) and float(self.hairs.opacity.min()) >= 1.0

    @property
    def culled(self) -> bool:
        """Whether each tile draws only the hairs whose bounds meet it (an index buffer per tile)."""
        return len(self.tiles) > 1 or len(self.hairs) > self.settings.chunk


def gather(scene: Scene, hairs) -> tuple[Hairs, np.ndarray | None]:
    """One frame's hair as one :class:`Hairs` and each hair's group (None for a scene of one group):
    ``hairs`` is a Hairs (every hair in the first group) or one Hairs per group, in the scene's order."""
    if isinstance(hairs, Hairs):
        return hairs, None
    parts = list(hairs)
    if len(parts) != len(scene.hair_groups):
        raise InputError(f"{len(parts)} sets of hairs for the scene's {len(scene.hair_groups)} groups of hair",
                         scene.path or None)
    if len(parts) == 1:
        return parts[0], None
    group = np.repeat(np.arange(len(parts), dtype=np.uint16), [len(p) for p in parts])
    return Hairs.concat(parts), group


class _Mismatch(Exception):
    """Neighbouring frames whose hairs or skin do not match (not a missing frame: :func:`_ahead` goes on
    past those)."""


def _ahead(scene, frame, now: np.ndarray, neighbour) -> np.ndarray:
    """``now``'s points on the next frame: ``neighbour(step)``'s, the points of frame + step (it raises
    InputError or FileNotFoundError where that frame has no inputs, :class:`_Mismatch` where they do not
    match this frame's: an InputError naming the scene); on the last frame the step from the previous
    one carried on; on a still, ``now``."""
    if frame is None:
        return now
    for step in (1, -1):
        try:
            other = neighbour(step)
        except _Mismatch as e:
            raise InputError(str(e), scene.path or None) from None
        except (InputError, FileNotFoundError):
            continue
        return other if step == 1 else (2 * now - other).astype(np.float32)
    return now


def next_frame_points(scene, frame, hairs: Hairs, loader) -> np.ndarray:
    """(H, 4, 3) float32 the frame's hairs' control points on the next frame (:func:`_ahead`) — the
    same hairs, since interpolation is frame-stable; a count that differs is an error naming both frames."""
    def neighbour(step):
        other, _ = gather(scene, loader(scene, frame + step))
        if len(other) != len(hairs):
            raise _Mismatch(f"the hair of frames {frame} and {frame + step} differs in count ({len(hairs)}, "
                            f"{len(other)}): the motion layer and motion blur need the same hairs on "
                            f"neighbouring frames (level of detail by the camera can change them)")
        return other.P
    return _ahead(scene, frame, hairs.P, neighbour)


def next_skin_points(scene, frame, skin: Mesh | None) -> np.ndarray | None:
    """(V, 3) float32 the skin's vertices on the next frame (:func:`_ahead`), None without a skin; a
    neighbour whose mesh differs from this frame's is an error naming both frames."""
    if skin is None:
        return None

    def neighbour(step):
        other = sources.load_skin(scene, frame + step)
        if other is None:   # a skin given to a scene without [skin]: no other frames of it
            raise FileNotFoundError(f"no [skin] for frame {frame + step}")
        if not other.same_topology(skin):
            raise _Mismatch(f"the skin of frames {frame} and {frame + step} differs in its vertices or faces: "
                            f"the motion layer needs the same mesh on neighbouring frames")
        return other.P
    return _ahead(scene, frame, skin.P, neighbour)


def plan(ctx, scene: Scene, frame=None, *, hairs=None, skin=None, window=None, scale: int = 1,
         settings: RenderSettings | None = None, loader=None, next_P: np.ndarray | None = None,
         skin_next: np.ndarray | None = None) -> FramePlan:
    """The :class:`FramePlan` of ``frame``: its hair and skin loaded unless given (``hairs``: a Hairs
    or one per group; ``loader(scene, frame)`` gives one Hairs per group, default
    :func:`sources.load_groups`); ``window``, ``scale``, ``settings`` as :func:`render_frame`'s;
    ``next_P`` the hairs on the next frame (the motion layer), else loaded when it is asked for;
    ``skin_next`` the same for the skin's vertices. Reads ``ctx``'s limits, makes no GL object."""
    settings = settings or scene.render
    loader = loader or sources.load_groups
    t0 = time.perf_counter()
    if skin is None:   # first: the hair's control file may still be on its way (hairpass.readahead)
        skin = sources.load_skin(scene, frame)
    if hairs is None:
        hairs = loader(scene, frame)
    hairs, group = gather(scene, hairs)
    if passes.MOTION in settings.layers and next_P is None:
        next_P = next_frame_points(scene, frame, hairs, loader)
    if passes.MOTION in settings.layers and skin_next is None:
        skin_next = next_skin_points(scene, frame, skin)
    load_s = time.perf_counter() - t0
    view = camera_mod.make_view(scene.camera, window, scale)
    W, H = view.resolution
    passes.layer_names(scene, settings.layers)   # fails early on clashing light names
    layout = passes.Layout.of(scene, settings.layers)
    n_ch = layout.channels
    block = gl.max_storage_block(ctx)
    capacity = oit.pool_capacity(ctx, settings.pool_mb)
    max_pixels = max(1, block // (4 * n_ch))
    bounds, frags = ribbons.footprint(hairs, view, settings.min_width)
    estimate = oit.FragmentEstimate(W, H, bounds, frags)
    limits.check("fragments", estimate.total, f"{'the still' if frame is None else f'frame {frame}'} would draw about",
                 scene.path or None)
    capacity = oit.pool_for(capacity, estimate.total)
    # only where the hair can be: the rest of the frame's hair channels stay 0 unresolved
    region = oit.hair_region(bounds, W, H)
    tiles = oit.plan_tiles_estimated(W, H, max_pixels, capacity, estimate, settings.tile, region=region)
    window = None
    if settings.crop:
        window = content_window(view, region if oit.in_frame(bounds, W, H).any() else None, skin)
    return FramePlan(scene, frame, settings, hairs, skin, view, settings.layers, n_ch, capacity, tuple(tiles),
                     bounds, estimate, load_s, group, layout, next_P, skin_next, window)


def content_window(view: View, region, skin: Mesh | None) -> tuple[int, int, int, int]:
    """(x, y, w, h) GL pixels (y up): the part of the frame anything is drawn in — the union of the
    hair's ``region`` (:func:`oit.hair_region`, the pixels its ribbons can reach; None where no hair is
    in the frame) and the skin's
    :func:`~hairpass.render.skin.screen_box`. Every layer is 0 outside it (the EXR's convention outside
    its data window), so the layers, their reads from GL and their copies are this size, not the
    frame's: Spot at 1080p fills a third of it. The whole frame where the skin reaches behind the eye;
    one pixel at the origin where nothing is in view."""
    W, H = view.resolution
    boxes = [region] if region is not None else []
    if skin is not None and len(skin.triangles):
        b = screen_box(skin, view)
        if b is None:
            return 0, 0, W, H
        if b[2] > 0 and b[3] > 0:
            boxes.append(b)
    if not boxes:
        return 0, 0, 1, 1
    x0, y0 = min(b[0] for b in boxes), min(b[1] for b in boxes)
    x1, y1 = max(b[0] + b[2] for b in boxes), max(b[1] + b[3] for b in boxes)
    return x0, y0, x1 - x0, y1 - y0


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
    motion: ribbons.MotionTexture | None = None
    ribbons: ribbons.RibbonPass | None = None
    resolve: oit.ResolvePass | None = None
    lists: oit.FragmentLists | None = None
    fbo: moderngl.Framebuffer | None = None
    made: list = field(default_factory=list)
    shadow_s: float = 0.0   # seconds: the shadow maps' build (or their read from the cache)
    setup_s: float = 0.0    # the rest of the allocation: the hair texture (per-hair shading), programs, buffers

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
        t0 = time.perf_counter()
        gl.park(ctx)
        objs.keep("depth", ctx.depth_texture(p.resolution))
        objs.keep("maps", ShadingMaps.from_scene(ctx, scene))
        t_shadow = time.perf_counter()
        objs.keep("shadows", shadow.build(ctx, scene, p.hairs, p.skin, p.frame, cache=shadow_cache))
        objs.shadow_s = time.perf_counter() - t_shadow   # the build ends reading its maps back: finished
        gl.park(ctx)   # the shadow stage may leave a released framebuffer bound
        objs.shading = ShadingInputs.of(scene, objs.maps, objs.shadows, HAIR_UNIT + 1)
        hair = objs.keep("hair", ribbons.HairTexture(ctx, p.hairs, settings.chunk, scene.shading,
                                                     objs.maps.images, p.group,
                                                     looks(scene, objs.maps.images) if p.group is not None else None))
        if p.next_P is not None:
            objs.keep("motion", ribbons.MotionTexture(ctx, p.next_P, hair.per_row))
        objs.keep("ribbons", ribbons.RibbonPass(ctx, settings, hair.per_row))
        objs.keep("resolve", oit.ResolvePass(ctx, len(scene.lights), p.channels, hair.per_row, settings.batch,
                                             p.max_tile, shadowed=objs.shadows.shadowed(),
                                             map_flags=objs.maps.flags, opaque=p.opaque,
                                             footprint=settings.shadow_footprint, extra=group_defines(p)))
        objs.keep("fbo", ctx.framebuffer(depth_attachment=objs.depth))
        objs.setup_s = time.perf_counter() - t0 - objs.shadow_s
        yield objs
    finally:
        gl.park(ctx)
        objs.release()


def looks(scene, scene_maps: dict) -> list[tuple]:
    """Each group's (shading, the pictures of its maps) for the host's per-hair shading: the scene's
    own maps where a group shades with the scene's ``[shading]`` (or with the same maps)."""
    out, pictures = [], {}
    for g in scene.hair_groups:
        sh = scene.shading_of(g)
        paths = tuple(getattr(sh, m) for m in ("colour_map", "ks_map", "shift_map", "diffuse_map"))
        if sh is scene.shading:
            pictures.setdefault(paths, scene_maps)
        if paths not in pictures:
            pictures[paths] = load_maps(sh)
        out.append((sh, pictures[paths]))
    return out


def group_defines(p: FramePlan) -> dict:
    """The resolve's defines for the frame's groups and optional channels (none for one group and
    the default layers: the program is then the one it always was)."""
    d = dict(p.layout.defines())
    n = len(p.scene.hair_groups)
    if n > 1 or d:
        d["HP_NGROUPS"] = n
    if n > 1:
        d["HP_GROUP_SHADING"] = 1
    if p.layout.group_lit >= 0:
        d["HP_NLITGROUPS"] = len(p.layout.lit_groups)
    return d


def draw_skin(ctx, p: FramePlan, objs: FrameObjects) -> dict:
    """The skin pass: fills ``objs.depth`` and returns the skin's layers within the plan's window (GL
    orientation; zeros where the scene has a ``[skin]`` but the frame's mesh has no triangles)."""
    scene = p.scene
    layers = render_skin(ctx, SkinInputs(p.skin, p.view, objs.depth, objs.shading, p.settings.skin_samples,
                                         p.settings.shadow_footprint, p.skin_next, p.box))
    if scene.skin is not None and not layers:
        W, H = p.box[2:]
        layers = {"skin": np.zeros((H, W, 4), np.float32)}
        for l in scene.lights:
            layers[f"skin_{l.name}"] = np.zeros((H, W, 3), np.float32)
            layers[f"skin_shadow_{l.name}"] = np.zeros((H, W, 1), np.float32)
    return layers


def draw_hair(ctx, p: FramePlan, objs: FrameObjects) -> tuple[np.ndarray, oit.TileStats]:
    """Every tile's fragments drawn and resolved: (h, w, channels) float32 of the plan's window, row 0
    at the top."""
    rib, res, fbo = objs.ribbons, objs.resolve, objs.fbo
    objs.hair.use(HAIR_UNIT)
    rib.set_view(p.view, HAIR_UNIT)
    rib.hold_out(objs.depth)
    hide = behind_skin(p, objs.depth)
    capacity = p.capacity
    if hide is not None:   # left out of every tile: each could only make fragments the skin holds out
        rib.cull_with(np.where(hide[:, None], np.float32([1.0, 1.0, -1.0, -1.0]), p.bounds))
        # the pool for the fullest tile of the hairs left, not of every hair (each of its pages is
        # touched as it is made: the 300k frame's 134 MB took 0.1 s)
        kept = p.estimate.without(hide)
        capacity = oit.pool_for(p.capacity, max(kept.within(t) for t in p.tiles))
    elif p.culled:
        rib.cull_with(p.bounds)
    objs.keep("lists", oit.FragmentLists(ctx, p.max_tile, capacity))
    gl.set_uniform(res.program, "hp_hairs", HAIR_UNIT)
    gl.set_uniform(res.program, "hp_min_transmittance", float(p.settings.min_transmittance))
    gl.set_uniform(res.program, "hp_pixel_angle", 1.0 / float(p.view.focal_px))
    if objs.motion is not None:
        objs.motion.use(MOTION_UNIT)
        gl.set_uniform(res.program, "hp_hairs_next", MOTION_UNIT)
        gl.set_uniform(res.program, "hp_view_proj", p.view.view_proj)
        gl.set_uniform(res.program, "hp_resolution", tuple(float(x) for x in p.view.resolution))
    objs.shading.bind(res.program)
    fbo.use()
    fbo.viewport = (0, 0, *p.resolution)
    ctx.enable(moderngl.DEPTH_TEST)
    ctx.disable(moderngl.BLEND | moderngl.CULL_FACE)
    ctx.depth_func = "<"
    fbo.depth_mask = False
    objs.lists.bind()
    out = oit.render_tiles(ctx, fbo, rib, objs.lists, res, len(p.hairs), p.resolution, list(p.tiles),
                           p.settings.chunk, p.box)
    fbo.depth_mask = True
    out[1].held_out = 0 if hide is None else int(hide.sum())
    out[1].capacity = capacity
    return out


def behind_skin(p: FramePlan, depth) -> np.ndarray | None:
    """Which hairs lie wholly behind the skin the skin pass left in ``depth`` (:mod:`.holdout`), or None
    where the frame has no skin or none does."""
    if p.skin is None or not len(p.hairs):
        return None
    W, H = p.resolution
    skin = np.frombuffer(depth.read(), np.float32).reshape(H, W)
    hide = holdout.hidden(p.hairs.P, p.hairs.width, p.bounds, p.view, skin, p.settings.depth_bias,
                          p.settings.min_width)
    return hide if hide.any() else None


def render_frame(scene, frame=None, ctx=None, *, hairs=None, skin=None, window=None, scale: int = 1,
                 settings: RenderSettings | None = None, stats: dict | None = None,
                 shadow_cache=None, loader=None, windowed: bool = False) -> exr.Image:
    """Render ``frame`` of ``scene`` (its hair and skin loaded unless given) into an
    :class:`~hairpass.exr.Image`: the layers of :func:`hairpass.render.passes.layer_names`, row 0 at
    the top, and the metadata of the EXR.

    ``hairs``: a :class:`~hairpass.model.Hairs`, or one per group of the scene (``scene.hair_groups``);
    ``loader(scene, frame)``: where the hair of a frame comes from, one Hairs per group (default
    :func:`sources.load_groups`; the shot stage's cache) — the frame's when ``hairs`` is not given, its
    neighbours' for the motion layer and motion blur. ``window`` (x0, y0, w, h pixels of the full
    frame) and ``scale`` render a crop at ``scale`` x ``scale`` the pixels (a supersampled reference);
    ``settings`` overrides ``[render]``; ``stats``, if given, is filled with timings and tile
    statistics; ``shadow_cache``: where the shadow maps are reused from or saved to (a path or a cache
    folder, see :func:`hairpass.shadow.build`). ``windowed``: the layers only of the part of the frame
    anything is drawn in (:func:`content_window`, with ``[render] crop``), the Image's ``offset`` and
    ``size`` placing them (what :func:`write_frame` writes); default: the whole frame's.
    """
    t0 = time.perf_counter()
    settings = settings or scene.render
    kw = dict(window=window, scale=scale, settings=settings, shadow_cache=shadow_cache, loader=loader)
    with gl.context(ctx) as ctx:
        if settings.motion_samples > 1 and frame is not None:
            p, hair_out, skin_layers, tstats, times = _render_blurred(ctx, scene, frame, hairs, skin, **kw)
        else:
            p, hair_out, skin_layers, tstats, times = _render_once(ctx, scene, frame, hairs, skin, **kw)
        renderer = gl.renderer(ctx)
    layers = passes.split_layers(scene, hair_out, skin_layers, p.layers, p.layout)
    meta = {**camera_mod.metadata(scene.camera), "glRenderer": renderer, "hairpassVersion": __version__,
            "sceneHash": scene.digest(), "hairCount": len(p.hairs)}
    if frame is not None:
        meta["frame"] = int(frame)
    if scene.groups:   # named groups: their names, in order (the review page lists them), and their lobes
        meta["hairGroups"] = " ".join(g.name for g in scene.groups)
        meta["hairGroupShading"] = json.dumps(scene.group_lobes(), sort_keys=True)
    if "cryptomatte" in p.layers:
        meta.update(cryptomatte.metadata(cryptomatte.HAIR, passes.crypto_names(scene)))
    if settings.motion_samples > 1 and frame is not None:
        meta["motionSamples"] = int(settings.motion_samples)
        meta["shutter"] = f"{settings.shutter[0]:g} {settings.shutter[1]:g}"
    t_hair = time.perf_counter()
    if stats is not None:
        stats.update(load_s=p.load_s, plan_s=times[4], shadow_s=times[2], setup_s=times[3], skin_s=times[0],
                     hair_s=times[1],
                     total_s=t_hair - t0, tiles=tstats.tiles,
                     tiles_redone=tstats.redone, fragments=tstats.fragments,
                     max_tile_fragments=tstats.max_fragments, held_out=tstats.held_out,
                     estimated_fragments=p.estimate.total,
                     capacity=tstats.capacity or p.capacity, renderer=renderer)
    log.info("%s: %d hairs, %d tiles (%d redone), %d fragments, %.2f s (%s)",
             "still" if frame is None else f"frame {frame}", len(p.hairs),
             tstats.tiles, tstats.redone, tstats.fragments, t_hair - t0, renderer)
    x, y, w, h = p.box
    W, H = p.resolution
    img = exr.Image(layers, meta, offset=(x, H - y - h), size=(W, H))
    return img if windowed else img.whole()


def _render_once(ctx, scene, frame, hairs, skin, *, window, scale, settings, shadow_cache, loader, next_P=None,
                 skin_next=None):
    """One picture of the frame's hair and skin: (plan, the resolve's channels, the skin's layers, the
    tiles' statistics, (skin, hair, shadow build, set-up, plan seconds)); the plan's seconds are those
    besides loading (the hairs' bounds and fragment estimates, the tiles)."""
    t_plan = time.perf_counter()
    p = plan(ctx, scene, frame, hairs=hairs, skin=skin, window=window, scale=scale, settings=settings,
             loader=loader, next_P=next_P, skin_next=skin_next)
    plan_s = time.perf_counter() - t_plan - p.load_s
    with allocate(ctx, p, shadow_cache) as objs:
        t_skin0 = time.perf_counter()
        skin_layers = draw_skin(ctx, p, objs)
        t_skin = time.perf_counter()
        hair_out, tstats = draw_hair(ctx, p, objs)
        t_hair = time.perf_counter()
    return p, hair_out, skin_layers, tstats, (t_skin - t_skin0, t_hair - t_skin, objs.shadow_s, objs.setup_s, plan_s)


def shutter_times(settings: RenderSettings) -> np.ndarray:
    """The motion blur's time samples, frames from the frame: stratified across the shutter (the centre
    of each of ``motion_samples`` equal parts of it)."""
    t0, t1 = settings.shutter
    n = settings.motion_samples
    return t0 + (t1 - t0) * (np.arange(n) + 0.5) / n


def _neighbour(scene, frame, loader, step: int):
    """The hair (one Hairs) and skin of ``frame + step``, or None where that frame has no inputs."""
    try:
        other, _ = gather(scene, loader(scene, frame + step))
        return other, sources.load_skin(scene, frame + step)
    except (InputError, FileNotFoundError):
        return None


def _moved(a: np.ndarray, b: np.ndarray, t: float) -> np.ndarray:
    return (a.astype(np.float64) * (1.0 - t) + b.astype(np.float64) * t).astype(np.float32)


def _render_blurred(ctx, scene, frame, hairs, skin, *, window, scale, settings, shadow_cache, loader):
    """True motion blur: the frame rendered at each of :func:`shutter_times`, its hair's control points
    and its skin's vertices moved linearly toward the neighbouring frame's (the next one for a time
    after the frame, the previous one before it; the other side's step carried on where a neighbour
    is missing), and the pictures averaged (the depth: the nearest). Returns what
    :func:`_render_once` does, summed over the samples."""
    loader = loader or sources.load_groups
    hairs, group = gather(scene, hairs if hairs is not None else loader(scene, frame))
    skin = skin if skin is not None else sources.load_skin(scene, frame)
    sides = {s: _neighbour(scene, frame, loader, s) for s in (1, -1)}
    for s, got in sides.items():
        if got is not None and len(got[0]) != len(hairs):
            raise InputError(f"the hair of frames {frame} and {frame + s} differs in count ({len(hairs)}, "
                             f"{len(got[0])}): motion blur needs the same hairs on neighbouring frames",
                             scene.path or None)
    one = replace(settings, motion_samples=1, crop=False)   # the whole frame: each sample's window would differ
    parts = [hairs] if group is None else [hairs.take(group == g) for g in range(len(scene.hair_groups))]
    velocity = skin_velocity = None
    if passes.MOTION in settings.layers:   # the frame's velocity, carried with the moved hair and skin
        velocity = next_frame_points(scene, frame, hairs, loader) - hairs.P
        if skin is not None:
            skin_velocity = next_skin_points(scene, frame, skin) - skin.P
    acc = skin_acc = depth = None
    times = [0.0] * 5
    stats = oit.TileStats()
    for t in shutter_times(settings):
        step = 1 if t >= 0 else -1
        got, sign = (sides[step], 1.0) if sides[step] is not None else (sides[-step], -1.0)
        P_t, skin_t, next_P, skin_next = hairs.P, skin, None, None
        if got is not None:
            u = sign * abs(float(t))
            P_t = _moved(hairs.P, got[0].P, u)
            if skin is not None and got[1] is not None and got[1].same_topology(skin):
                skin_t = replace(skin, P=_moved(skin.P, got[1].P, u))
        if velocity is not None:
            next_P = (P_t + velocity).astype(np.float32)
        if skin_velocity is not None:
            skin_next = (skin_t.P + skin_velocity).astype(np.float32)
        moved = [replace(h, P=P_t[group == g] if group is not None else P_t) for g, h in enumerate(parts)]
        p, out, skin_layers, ts, tt = _render_once(ctx, scene, frame, moved, skin_t, window=window, scale=scale,
                                                   settings=one, shadow_cache=shadow_cache, loader=loader,
                                                   next_P=next_P, skin_next=skin_next)
        d = out[..., passes.HAIR["depth"][0]].copy()
        depth = d if depth is None else np.where((depth == 0) | ((d > 0) & (d < depth)), d, depth)
        acc = out.astype(np.float64) if acc is None else acc + out
        skin_acc = {k: v.astype(np.float64) for k, v in skin_layers.items()} if skin_acc is None else \
            {k: skin_acc[k] + v for k, v in skin_layers.items()}
        times = [a + b for a, b in zip(times, tt)]
        stats.tiles += ts.tiles
        stats.redone += ts.redone
        stats.fragments += ts.fragments
        stats.max_fragments = max(stats.max_fragments, ts.max_fragments)
        stats.held_out = max(stats.held_out, ts.held_out)
        stats.capacity = max(stats.capacity, ts.capacity)
    n = settings.motion_samples
    hair_out = (acc / n).astype(np.float32)
    hair_out[..., passes.HAIR["depth"][0]] = depth
    skin_layers = {k: (v / n).astype(np.float32) for k, v in skin_acc.items()}
    return replace(p, settings=settings), hair_out, skin_layers, stats, tuple(times)


def write_frame(scene, frame, path, ctx=None, *, writer=None, **kw):
    """Render ``frame`` and write it as one lossless multi-layer EXR (temporary name, then renamed).

    ``writer``: a callable ``writer(path, layers, meta, compression=, half=, crop=, offset=, size=)``
    that writes it instead of :func:`hairpass.exr.write` (the shot loop's write-behind process); returns
    what it returns, else the Image (its layers those of the frame's window: ``render_frame``'s
    ``windowed``).
    """
    settings = kw.get("settings") or scene.render
    kw["settings"] = settings
    img = render_frame(scene, frame, ctx, windowed=True, **kw)
    half = half_channels(img.layers) if settings.half else False
    # the data window found here, where the layers are still views of the resolve's one array
    crop = exr.content_box(img.layers.values(), *img.shape) if settings.crop else False
    place = dict(compression=settings.compression, half=half, crop=crop, offset=img.offset, size=img.size)
    if writer is not None:
        return writer(path, img.layers, img.meta, **place)
    exr.write(path, img.layers, img.meta, **place)
    return img
