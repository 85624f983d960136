"""The shading on the GPU: the uniforms of ``glsl/lights.glsl``, ``hair_shading.glsl`` and
``skin_shading.glsl`` and the textures of the shading maps (thesis §6.5) and the skin's texture.

The maths those files run has its numpy twins in :mod:`hairpass.shading`; the parameters are the scene's
``[shading]`` (:class:`hairpass.scene.Shading`), its lights and its ``[skin]``. :class:`ShadingInputs`
is what a program is shaded with, as one frozen value: the renderer's passes bind it each to their own
program.
"""

from __future__ import annotations

from dataclasses import dataclass

import moderngl
import numpy as np

from .. import gl, image
from ..errors import RenderError
from ..scene import Camera, Light, Shading, Skin
from ..scene.shading import MAPS
from ..shadow import ShadowMaps

MAX_LIGHTS = 16  # HP_MAX_LIGHTS in lights.glsl
_MAP_FLAG = {"colour_map": 1, "ks_map": 2, "shift_map": 4, "diffuse_map": 8}
_SAMPLER = {"colour_map": "hp_colour_map", "ks_map": "hp_ks_map", "shift_map": "hp_shift_map",
            "diffuse_map": "hp_diffuse_map", "skin": "hp_skin_texture"}
F = np.float32


def load_maps(shading: Shading | None = None, skin: Skin | None = None) -> dict[str, np.ndarray]:
    """The pictures of the shading's maps and of the skin's texture: name → (H, W, 4) float32, row 0 at
    v = 0 (:func:`hairpass.image.read`; the colour map and the skin's texture are sRGB-decoded)."""
    sh = shading or Shading()
    out = {}
    for name in MAPS:
        p = getattr(sh, name)
        if p:
            out[name] = image.read(p, srgb=(name == "colour_map"), what="image (a [shading] map)")
    if skin is not None and skin.texture:
        out["skin"] = image.read(skin.texture, srgb=True, what="image (the [skin] texture)")
    return out


class ShadingMaps:
    """GL textures of the maps (bilinear, repeating, level 0); a 1×1 white texture stands in for absent ones.

    ``images``: name → (H, W, 4) float32 as :func:`load_maps` gives (``colour_map``, ``ks_map``,
    ``shift_map``, ``diffuse_map``, ``skin``). Release with :meth:`release` (or use as a context manager).
    """

    def __init__(self, ctx, images: dict[str, np.ndarray] | None = None):
        self.ctx = ctx
        self.images = dict(images or {})
        self.textures = {}
        for name, img in self.images.items():
            if name not in _SAMPLER:
                raise RenderError(f"unknown shading map '{name}' (known: {', '.join(_SAMPLER)})")
            self.textures[name] = self._texture(img)
        self._white = self._texture(np.ones((1, 1, 4), F))

    @classmethod
    def from_scene(cls, ctx, scene) -> "ShadingMaps":
        return cls(ctx, load_maps(scene.shading, scene.skin))

    def _texture(self, img):
        img = np.ascontiguousarray(img, F)
        tex = self.ctx.texture((img.shape[1], img.shape[0]), img.shape[2], img.tobytes(), dtype="f4")
        tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
        tex.repeat_x = tex.repeat_y = True
        return tex

    @property
    def flags(self) -> int:
        return sum(_MAP_FLAG[n] for n in self.textures if n in _MAP_FLAG)

    def bind(self, program, first_unit: int = 0) -> int:
        """Bind each sampler the program uses to a unit from ``first_unit``; return the next free unit."""
        unit = first_unit
        for name, sampler in _SAMPLER.items():
            if sampler not in program:
                continue
            self.textures.get(name, self._white).use(unit)
            program[sampler].value = unit
            unit += 1
        gl.set_uniform(program, "hp_map_flags", self.flags)
        gl.set_uniform(program, "hp_skin_has_texture", "skin" in self.textures)
        return unit

    def release(self):
        for t in list(self.textures.values()) + [self._white]:
            t.release()
        self.textures = {}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()


def _stand_in(ctx) -> ShadingMaps:
    """One map-less ShadingMaps per context (its white texture), so unused samplers never clash."""
    kept = gl.objects(ctx)
    if "shading-stand-in" not in kept:
        kept["shading-stand-in"] = ShadingMaps(ctx)
    return kept["shading-stand-in"]


def light_arrays(lights) -> dict[str, np.ndarray]:
    """The lights as the arrays lights.glsl declares (before padding to HP_MAX_LIGHTS)."""
    n = len(lights)
    out = {"hp_light_type": np.zeros(n, np.int32), "hp_light_to": np.zeros((n, 3), F),
           "hp_light_position": np.zeros((n, 3), F), "hp_light_axis": np.zeros((n, 3), F),
           "hp_light_colour": np.zeros((n, 3), F), "hp_light_cone": np.zeros((n, 2), F)}
    for i, l in enumerate(lights):
        d = np.asarray(l.direction, float)
        d = d / np.linalg.norm(d)
        out["hp_light_type"][i] = 1 if l.type == "spot" else 0
        out["hp_light_to"][i] = -d
        out["hp_light_position"][i] = l.position
        out["hp_light_axis"][i] = d
        out["hp_light_colour"][i] = np.asarray(l.colour, float) * l.intensity
        out["hp_light_cone"][i] = l.cones() if l.type == "spot" else (1.0, 1.0)
    return out


