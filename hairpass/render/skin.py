"""The skin pass: the posed mesh into the depth buffer that holds the hair out, and into the
``skin``, ``skin_<light>`` and ``skin_shadow_<light>`` layers (``glsl/render_skin.*.glsl``)."""

from __future__ import annotations

import moderngl
import numpy as np

from .. import glsl
from ..model import Mesh
from .gpu import default_framebuffer, set_shading, set_uniform

GROUP = 7   # lights per pass: attachment 0 is `skin`, 1..7 one light each (8 colour attachments)


def corners(mesh: Mesh) -> np.ndarray:
    """(T x 3, 8) float32 per-corner position, normal, uv (unwelded: seams keep their UVs)."""
    tri = mesh.triangles.reshape(-1)
    return np.concatenate([mesh.P[tri], mesh.N[tri], mesh.uv.reshape(-1, 2)], axis=1).astype(np.float32)


def render_skin(ctx, scene, mesh: Mesh | None, view, depth, shading, maps, shadows, first_unit: int) -> dict:
    """Render the skin; fill ``depth`` (the holdout) and return its layers, GL orientation:
    ``skin`` (H, W, 4), ``skin_<light>`` (H, W, 3), ``skin_shadow_<light>`` (H, W, 1)."""
    W, H = view.resolution
    if mesh is None or len(mesh.triangles) == 0:
        fbo = ctx.framebuffer(depth_attachment=depth)
        fbo.clear(depth=1.0)
        default_framebuffer(ctx)
        fbo.release()
        return {}
    lights = scene.lights
    group = max(1, min(GROUP, len(lights)))
    prog = glsl.program(ctx, vertex="render_skin.vert.glsl", fragment="render_skin.frag.glsl",
                        defines={"HP_SKIN_GROUP": group})
    vbo = ctx.buffer(corners(mesh).tobytes())
    vao = ctx.vertex_array(prog, [(vbo, "3f 3f 2f", *[n for n in ("in_position", "in_normal", "in_uv")
                                                        if n in prog])])
    targets = [ctx.texture((W, H), 4, dtype="f4") for _ in range(1 + group)]
    fbo = ctx.framebuffer(color_attachments=targets, depth_attachment=depth)
    set_uniform(prog, "hp_view_proj", view.view_proj)
    set_uniform(prog, "hp_eye", tuple(float(x) for x in view.eye))
    shadows.bind(prog, set_shading(prog, scene, shading, maps, first_unit))
    out = {}
    ctx.enable(moderngl.DEPTH_TEST)
    ctx.disable(moderngl.BLEND | moderngl.CULL_FACE)
    try:
        for first in range(0, max(1, len(lights)), group):
            set_uniform(prog, "hp_light_first", first)
            fbo.use()
            fbo.viewport = (0, 0, W, H)
            fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
            vao.render(moderngl.TRIANGLES)
            read = lambda t: np.frombuffer(t.read(), np.float32).reshape(H, W, 4)
            if first == 0:
                out["skin"] = read(targets[0]).copy()
            for g, light in enumerate(lights[first:first + group]):
                a = read(targets[1 + g])
                out[f"skin_{light.name}"] = a[..., :3].copy()
                out[f"skin_shadow_{light.name}"] = a[..., 3:4].copy()
    finally:
        default_framebuffer(ctx)
        for obj in (fbo, vao, vbo, prog, *targets):
            obj.release()
    return out
