"""Where the frame's hair and skin come from (scene ``[hair]`` and ``[skin]``)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..files import frame_path, has_pattern
from ..model import Hairs, Mesh


def _frame_file(pattern, frame):
    """``pattern`` for ``frame``; a plain name serves every frame (a still skin, one cache file)."""
    return frame_path(pattern, frame if has_pattern(pattern) else None)


def load_hairs(scene, frame=None) -> Hairs:
    """The hair of one frame, in this order: ``[hair] control`` interpolated (exactly gerrycurl's
    hairs), or ``rib`` read back, then each of ``curves``; ``[hair] opacity`` (root, tip) multiplies
    the hairs' own opacity."""
    hair = scene.hair
    parts = []
    if hair.get("control"):
        from .. import controlfile
        from ..interpolate import InterpolateOptions, interpolate

        ch = controlfile.read(_frame_file(hair["control"], frame))
        parts.append(interpolate(ch, InterpolateOptions(seed=int(hair.get("seed") or 0),
                                                        params=bool(hair.get("params")))))
    if hair.get("rib"):
        from .. import rib

        parts.append(rib.read_curves(_frame_file(hair["rib"], frame)))
    for path in hair.get("curves") or []:
        from .. import curves

        parts.append(curves.load(_frame_file(path, frame)))
    return scale_opacity(Hairs.concat(parts), hair)


def opacity_scale(hair: dict) -> np.ndarray:
    """``[hair] opacity`` as (root, tip) factors (a number is both)."""
    scale = np.asarray(hair.get("opacity", [1.0, 1.0]), np.float32).reshape(-1)
    return np.repeat(scale, 2) if scale.size == 1 else scale


def scale_opacity(hairs: Hairs, hair: dict) -> Hairs:
    """``hairs`` with their opacity multiplied by ``[hair] opacity`` (clipped to [0, 1])."""
    scale = opacity_scale(hair)
    if np.all(scale == 1.0):
        return hairs
    return replace(hairs, opacity=np.clip(hairs.opacity * scale[None, :], 0.0, 1.0).astype(np.float32))


def load_skin(scene, frame=None) -> Mesh | None:
    """The posed skin of ``frame`` (``[skin] obj``), or None when the scene has no ``[skin]``."""
    if scene.skin is None:
        return None
    from .. import obj

    return obj.read(_frame_file(scene.skin["obj"], frame))