def set_shading(program, shading: Shading | None = None, lights=(), camera: Camera | None = None,
                maps: ShadingMaps | None = None, skin: Skin | None = None, first_unit: int = 0) -> int:
    """Fill the uniforms of hair_shading.glsl, skin_shading.glsl and lights.glsl that ``program`` uses.

    ``shading``: the scene's :class:`~hairpass.scene.Shading` (None: the defaults); ``lights``: its
    :class:`~hairpass.scene.Light` s, at most HP_MAX_LIGHTS; ``camera``: its Camera (the position is the
    eye); ``maps``: a :class:`ShadingMaps` (None: no maps, white stand-ins bound); ``skin``: its ``[skin]``
    (the colour; None: the default colour). Samplers take units from ``first_unit``; returns the next
    free unit.
    """
    sh = shading or Shading()
    lights = list(lights)
    cap = program["hp_light_colour"].array_length if "hp_light_colour" in program else MAX_LIGHTS
    if len(lights) > cap:
        raise RenderError(f"{len(lights)} lights, but the shader holds at most {cap} (HP_MAX_LIGHTS): "
                          f"render the lights in groups, or compile with a larger HP_MAX_LIGHTS")
    gl.set_uniform(program, "hp_n_lights", len(lights))
    for name, rows in light_arrays(lights).items():
        gl.set_uniform_array(program, name, rows, np.int32 if name == "hp_light_type" else F)
    scalars = {"hp_kd": sh.kd, "hp_ks": sh.ks, "hp_primary_exponent": sh.primary_exponent,
               "hp_primary_shift": sh.primary_shift, "hp_secondary_ks": sh.secondary_ks,
               "hp_secondary_exponent": sh.secondary_exponent, "hp_secondary_shift": sh.secondary_shift,
               "hp_random_colour": sh.random_colour, "hp_random_shift": sh.random_shift,
               "hp_shift_map_scale": sh.shift_map_scale}
    for name, value in scalars.items():
        gl.set_uniform(program, name, float(value))
    gl.set_uniform(program, "hp_secondary_tint", tuple(float(x) for x in sh.secondary_tint))
    gl.set_uniform(program, "hp_noise_frequency", (float(sh.noise_low_frequency), float(sh.noise_high_frequency)))
    gl.set_uniform(program, "hp_noise_weight", (float(sh.noise_low_weight), float(sh.noise_high_weight)))
    gl.set_uniform(program, "hp_noise_seed", int(sh.noise_seed))
    if camera is not None:
        gl.set_uniform(program, "hp_eye_position", tuple(float(x) for x in camera.position))
    colour = skin.colour if skin is not None else Skin.declaration("colour").default
    gl.set_uniform(program, "hp_skin_colour", tuple(float(x) for x in colour))
    if maps is None:
        maps = _stand_in(program.ctx)
    return maps.bind(program, first_unit)


def set_group_shading(program, shadings) -> None:
    """Fill the per-group lobes of hair_shading.glsl (``HP_GROUP_SHADING``): one
    :class:`~hairpass.scene.Shading` per group of hair, in the scene's order."""
    gl.set_uniform_array(program, "hp_group_lobes",
                         [(s.kd, s.ks, s.secondary_ks, s.primary_exponent) for s in shadings], F)
    gl.set_uniform_array(program, "hp_group_shifts",
                         [(s.primary_shift, s.secondary_shift, s.secondary_exponent, 0.0) for s in shadings], F)
    gl.set_uniform_array(program, "hp_group_tint", [tuple(s.secondary_tint) for s in shadings], F)


@dataclass(frozen=True)
class ShadingInputs:
    """What a pass's program is shaded with: the scene's lights, camera, ``[shading]`` and ``[skin]``, the
    frame's map textures and shadow maps, and the first texture unit they may take (the units below are
    the pass's own); ``groups``: each group's shading where a scene has several groups of hair (else
    empty: every hair is shaded with ``shading``)."""

    lights: tuple[Light, ...]
    camera: Camera
    shading: Shading
    skin: Skin | None
    maps: ShadingMaps
    shadows: ShadowMaps
    first_unit: int
    groups: tuple[Shading, ...] = ()

    @classmethod
    def of(cls, scene, maps, shadows, first_unit: int) -> "ShadingInputs":
        groups = scene.hair_groups
        own = tuple(scene.shading_of(g) for g in groups) if len(groups) > 1 else ()
        return cls(scene.lights, scene.camera, scene.shading, scene.skin, maps, shadows, first_unit, own)

    def bind(self, program) -> int:
        """Set every shading uniform, texture and shadow map ``program`` uses; returns the next free unit."""
        unit = set_shading(program, self.shading, self.lights, self.camera, self.maps, self.skin, self.first_unit)
        if self.groups:
            set_group_shading(program, self.groups)
        return self.shadows.bind(program, unit)
