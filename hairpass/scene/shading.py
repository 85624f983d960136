"""The ``[shading]`` section: every shading parameter once (thesis ch. 6; docs/shading.md's table).

The maths that reads them is :mod:`hairpass.shading` (numpy) and ``glsl/`` (the renderer); maps are image
paths relative to the scene file, read by :func:`hairpass.render.uniforms.load_maps`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ..param import Parameters, param

MAPS = ("colour_map", "ks_map", "shift_map", "diffuse_map")


# the keys of a hair's two Kajiya-Kay lobes: what a group's [hair.shading] may set apart from [shading]
# and the shader takes per group (hair_shading.glsl hp_group), and what Relight shades with
LOBES = ("kd", "ks", "primary_exponent", "primary_shift", "secondary_ks", "secondary_exponent",
         "secondary_shift", "secondary_tint")


@dataclass(frozen=True)
class Shading(Parameters):
    """The ``[shading]`` parameters (every key optional)."""

    where: ClassVar[str] = "[shading]"

    kd: float = param("float", 1.0, "diffuse weight: the diffuse pass is light × kd × max(0, N_blend·L)", lo=0.0)
    ks: float = param("float", 0.35, "primary specular strength (sharp lobe, the light's colour; Marschner's R)",
                      lo=0.0)
    primary_exponent: float = param("float", 120.0, "Kajiya-Kay exponent p of the primary lobe (larger: sharper)",
                                    lo=1.0, hi=10000.0)
    primary_shift: float = param("float", 0.1, "tangent shift s of the primary lobe, T' = normalize(T + s·N); "
                                               "s > 0 moves the lobe toward the root by 2·atan(s) (0.1 ≈ 11°)",
                                 lo=-2.0, hi=2.0)
    secondary_ks: float = param("float", 0.2, "secondary specular strength (broad lobe, tinted by the hair "
                                              "colour; Marschner's TRT)", lo=0.0)
    secondary_exponent: float = param("float", 24.0, "Kajiya-Kay exponent p of the secondary lobe",
                                      lo=1.0, hi=10000.0)
    secondary_shift: float = param("float", -0.15, "tangent shift of the secondary lobe; s < 0 moves it toward "
                                                   "the tip (-0.15 ≈ 17°)", lo=-2.0, hi=2.0)
    secondary_tint: tuple[float, float, float] = param(
        "colour", (1.0, 1.0, 1.0), "linear RGB multiplying the hair colour in the secondary lobe", lo=0.0)
    noise_low_frequency: float = param("float", 3.0, "low-frequency colour noise: cells per unit of surface uv "
                                                     "(vast areas alike)", lo=0.0)
    noise_low_weight: float = param("float", 0.3, "weight of the low-frequency noise colour (the groom's root → "
                                                  "tip palette at the noise value) mixed into the hair colour",
                                    lo=0.0, hi=1.0)
    noise_high_frequency: float = param("float", 400.0, "high-frequency colour noise: cells per unit of surface "
                                                        "uv (hair to hair)", lo=0.0)
    noise_high_weight: float = param("float", 0.25, "weight of the high-frequency noise colour mixed into the "
                                                    "hair colour", lo=0.0, hi=1.0)
    noise_seed: int = param("int", 0, "seed of both noise lattices", lo=0, hi=2**31 - 1)
    random_colour: float = param("float", 0.1, "per-hair brightness variation: colour × (1 + a·(2r − 1)), r the "
                                               "hair's random", lo=0.0, hi=1.0)
    random_shift: float = param("float", 0.05, "per-hair jitter added to both tangent shifts: ± this much, "
                                               "uniform", lo=0.0, hi=2.0)
    colour_map: str | None = param("path", None, "image multiplying the hair colour, by surface uv (8/16-bit: "
                                                 "sRGB, decoded to linear)")
    ks_map: str | None = param("path", None, "image whose red channel multiplies ks and secondary_ks, by surface uv")
    shift_map: str | None = param("path", None, "image whose red channel m adds shift_map_scale·(m − 0.5) to both "
                                                "shifts, by surface uv")
    shift_map_scale: float = param("float", 0.2, "how far shift_map moves the shifts", lo=0.0, hi=4.0)
    diffuse_map: str | None = param("path", None, "image whose red channel multiplies kd, by surface uv")
