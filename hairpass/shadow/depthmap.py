"""The z-depth method (Reeves, Salesin & Cook 1987; thesis §6.3): the nearest occluder's depth per
texel, hair drawn as opaque ribbons of their true width (no sub-texel coverage: that is the method's
weakness with hair, which the comparison in ``bench/bench_shadow.py`` shows). Percentage-closer
filtering happens at lookup (``glsl/shadow_lookup.glsl``).

Storage: ``index`` (res, res, 2) uint32: [..., 0] the float32 bits of the nearest depth (hair or skin,
+inf where none), [..., 1] unused (0).
"""

from __future__ import annotations

import numpy as np

from . import raster


def build(ctx, geom: raster.Geometry, frame, skin_tex=None) -> np.ndarray:
    tex = raster.nearest_depth(ctx, geom, frame, "hair", coverage=False)
    d = raster.read_r32f(tex)
    tex.release()
    if skin_tex is not None:
        d = np.minimum(d, raster.read_r32f(skin_tex))
    d = np.where(d >= raster.FAR, np.float32(np.inf), d).astype(np.float32)
    index = np.zeros(d.shape + (2,), np.uint32)
    index[..., 0] = d.view(np.uint32)
    return index
