"""The groom (thesis chapter 4): control hairs on an animated skin.

``groom(rest, params, pose) -> ControlHairs``; ``load_params(path_or_dict) -> GroomParams``;
``grow(...)`` the per-hair growing function (params -> 4 CVs in the root's local frame), vectorised,
for gerrycurl's parameter-space mode. Parameters: ``hairpass.groom.params.PARAMS``.
"""

from .core import groom, guard_hairs, local_frames, rest_areas
from .deform import grow
from .params import GUARD_PARAMS, PARAMS, GroomParams, load_params

__all__ = ["groom", "guard_hairs", "grow", "load_params", "local_frames", "rest_areas", "GroomParams",
           "PARAMS", "GUARD_PARAMS"]
