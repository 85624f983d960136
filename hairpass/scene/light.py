"""The ``[[light]]`` tables: one light each, with its shadow map's keys (read by :mod:`hairpass.shadow`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import limits
from ..errors import InputError
from ..param import COORD_MAX, Parameters, param, short_repr
from .camera import frozen_array

SHADOW_MODES = ("deep", "depth", "opacity", "none")
MAX_LIGHTS = 16     # the shaders' HP_MAX_LIGHTS (glsl/lights.glsl): a scene has at most this many lights
MAX_NAME = 64       # a light's name is in its passes' channel names (EXR's are at most 255 bytes)


@dataclass(frozen=True)
class Light(Parameters):
    """One ``[[light]]`` table.

    direction: (3,) float64 unit vector, the direction the light travels (made unit here); position,
    colour: (3,) float64, read-only. The ``shadow*`` keys are the light's shadow map
    (docs/shadows.md); the compositor's Relight re-shades with a Light too.
    """

    name: str = param("str", None, "names the per-light passes: letters, digits and _ only "
                                   "(default: light1, light2, … in the file's order)")
    type: str = param("str", "distant", "a distant light or a spot", choices=("distant", "spot"))
    direction: np.ndarray = param("vec3", (-0.4, -1.0, -0.3), "the direction the light travels")
    position: np.ndarray = param("vec3", (0.0, 5.0, 0.0), "spot: where the light is", lo=-COORD_MAX, hi=COORD_MAX)
    cone_angle: float = param("float", 30.0, "spot: full cone angle, degrees", lo=0.0, hi=180.0,
                              lo_open=True)
    penumbra: float = param("float", 5.0, "spot: soft edge width, degrees (inside the cone)", lo=0.0)
    intensity: float = param("float", 1.0, "scale of the light", lo=0.0)
    colour: np.ndarray = param("colour", (1.0, 1.0, 1.0), "linear RGB", lo=0.0)
    shadow: str = param("str", "deep", "`deep`, `depth` (PCF z-depth), `opacity` (deep opacity map) or `none`",
                        choices=SHADOW_MODES)
    shadow_resolution: int = param("int", 1024, "shadow map texels per side (its square at most the texels "
                                                "limit, `--max-texels`)", lo=8, hi=16384)
    shadow_error: float = param("float", 0.01, "deep: compression tolerance ε of V(z); 0 = lossless",
                                lo=0.0, hi=0.5, hi_open=True)
    shadow_bias: float = param("float", 1.5, "lookup depth bias toward the light, in texels (skin: twice)",
                               lo=0.0)
    shadow_filter: float = param("float", 1.0, "lookup tent radius in texels (1 = bilinear, 0 = nearest texel)",
                                 lo=0.0, hi=32.0)
    shadow_layer_depth: float = param("float", 0.0, "opacity map: depth D of its 4 layers "
                                                    "(0 = the longest hair's chord)", lo=0.0)

    def _where(self) -> str:
        return f"[[light]] {self.name}:" if isinstance(self.name, str) else "[[light]]"

    def validate(self):
        if self.name is None or not self.name.replace("_", "").isalnum() or not self.name.isascii() \
                or len(self.name) > MAX_NAME:
            raise InputError(f"[[light]] name = {short_repr(self.name)}: use letters, digits and _ only, at most "
                             f"{MAX_NAME} (it names passes)", key=("name",))
        if not np.linalg.norm(self.direction) > 0:
            raise InputError(f"{self._where()} direction is zero: give the direction the light travels, "
                             "e.g. [0, -1, 0]", key=("direction",))
        if self.shadow != "none":
            r = self.shadow_resolution
            limits.check("texels", r * r, f"{self._where()} shadow_resolution = {r} is",
                         key=("shadow_resolution",))

    def finish(self):
        d = np.array(self.direction, np.float64)
        object.__setattr__(self, "direction", frozen_array(d / np.linalg.norm(d)))
        object.__setattr__(self, "position", frozen_array(self.position))
        object.__setattr__(self, "colour", frozen_array(self.colour))

    def cones(self) -> tuple[float, float]:
        """A spot's (cos of the outer half-angle, cos of the inner half-angle): the cone's soft edge."""
        outer = np.radians(self.cone_angle) / 2
        inner = max(outer - np.radians(self.penumbra), 0.0)
        return float(np.cos(outer)), float(np.cos(inner))
