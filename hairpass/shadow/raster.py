"""Drawing hair and skin from a light: the geometry on the GPU and the passes every mode shares.

Hair is drawn as ribbons facing the light (``glsl/shadow_ribbon.vert.glsl``, instanced, one strip of
``SEGMENTS`` quads per hair), the skin as its triangles (``glsl/shadow_skin.vert.glsl``). The passes
here make nearest-depth maps (skin, hair); the deep and opacity passes live in ``deep.py`` and
``opacity.py``.
"""

from __future__ import annotations

import moderngl
import numpy as np

from .. import gl, glsl
from ..model import Hairs, Mesh
from .lightspace import LightFrame

SEGMENTS = 8            # quads per hair (a 4-CV Bezier of fur length bends little)
DILATE = 0.375          # texels x (|n.x| + |n.y|): reaches every texel with a sample inside the ribbon
MIN_WIDTH = 0.5         # texels: two sample spacings; thinner hair is widened, its opacity scaled down
FAR = 1e30              # "no surface" in depth maps


def program(ctx, key: str, **kwargs):
    """A shadow program, compiled once per context (kept in :func:`hairpass.gl.objects`)."""
    kept = gl.objects(ctx).setdefault("shadow-programs", {})
    if key not in kept:
        kept[key] = kwargs.pop("compute")(ctx) if "compute" in kwargs else glsl.program(ctx, **kwargs)
    return kept[key]


def ribbon_program(ctx, fragment: str, defines: dict | None = None):
    d = {"HP_SM_SEGMENTS": SEGMENTS, "HP_SM_RIBBON": 1, **(defines or {})}
    key = "ribbon:" + fragment + ":" + ",".join(f"{a}={b}" for a, b in sorted(d.items()))
    return program(ctx, key, vertex="shadow_ribbon.vert.glsl", fragment=fragment, defines=d)


def compute_program(ctx, name: str, defines: dict | None = None):
    key = "comp:" + name + ":" + ",".join(f"{a}={b}" for a, b in sorted((defines or {}).items()))
    return program(ctx, key, compute=lambda c: glsl.compute(c, name, defines))


def set_frame(prog, frame: LightFrame):
    """The uniforms of ``glsl/shadow_frame.glsl``."""
    gl.set_uniform(prog, "hp_sm_M", tuple(frame.M.T.reshape(-1)))
    gl.set_uniform(prog, "hp_sm_res", float(frame.resolution))
    gl.set_uniform(prog, "hp_sm_zmin", float(frame.zmin))
    gl.set_uniform(prog, "hp_sm_zmax", float(frame.zmax))
    gl.set_uniform(prog, "hp_sm_texel", (float(frame.texel0), float(frame.texel1)))


