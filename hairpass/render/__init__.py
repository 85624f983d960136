"""The pass renderer (thesis ch. 6): hair as camera-facing ribbons, Kajiya-Kay, skin holdout, float EXR.

Data flow (each a module of its own)::

    load_hairs / load_skin (sources)  ->  skin pass (skin)  ->  ribbons (GPU tessellation)
        ->  per-pixel fragment lists, tiled (oit)  ->  sorted resolve into passes (passes)  ->  EXR

:func:`render_frame` runs them in three steps (``frame.py``): plan (on the host), allocate (the GL
objects), draw. The shading's uniforms and textures are ``uniforms.py``. Importing this package does no
GL work.
"""

from __future__ import annotations

from ..scene import RenderSettings
from .frame import render_frame, write_frame
from .sources import load_groups, load_hair, load_hairs, load_skin

__all__ = ["render_frame", "write_frame", "load_groups", "load_hairs", "load_hair", "load_skin", "RenderSettings"]
