"""Small GL helpers shared by the render modules."""

from __future__ import annotations

import numpy as np


def set_uniform(prog, name: str, value):
    """Set ``name`` if the linked program kept it (drivers drop unused uniforms)."""
    if name not in prog:
        return
    u = prog[name]
    if isinstance(value, np.ndarray) and value.shape == (4, 4):
        u.write(np.ascontiguousarray(value.T, np.float32).tobytes())
    elif isinstance(value, np.ndarray):
        u.value = tuple(float(x) for x in value.reshape(-1))
    else:
        u.value = value


def set_shading(prog, scene, shading, maps, first_unit: int) -> int:
    """Lights, ``[shading]`` parameters and maps through :func:`hairpass.shading.set_uniforms`;
    returns the next free texture unit."""
    from ..shading import set_uniforms

    return set_uniforms(prog, shading, scene.lights, scene.camera, maps, skin=scene.skin, first_unit=first_unit)


_PARKING: dict[int, tuple] = {}


def default_framebuffer(ctx):
    """Bind a 1 x 1 framebuffer kept for the context, before releasing ours: moderngl rebinds the
    current framebuffer after creating one, and a released one there is GL_INVALID_OPERATION (and a
    surfaceless EGL context has no usable framebuffer 0 to go back to)."""
    hit = _PARKING.get(id(ctx))
    if hit is None or hit[0] is not ctx:
        hit = _PARKING[id(ctx)] = (ctx, ctx.framebuffer(color_attachments=[ctx.renderbuffer((1, 1))]))
    hit[1].use()
