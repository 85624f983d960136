"""Where the frame's hair and skin come from (the scene's ``[hair]`` groups and ``[skin]``)."""

from __future__ import annotations

import logging
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from .. import curves, obj, readahead, rib
from ..files import frame_file, has_pattern
from ..interpolate import InterpolateOptions, expected_count, interpolate
from ..model import Hairs, Mesh
from ..errors import InputError
from ..scene import Hair

log = logging.getLogger("hairpass.render")


def load_hairs(scene, frame=None) -> Hairs:
    """The hair of one frame of ``scene``: every group's (:func:`load_groups`), one after the other."""
    return Hairs.concat(load_groups(scene, frame))


def load_groups(scene, frame=None) -> list[Hairs]:
    """The hair of one frame of ``scene``, one :class:`Hairs` per group in the scene's order."""
    return [load_hair(g, frame, scene.camera) for g in scene.hair_groups]


def options(hair: Hair, camera=None, **extra) -> InterpolateOptions:
    """gerrycurl's options for a group: its seed and mode keys; ``camera`` sees its level of detail."""
    o = hair.interpolation()
    if o["lod_hairs_per_pixel"] is not None:
        o["lod_camera"] = camera
    return InterpolateOptions(**o, **extra)


def load_hair(hair: Hair, frame=None, camera=None) -> Hairs:
    """The hair of one ``[hair]`` group for one frame, in this order: ``control`` interpolated (exactly
    gerrycurl's hairs, with the group's mode keys; ``camera``, the scene's, picks the level of detail
    by ``lod_hairs_per_pixel``), or ``rib`` read back, then each of ``curves``; ``opacity`` (root, tip)
    multiplies the hairs' own opacity."""
    parts = []
    if hair.control:
        path = frame_file(hair.control, frame)
        ch = readahead.read_control(path)   # the read-ahead's, where it read this file
        _note_rest_normals(ch, path)
        if hair.lod_hairs_per_pixel is not None and camera is None:
            raise InputError(f"{hair._where()} lod_hairs_per_pixel needs the scene's camera to see the hair")
        parts.append(interpolate(ch, options(hair, camera, backend=backend_for(ch, hair))))
    if hair.rib:
        parts.append(rib.read_curves(frame_file(hair.rib, frame)))
    for path in hair.curves:
        parts.append(curves.load(frame_file(path, frame)))
    return scale_opacity(Hairs.concat(parts), hair)


# hairs: below this, a process that has not imported Dr.Jit interpolates with the numpy reference, on
# every core (hairpass.parallel), which takes less time than importing Dr.Jit and running it does (2
# cores, cold processes, the control file's read included: 300k hairs 0.33-0.36 s against 0.46-0.47 s;
# 1 M 0.57 s both; 3 M 1.08 s against 1.28 s; on one core the reference's 3 M was 2.0 s against 0.94 s);
# the two give the same bits in control-point mode (tests/test_interpolate.py)
JIT_FROM = 4_000_000


def backend_for(ch, hair: Hair) -> str:
    """gerrycurl's backend for one group's frame: "numpy" for a small groom in a process without Dr.Jit
    yet (control-point mode only: parameter space grows in float32 on Dr.Jit, not bit for bit), else
    "jit"."""
    if hair.params or "drjit" in sys.modules or expected_count(ch) >= JIT_FROM:
        return "jit"
    return "numpy"


_NOTED: set = set()


def _note_rest_normals(ch, path) -> None:
    """A control file groomed before the normals followed the pose (no ``normals="posed"``) still
    renders, lit with the normals it holds, the rest pose's: said once per file, with the fix."""
    if ch.meta.get("normals") != "posed" and str(path) not in _NOTED:
        _NOTED.add(str(path))
        log.warning("%s: groomed before control files carried the posed surface normal; its hair is lit "
                    "with the rest pose's normals. Groom it again (hairpass groom --frame) to light each "
                    "frame with its own pose", path)


def scale_opacity(hairs: Hairs, hair: Hair) -> Hairs:
    """``hairs`` with their opacity multiplied by ``[hair] opacity`` (clipped to [0, 1])."""
    scale = np.asarray(hair.opacity, np.float32)
    if np.all(scale == 1.0):
        return hairs
    return replace(hairs, opacity=np.clip(hairs.opacity * scale[None, :], 0.0, 1.0).astype(np.float32))


def load_skin(scene, frame=None) -> Mesh | None:
    """The posed skin of ``frame`` (``[skin] obj``), or None when the scene has no ``[skin]``. A pose
    whose vertices or faces differ from the rest pose's (``[skin] rest``, a plain file) is refused, as
    the groom refuses it: a truncated or re-exported frame must not render with part of its faces."""
    if scene.skin is None:
        return None
    path = frame_file(scene.skin.obj, frame)
    pose = obj.read(path)
    rest = scene.skin.rest
    if rest and not has_pattern(rest) and Path(rest).resolve() != Path(path).resolve():
        obj.check_pose(_rest_mesh(rest), pose)
    return pose


_rests: dict = {}


def _rest_mesh(path) -> Mesh:
    """The rest pose, read once per (file, size, mtime) in a process (every frame of a shot checks against it)."""
    st = Path(path).stat() if Path(path).is_file() else None
    k = (str(Path(path).resolve()), st and st.st_size, st and st.st_mtime_ns)
    if k not in _rests:
        _rests.clear()
        _rests[k] = obj.read(path)
    return _rests[k]
