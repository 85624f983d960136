"""The pass renderer (thesis ch. 6): hair as camera-facing ribbons, Kajiya-Kay, skin holdout, float EXR.

Data flow (each a module of its own)::

    load_hairs / load_skin (sources)  ->  skin pass (skin)  ->  ribbons (GPU tessellation)
        ->  per-pixel fragment lists, tiled (oit)  ->  sorted resolve into passes (passes)  ->  EXR

Importing this package does no GL work: it only declares the ``[render]`` scene section.
"""

from __future__ import annotations

from ..scene import register_section
from .settings import SCHEMA as _SCHEMA, RenderSettings, check_section as _check

register_section("render", _SCHEMA, _check)


def render_frame(scene, frame=None, ctx=None, **kw):
    """Render one frame of ``scene`` into an :class:`hairpass.exr.Image` (layers per DESIGN's pass table)."""
    from .frame import render_frame as _render

    return _render(scene, frame, ctx, **kw)


def write_frame(scene, frame, path, ctx=None, **kw):
    """Render ``frame`` and write it, atomically, as one lossless multi-layer EXR at ``path``."""
    from .frame import write_frame as _write

    return _write(scene, frame, path, ctx, **kw)


def load_hairs(scene, frame=None):
    """The frame's hair: ``[hair] control`` (interpolated), ``rib`` and ``curves``, opacity applied."""
    from .sources import load_hairs as _load

    return _load(scene, frame)


def load_skin(scene, frame=None):
    """The frame's posed skin :class:`~hairpass.model.Mesh`, or None without ``[skin]``."""
    from .sources import load_skin as _load

    return _load(scene, frame)


__all__ = ["render_frame", "write_frame", "load_hairs", "load_skin", "RenderSettings"]
