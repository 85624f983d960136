"""The built maps of a frame: one :class:`LightMap` per light, and :class:`ShadowMaps`, which binds them
for ``glsl/shadow_lookup.glsl``.

Binding uses two texture units whatever the number of lights: every light's per-texel data in one
RG32UI atlas (``hp_shadow_index``: light l's res x res texels from row ``row0``) and every node or
layer in one RGBA32UI pool (``hp_shadow_pool``, 4 nodes a texel, rows of ``POOL_WIDTH`` nodes); the rest
are uniform arrays.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import moderngl
import numpy as np

from .. import gl
from ..errors import RenderError
from .lightspace import LightFrame

MODES = {"none": 0, "deep": 1, "depth": 2, "opacity": 3}
POOL_WIDTH = 16384


@dataclass
class LightMap:
    """One light's shadow map, in host memory.

    name, mode: the light's name and shadow mode ('deep', 'depth', 'opacity' or 'none');
    frame: the map's :class:`LightFrame`; bias, skin_bias: lookup bias in texels for hair and skin;
    filter: lookup tent radius in texels; eps: deep compression tolerance;
    index: (res, res, 2) uint32 per texel (see deep.py, depthmap.py, opacity.py) or None for 'none';
    pool: (N,) uint32 nodes (deep) or layers (opacity); layers: (4,) float32 opacity layer ends;
    stats: figures of the build (seconds, fragments, nodes, bytes).
    """

    name: str
    mode: str
    frame: LightFrame | None
    bias: float = 1.5
    skin_bias: float = 3.0
    filter: float = 1.0
    eps: float = 0.01
    index: np.ndarray | None = None
    pool: np.ndarray = field(default_factory=lambda: np.zeros(0, np.uint32))
    layers: np.ndarray = field(default_factory=lambda: np.zeros(4, np.float32))
    stats: dict = field(default_factory=dict)

    @property
    def nbytes(self) -> int:
        """Bytes the map holds (index + pool), host or GPU alike."""
        return (0 if self.index is None else self.index.nbytes) + self.pool.nbytes

    @property
    def nodes_per_texel(self) -> float:
        """Deep: mean nodes per texel (over all texels); 0 for the other modes."""
        if self.mode != "deep" or self.index is None:
            return 0.0
        return float(self.index[..., 1].mean())

    def nodes(self, x: int, y: int) -> np.ndarray:
        """Deep: texel (x, y)'s nodes (uint32), nearest first."""
        off, cnt = (int(v) for v in self.index[y, x])
        return self.pool[off:off + cnt]