class Geometry:
    """One frame's hair and skin in GPU buffers, shared by every light's passes; ``release()`` frees them.

    hairs: the :class:`Hairs` (H curves); skin: a :class:`Mesh` or None.
    """

    def __init__(self, ctx, hairs: Hairs | None, skin: Mesh | None):
        self.ctx = ctx
        self.n_hairs = 0 if hairs is None else len(hairs)
        self.hair_buffer = None
        self.hair_inst = np.zeros((0, 16), np.float32)   # the instance rows, kept for host-side culling
        if self.n_hairs:
            inst = np.concatenate([hairs.P.reshape(-1, 12), hairs.width, hairs.opacity], axis=1)
            self.hair_inst = np.ascontiguousarray(inst, np.float32)
            self.hair_buffer = ctx.buffer(self.hair_inst)   # the array itself: no bytes copy
        self.skin_vbo = self.skin_ibo = None
        self.n_triangles = 0
        if skin is not None and len(skin.triangles):
            self.skin_vbo = ctx.buffer(np.ascontiguousarray(skin.P, np.float32).tobytes())
            self.skin_ibo = ctx.buffer(np.ascontiguousarray(skin.triangles, np.int32).tobytes())
            self.n_triangles = len(skin.triangles)
        self._vaos: dict = {}

    @property
    def has_skin(self) -> bool:
        return self.n_triangles > 0

    def draw_hair(self, prog, subset=None):
        """Draw every hair, or ``subset`` = (buffer of instance rows, count): some of them (the deep
        pass's hairs left after culling, :mod:`hairpass.shadow.cull`)."""
        buffer, count = (self.hair_buffer, self.n_hairs) if subset is None else subset
        if not count:
            return
        vao = self._vaos.get(("hair", id(prog))) if subset is None else None
        if vao is None:
            # attributes a program does not use (optimised out) become padding of the same size
            fmt, names = [], []
            for name, n in (("in_p0", 3), ("in_p1", 3), ("in_p2", 3), ("in_p3", 3), ("in_width", 2),
                            ("in_opacity", 2)):
                if name in prog:
                    fmt.append(f"{n}f")
                    names.append(name)
                else:
                    fmt.append(f"{4 * n}x")
            vao = self.ctx.vertex_array(prog, [(buffer, " ".join(fmt) + "/i", *names)])
            if subset is None:
                self._vaos[("hair", id(prog))] = vao
        vao.render(moderngl.TRIANGLE_STRIP, vertices=2 * (SEGMENTS + 1), instances=count)
        if subset is not None:   # a subset's buffer is the caller's: its VAO is not kept
            vao.release()

    def draw_skin(self, prog):
        if not self.has_skin:
            return
        vao = self._vaos.get(("skin", id(prog)))
        if vao is None:
            vao = self.ctx.vertex_array(prog, [(self.skin_vbo, "3f", "in_position")],
                                        index_buffer=self.skin_ibo, index_element_size=4)
            self._vaos[("skin", id(prog))] = vao
        vao.render(moderngl.TRIANGLES)

    def release(self):
        for v in self._vaos.values():
            v.release()
        self._vaos.clear()
        for b in (self.hair_buffer, self.skin_vbo, self.skin_ibo):
            if b is not None:
                b.release()
        self.hair_buffer = self.skin_vbo = self.skin_ibo = None


def nearest_depth(ctx, geom: Geometry, frame: LightFrame, what: str, coverage: bool = False):
    """A (res, res) R32F texture of the nearest depth of ``what`` ('skin' or 'hair'), FAR where none.

    ``coverage``: hair drawn dilated and kept only where a sample is inside it (as the deep pass
    sees it); else plain rasterisation, the z-depth method's. The caller releases the texture.
    """
    res = frame.resolution
    tex = ctx.texture((res, res), 1, dtype="f4")
    tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
    depth = ctx.depth_renderbuffer((res, res))
    fbo = ctx.framebuffer(color_attachments=[tex], depth_attachment=depth)
    fbo.use()
    fbo.clear(FAR, 0.0, 0.0, 0.0, depth=1.0)
    ctx.enable(moderngl.DEPTH_TEST)
    ctx.disable(moderngl.BLEND | moderngl.CULL_FACE)
    ctx.depth_func = "<"
    if what == "skin":
        prog = program(ctx, "skin-depth", vertex="shadow_skin.vert.glsl", fragment="shadow_depth.frag.glsl")
        set_frame(prog, frame)
        geom.draw_skin(prog)
    else:
        defines = {"HP_SM_COVERAGE": 1} if coverage else {}
        prog = ribbon_program(ctx, "shadow_depth.frag.glsl", defines)
        set_frame(prog, frame)
        gl.set_uniform(prog, "hp_sm_dilate", DILATE if coverage else 0.0)
        gl.set_uniform(prog, "hp_sm_min_width", MIN_WIDTH if coverage else 0.0)
        geom.draw_hair(prog)
    ctx.disable(moderngl.DEPTH_TEST)
    gl.release_framebuffer(ctx, fbo)
    depth.release()
    return tex


def read_r32f(tex) -> np.ndarray:
    """(res, res) float32, row 0 = texel row 0 (the light's bottom)."""
    w, h = tex.size
    return np.frombuffer(tex.read(), np.float32).reshape(h, w).copy()
