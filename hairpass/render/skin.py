"""The skin pass: the posed mesh into the depth buffer that holds the hair out, and into the
``skin``, ``skin_<light>`` and ``skin_shadow_<light>`` layers (``glsl/render_skin.*.glsl``).

At one sample a pixel (``[render] skin_samples = 1``) the layers and the holdout depth are one pass.
With n > 1 that pass stays as it is (the depth the hair is held out against, the shading at every
pixel centre) and a second pass measures only coverage: the mesh drawn into an n-sample 8-bit target
that every covered sample sets to 1 (``glsl/render_skin_cover.frag.glsl``: no lighting, no shadow
lookups, no depth), resolved by the driver's box average (k/n, read back exactly: :data:`COVER_BYTES`).
Only the pixels of the skin's outline change:

* covered at the centre by the one-sample pass and only partly by the samples: its colours x the
  coverage (premultiplied), the shadow as it is;
* not covered at the centre but by some samples (the outer half of the outline): the unpremultiplied
  colours and shadow of its covered 8-neighbours (their mean), x the coverage. The skin a sample there
  sees is within a pixel of those neighbours' centres.

So the interior is bit-identical to one sample, and the whole second pass costs a coverage raster.
``skin_shadow_<light>`` is never premultiplied: the comp masks the premultiplied ``skin_<light>`` with
it as it is.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import moderngl
import numpy as np

from .. import gl, glsl
from ..model import Mesh
from ..obj import vertex_normals
from .camera import View
from .passes import SKIN_MOTION as MOTION
from .uniforms import ShadingInputs

log = logging.getLogger("hairpass.render")

GROUP = 7   # lights per pass: attachment 0 is `skin`, 1..7 one light each (8 colour attachments)
MSAA_BUDGET = 256 << 20   # bytes of multisampled colour + depth; a larger frame is drawn in bands of rows
ATTRIBUTES = (("in_position", 3), ("in_normal", 3), ("in_uv", 2))
_CLAMPED: set = set()   # (asked, most) pairs already logged


@dataclass(frozen=True)
class SkinInputs:
    """What the skin pass draws with.

    mesh: the frame's posed :class:`~hairpass.model.Mesh` (None or no triangles: the holdout is only
    cleared, no layers); view: the camera's :class:`~hairpass.render.camera.View`; depth: the (W, H)
    depth texture the pass fills (the holdout the hair is tested against); shading: the lights, maps
    and shadow maps it is shaded with; samples: per pixel of the layers, as asked (``[render]
    skin_samples``; clamped to the driver's most); footprint: the shadow lookups average over the
    pixel's footprint on the skin (``[render] shadow_footprint``); next_P: (V, 3) float32 the mesh's
    vertices on the next frame, or None (the motion layer: the pass then also returns :data:`MOTION`);
    window: (x, y, w, h) GL pixels (y up) of the frame the layers are read from (they are 0 outside it:
    it holds :func:`screen_box`), default the whole frame. The holdout depth is always the whole frame's.
    """

    mesh: Mesh | None
    view: View
    depth: moderngl.Texture
    shading: ShadingInputs
    samples: int
    footprint: bool = True
    next_P: np.ndarray | None = None
    window: tuple[int, int, int, int] | None = None

    @property
    def box(self) -> tuple[int, int, int, int]:
        return self.window if self.window is not None else (0, 0, *self.view.resolution)

    @property
    def lights(self):
        return self.shading.lights


def corners(mesh: Mesh) -> np.ndarray:
    """(T x 3, 8) float32 per-corner position, normal, uv (unwelded: seams keep their UVs). The normal
    is the posed mesh's own geometric one (area-weighted), as the hair's in the control file: an
    animated OBJ's ``vn`` may be combed (thesis §4.2), and the skin is lit where it is now."""
    tri = mesh.triangles.reshape(-1)
    N = vertex_normals(mesh.P, mesh.triangles)
    return np.concatenate([mesh.P[tri], N[tri], mesh.uv.reshape(-1, 2)], axis=1).astype(np.float32)


def usable_samples(ctx, asked: int) -> int:
    """``asked`` samples, or the driver's most (a power of two, logged once) if it offers fewer."""
    most = int(ctx.info.get("GL_MAX_SAMPLES", 1) or 1)
    if asked <= most:
        return asked
    got = 1 << (most.bit_length() - 1)
    if (asked, most) not in _CLAMPED:
        _CLAMPED.add((asked, most))
        log.warning("[render] skin_samples = %d: the GL driver offers at most %d; using %d", asked, most, got)
    return got


# a coverage sample: 8-bit unorm (0 or 1); the box resolve of n of them is k/n to within 0.5/255, and
# round(n x) gives k back exactly (any n here, 32 at most): the float target's value, a quarter of its memory
COVER_BYTES = 1


def band_rows(W: int, H: int, samples: int, budget: int | None = None) -> int:
    """Rows of one band of the coverage pass: a :data:`COVER_BYTES` sample each, within ``budget``
    bytes (default ``MSAA_BUDGET``)."""
    per_row = W * samples * COVER_BYTES
    return max(1, min(H, (MSAA_BUDGET if budget is None else budget) // per_row))


SCREEN_PAD = 3   # pixels round the vertices' box: what a sample can see, the outline's neighbours, a margin


def screen_box(mesh: Mesh, view: View) -> tuple[int, int, int, int] | None:
    """(x, y, w, h) GL pixels (y up, within the frame): a box holding every pixel the mesh's triangles
    can cover — their vertices' projected box, :data:`SCREEN_PAD` pixels wider (a triangle lies in its
    corners' box; the pad keeps the outline's neighbour lookups inside it). None where a vertex is at or
    behind the eye's plane (its triangles can then reach any pixel); (0, 0, 0, 0) where the box misses
    the frame."""
    W, H = view.resolution
    used = np.unique(mesh.triangles)
    M = view.view_proj
    P = mesh.P[used].astype(np.float64)
    c = P @ M[:, :3].T + M[:, 3]
    w = c[:, 3]
    if not len(w) or not (w > 1e-9).all():
        return None
    x = (c[:, 0] / w * 0.5 + 0.5) * W
    y = (c[:, 1] / w * 0.5 + 0.5) * H
    if not (np.isfinite(x).all() and np.isfinite(y).all()):
        return None
    x0, y0 = max(0, int(np.floor(x.min())) - SCREEN_PAD), max(0, int(np.floor(y.min())) - SCREEN_PAD)
    x1, y1 = min(W, int(np.ceil(x.max())) + SCREEN_PAD), min(H, int(np.ceil(y.max())) + SCREEN_PAD)
    if x1 <= x0 or y1 <= y0:
        return 0, 0, 0, 0
    return x0, y0, x1 - x0, y1 - y0


def _read(fbo, attachment: int, box, into: np.ndarray) -> np.ndarray:
    """Attachment ``attachment`` of ``fbo`` within ``box`` (x, y, w, h GL pixels) read into ``into``
    ((h, w, 4) float32, C-contiguous), GL orientation."""
    fbo.read_into(into, viewport=box, components=4, attachment=attachment, dtype="f4")
    return into


def _vao(ctx, prog, vbo):
    """The corners' vertex array, skipping the attributes the linked program dropped."""
    fmt = " ".join(f"{n}f" if name in prog else f"{4 * n}x" for name, n in ATTRIBUTES)
    return ctx.vertex_array(prog, [(vbo, fmt, *[name for name, _ in ATTRIBUTES if name in prog])])



def render_skin(ctx, inputs: SkinInputs) -> dict:
    """Render the skin; fill ``inputs.depth`` (the holdout, the whole frame) and return its layers
    within ``inputs.box`` (h, w its size), GL orientation: ``skin`` (h, w, 4), ``skin_<light>``
    (h, w, 3), ``skin_shadow_<light>`` (h, w, 1); with ``inputs.next_P`` also :data:`MOTION` (h, w, 2),
    the pixels the skin seen moves by to the next frame (its outline's outer pixels: their covered
    neighbours' mean, as the shadow's)."""
    W, H = inputs.view.resolution
    box = inputs.box
    mesh = inputs.mesh
    if mesh is None or len(mesh.triangles) == 0:
        fbo = ctx.framebuffer(depth_attachment=inputs.depth)
        fbo.clear(depth=1.0)
        gl.release_framebuffer(ctx, fbo)
        return {}
    samples = usable_samples(ctx, inputs.samples)
    lights = inputs.lights
    group = max(1, min(GROUP, len(lights)))
    vbo = ctx.buffer(corners(mesh).tobytes())
    objects = [vbo]
    out = {"skin": np.zeros((box[3], box[2], 4), np.float32)}
    for light in lights:
        out[f"skin_{light.name}"] = np.zeros((box[3], box[2], 3), np.float32)
        out[f"skin_shadow_{light.name}"] = np.zeros((box[3], box[2], 1), np.float32)
    ctx.enable(moderngl.DEPTH_TEST)
    ctx.disable(moderngl.BLEND | moderngl.CULL_FACE)
    try:
        prog, vao = _program(ctx, inputs, vbo, group, objects)
        targets = [ctx.texture((W, H), 4, dtype="f4") for _ in range(1 + group)]
        fbo = ctx.framebuffer(color_attachments=targets, depth_attachment=inputs.depth)
        objects += [fbo, *targets]
        cover_vao = _cover_vao(ctx, inputs, vbo, objects)
        _draw(ctx, prog, vao, fbo, box, lights, group, out, cover_vao)
        if inputs.next_P is not None:
            out[MOTION] = render_motion(ctx, mesh, inputs.next_P, inputs.view, objects, box)
        if samples > 1:
            _outline(out, _coverage(ctx, inputs.view.resolution, cover_vao, samples, objects, box))
    finally:
        gl.park(ctx)
        for obj in reversed(objects):
            obj.release()
    return out


def render_motion(ctx, mesh: Mesh, next_P: np.ndarray, view: View, objects: list, box=None) -> np.ndarray:
    """(h, w, 2) float32 within ``box`` (x, y, w, h GL pixels; default the frame), GL orientation: the
    pixels the nearest skin at each pixel's centre moves by from ``mesh`` to ``next_P`` (its vertices
    on the next frame), 0 where no skin is; measured as the
    hair's motion is (``glsl/render_skin_motion.*.glsl``). Its own depth buffer: the nearest surface,
    as the skin pass shows. The GL objects go into ``objects``."""
    if next_P.shape != mesh.P.shape:
        raise ValueError(f"next_P is {next_P.shape}, the mesh's vertices {mesh.P.shape}")
    W, H = view.resolution
    tri = mesh.triangles.reshape(-1)
    vbo = ctx.buffer(np.concatenate([mesh.P[tri], next_P[tri]], axis=1).astype(np.float32).tobytes())
    prog = glsl.program(ctx, vertex="render_skin_motion.vert.glsl", fragment="render_skin_motion.frag.glsl")
    vao = ctx.vertex_array(prog, [(vbo, "3f 3f", "in_position", "in_next")])
    target = ctx.texture((W, H), 4, dtype="f4")
    depth = ctx.depth_renderbuffer((W, H))
    fbo = ctx.framebuffer(color_attachments=[target], depth_attachment=depth)
    objects += [vbo, prog, vao, target, depth, fbo]
    gl.set_uniform(prog, "hp_view_proj", view.view_proj)
    gl.set_uniform(prog, "hp_resolution", (float(W), float(H)))
    fbo.use()
    fbo.viewport = (0, 0, W, H)
    fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
    ctx.depth_func = "<"
    vao.render(moderngl.TRIANGLES)
    box = box if box is not None else (0, 0, W, H)
    return _read(fbo, 0, box, np.empty((box[3], box[2], 4), np.float32))[..., :2].copy()


def _program(ctx, inputs: SkinInputs, vbo, group: int, objects: list):
    """The skin program (its uniforms, lights, maps and shadow maps set) and its vertex array, both
    added to ``objects``."""
    defines = {"HP_SKIN_GROUP": group, **({} if inputs.footprint else {"HP_SHADOW_POINT": 1})}
    prog = glsl.program(ctx, vertex="render_skin.vert.glsl", fragment="render_skin.frag.glsl", defines=defines)
    objects.append(prog)
    vao = _vao(ctx, prog, vbo)
    objects.append(vao)
    gl.set_uniform(prog, "hp_view_proj", inputs.view.view_proj)
    gl.set_uniform(prog, "hp_eye", tuple(float(x) for x in inputs.view.eye))
    inputs.shading.bind(prog)
    return prog, vao


def _cover_vao(ctx, inputs: SkinInputs, vbo, objects: list):
    """The mesh with the coverage shader (for the depth-only pass and the coverage pass); it and its
    program added to ``objects``."""
    prog = glsl.program(ctx, vertex="render_skin.vert.glsl", fragment="render_skin_cover.frag.glsl")
    objects.append(prog)
    vao = _vao(ctx, prog, vbo)
    objects.append(vao)
    gl.set_uniform(prog, "hp_view_proj", inputs.view.view_proj)
    return vao


def _coverage(ctx, size, vao, samples: int, objects: list, box=None) -> np.ndarray:
    """(h, w) float32 the skin's coverage of each pixel of ``box`` (x, y, w, h GL pixels; default the
    frame of ``size``), GL orientation: ``samples`` samples a pixel, box-averaged, drawn in bands of
    rows within ``MSAA_BUDGET`` (``vao``: :func:`_cover_vao`). The targets are the frame's width; the
    clear, the draw, the resolve and the read are scissored to the box (the pixels outside it are never
    looked at)."""
    W, H = size
    bx, by, bw, bh = box if box is not None else (0, 0, W, H)
    rows = band_rows(W, bh, samples)
    ms = ctx.renderbuffer((W, rows), 1, samples=samples, dtype="f1")
    fbo = ctx.framebuffer(color_attachments=[ms])
    tex = ctx.texture((W, rows), 1, dtype="f1")
    resolved = ctx.framebuffer(color_attachments=[tex])
    objects += [fbo, resolved, ms, tex]
    ctx.disable(moderngl.DEPTH_TEST)
    cover = np.zeros((bh, bw), np.uint8)   # the resolve's 8-bit k/n
    try:
        for y0 in range(by, by + bh, rows):
            n = min(rows, by + bh - y0)
            part = (bx, 0, bw, n)   # the band's part of the box, in the band's rows
            fbo.use()
            fbo.viewport = (0, -y0, W, H)
            fbo.scissor = resolved.scissor = part
            fbo.clear(0.0, 0.0, 0.0, 0.0, viewport=part)
            vao.render(moderngl.TRIANGLES)
            ctx.copy_framebuffer(resolved, fbo)   # the blit is scissored too
            resolved.read_into(cover[y0 - by:y0 - by + n], viewport=part, components=1, dtype="f1")
    finally:
        fbo.scissor = resolved.scissor = None
        ctx.enable(moderngl.DEPTH_TEST)
    # k covered samples of n: k/n, as a float target's resolve holds it (n a power of two: exact)
    return (np.rint(cover * (samples / 255.0)) / samples).astype(np.float32)


def _outline(out: dict, cover: np.ndarray) -> None:
    """The one-sample layers in ``out`` antialiased where ``cover`` (the resolved coverage) says the
    outline is (see the module's docstring); only those pixels are touched."""
    skin = out["skin"]
    H, W = cover.shape
    centre = skin[..., 3] > 0
    inner = np.nonzero(centre & (cover < 1))
    outer = np.nonzero(~centre & (cover > 0))
    # the covered neighbours of each outer pixel: its 8-neighbours, or its 5 x 5 where none is covered
    ny, nx, w, count = _covered_neighbours(centre, outer, 1)
    far = np.nonzero(count[:, 0] == 0)[0]
    if len(far):
        fy, fx, fw, fc = _covered_neighbours(centre, (outer[0][far], outer[1][far]), 2)
        pad = fy.shape[1] - ny.shape[1]
        ny, nx, w = (np.pad(a, ((0, 0), (0, pad)), mode="edge") for a in (ny, nx, w))
        w[:, -pad:] = 0.0
        ny[far], nx[far], w[far], count[far] = fy, fx, fw, fc
    k_in, k_out = cover[inner][:, None], cover[outer][:, None]
    fill = k_out / np.maximum(count, 1.0)
    for name, layer in out.items():
        if name.startswith("skin_shadow_") or name == MOTION:   # not premultiplied
            mean = (layer[ny, nx] * w[..., None]).sum(axis=1) / np.maximum(count, 1.0)
            layer[outer] = mean
            continue
        c = layer.shape[-1]
        rgb = layer[..., :3]
        outer_rgb = (rgb[ny, nx] * w[..., None]).sum(axis=1) * fill   # neighbours' colours are unpremultiplied
        layer[inner[0], inner[1], :3] = rgb[inner] * k_in
        layer[outer[0], outer[1], :3] = outer_rgb
        if c == 4:
            layer[inner[0], inner[1], 3] = k_in[:, 0]
            layer[outer[0], outer[1], 3] = k_out[:, 0]


def _covered_neighbours(centre: np.ndarray, at, r: int):
    """For the pixels ``at`` (rows, columns): their (2r + 1)² neighbours' rows and columns, 1 where the
    neighbour's centre is covered (``centre``) else 0, and how many are, (n, 1)."""
    H, W = centre.shape
    dy, dx = np.mgrid[-r:r + 1, -r:r + 1]
    ny = np.clip(at[0][:, None] + dy.reshape(-1), 0, H - 1)
    nx = np.clip(at[1][:, None] + dx.reshape(-1), 0, W - 1)
    w = centre[ny, nx].astype(np.float32)
    return ny, nx, w, w.sum(axis=1, keepdims=True)


def _draw(ctx, prog, vao, fbo, box, lights, group: int, out: dict, depth_vao) -> None:
    """The one-sample pass of every light group into ``fbo`` (attachment 0 ``skin``, then a light
    each), read within ``box`` (x, y, w, h GL pixels) into the layers ``out``. The depth goes first,
    alone (``depth_vao``: the mesh with the coverage shader): then each pixel is shaded once, by the
    surface it shows, not by every surface the mesh stacks there."""
    W, H = fbo.size
    n = len(fbo.color_attachments)
    light_rgba = np.empty((box[3], box[2], 4), np.float32) if lights else None   # one block for each light's read
    fbo.use()
    fbo.viewport = (0, 0, W, H)
    fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
    fbo.color_mask = ((False,) * 4,) * n
    depth_vao.render(moderngl.TRIANGLES)
    fbo.color_mask = ((True,) * 4,) * n
    fbo.depth_mask = False
    ctx.depth_func = "<="
    try:
        for first in range(0, max(1, len(lights)), group):
            gl.set_uniform(prog, "hp_light_first", first)
            fbo.use()
            if first:
                fbo.clear(0.0, 0.0, 0.0, 0.0)   # the colours only: the depth is not written now
            vao.render(moderngl.TRIANGLES)
            if first == 0:
                _read(fbo, 0, box, out["skin"])   # straight into the layer: no bytes object, no copy
            for g, light in enumerate(lights[first:first + group]):
                a = _read(fbo, 1 + g, box, light_rgba)
                out[f"skin_{light.name}"][:] = a[..., :3]
                out[f"skin_shadow_{light.name}"][:] = a[..., 3:4]
    finally:
        fbo.depth_mask = True
        ctx.depth_func = "<"