class ShadowMaps:
    """The shadow maps of one frame, for every light of the scene in order.

    ``bind(program, first_unit) -> next_unit`` sets what ``glsl/shadow_lookup.glsl`` declares;
    ``visibility(light, P, is_hair)`` is the same lookup on the CPU; ``save(path)`` / ``load(path)``
    keep them in a deep EXR (see storage.py); ``release()`` frees the GL textures.
    """

    def __init__(self, lights: list[LightMap], ctx=None):
        self.lights = list(lights)
        self.ctx = ctx
        self._index_tex = None
        self._pool_tex = None
        self._uniforms = None

    @property
    def n_lights(self) -> int:
        return len(self.lights)

    def light(self, light) -> LightMap:
        if isinstance(light, str):
            for m in self.lights:
                if m.name == light:
                    return m
            raise KeyError(f"no light named '{light}' (lights: {', '.join(m.name for m in self.lights)})")
        return self.lights[light]

    def index_of(self, light) -> int:
        return self.lights.index(self.light(light))

    # --- GPU ---------------------------------------------------------------------------------------

    def upload(self, ctx=None):
        """Make the two textures (once; bind() calls it)."""
        if self._index_tex is not None:
            return
        ctx = ctx or self.ctx
        if ctx is None:
            raise RenderError("ShadowMaps has no GL context to upload to (loaded without one?)")
        self.ctx = ctx
        max_size = gl.max_texture_size(ctx)
        width = max([m.frame.resolution for m in self.lights if m.index is not None] + [1])
        rows, row0 = 0, []
        for m in self.lights:
            row0.append(rows)
            rows += m.frame.resolution if m.index is not None else 0
        rows = max(rows, 1)
        if rows > max_size or width > max_size:
            raise RenderError(f"shadow maps need a {width} x {rows} atlas, over GL_MAX_TEXTURE_SIZE {max_size}; "
                              "lower shadow_resolution or use fewer shadowed lights")
        atlas = np.zeros((rows, width, 2), np.uint32)
        pools, base, bases = [], 0, []
        for m, r0 in zip(self.lights, row0):
            bases.append(base)
            if m.index is None:
                continue
            res = m.frame.resolution
            block = m.index.copy()
            if m.mode == "deep":
                if base + len(m.pool) >= 1 << 32:
                    raise RenderError("shadow maps: more than 2^32 nodes in one frame; lower shadow_resolution")
                block[..., 0] += np.uint32(base)
            atlas[r0:r0 + res, :res] = block
            if len(m.pool):
                pad = -len(m.pool) % 4   # each light's pool starts on a texel: 4 nodes (or layers) a texel
                pools += [m.pool, np.zeros(pad, np.uint32)]
                base += len(m.pool) + pad
        # RGBA32UI, 4 nodes a texel: a lookup reads a texel's nodes 4 at a time; the width a power of
        # two, so a node's place is shifts and masks, not divisions
        pw = min(POOL_WIDTH // 4, 1 << (max_size.bit_length() - 1))
        prow = max((base // 4 + pw - 1) // pw, 1)
        if prow > max_size:
            raise RenderError(f"shadow maps: {base} nodes need {prow} texture rows, over {max_size}; "
                              "raise shadow_error or lower shadow_resolution")
        pool = np.zeros(4 * pw * prow, np.uint32)
        if pools:
            pool[:base] = np.concatenate(pools)
        self._index_tex = ctx.texture((width, rows), 2, np.ascontiguousarray(atlas), dtype="u4")
        self._pool_tex = ctx.texture((pw, prow), 4, np.ascontiguousarray(pool), dtype="u4")
        for t in (self._index_tex, self._pool_tex):
            t.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self._uniforms = (row0, bases)

    def bind(self, program, first_unit: int = 0) -> int:
        """Bind the maps for ``glsl/shadow_lookup.glsl`` on units first_unit, first_unit + 1."""
        self.upload()
        self._index_tex.use(first_unit)
        self._pool_tex.use(first_unit + 1)
        row0, bases = self._uniforms
        gl.set_uniform(program, "hp_shadow_index", first_unit)
        gl.set_uniform(program, "hp_shadow_pool", first_unit + 1)
        gl.set_uniform(program, "hp_shadow_pool_bits", self._pool_tex.size[0].bit_length() - 1)
        gl.set_uniform(program, "hp_shadow_count", len(self.lights))
        eye = np.eye(4)
        gl.set_uniform_array(program, "hp_shadow_M", [(m.frame.M if m.frame is not None else eye).T
                                                      for m in self.lights] or [eye], np.float32)
        gl.set_uniform_array(program, "hp_shadow_i", [(MODES[m.mode] if m.index is not None else 0,
                                                      m.frame.resolution if m.frame else 1, r, b)
                                                     for m, r, b in zip(self.lights, row0, bases)]
                             or [(0, 1, 0, 0)], np.int32)
        gl.set_uniform_array(program, "hp_shadow_z", [(m.frame.zmin, 1.0 / (m.frame.zmax - m.frame.zmin),
                                                      m.frame.texel0, m.frame.texel1) if m.frame else (0, 1, 0, 0)
                                                     for m in self.lights] or [(0, 1, 0, 0)], np.float32)
        gl.set_uniform_array(program, "hp_shadow_f", [(m.bias, m.skin_bias, m.filter, 0.0) for m in self.lights]
                             or [(0, 0, 0, 0)], np.float32)
        gl.set_uniform_array(program, "hp_shadow_layers", [tuple(m.layers) for m in self.lights]
                             or [(0, 0, 0, 0)], np.float32)
        return first_unit + 2

    def shadowed(self) -> int:
        """A bit per light that has a shadow map (the resolve compiles the others' lookup out)."""
        return sum(1 << i for i, m in enumerate(self.lights) if m.index is not None and m.mode != "none")

    def release(self):
        for t in (self._index_tex, self._pool_tex):
            if t is not None:
                t.release()
        self._index_tex = self._pool_tex = None

    # --- CPU ---------------------------------------------------------------------------------------

    def visibility(self, light, P, is_hair: bool = True, size=None) -> np.ndarray:
        """(N,) float64: hp_visibility_size on the CPU, at world points P (N, 3) (see
        :func:`hairpass.shadow.lookup.visibility`)."""
        from .lookup import visibility   # lookup.py imports this module (LightMap)

        return visibility(self.light(light), P, is_hair, size)

    def save(self, path, key: str = "", samples: bool = False):
        """Write the maps to an EXR (see storage.py); ``samples``: deep maps as deep samples of V(z)."""
        from .storage import save   # storage.py imports this module (it makes ShadowMaps)

        save(path, self, key, samples)

    @staticmethod
    def load(path, ctx=None, key: str | None = None) -> "ShadowMaps":
        from .storage import load   # storage.py imports this module (it makes ShadowMaps)

        return load(path, ctx, key)
