"""The ``[render]`` section: the renderer's own settings (docs/render.md's table is made from these)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ..exr import LOSSLESS
from ..param import Parameters, param

# the hair data layers the renderer can write beside DESIGN's passes (hairpass.render.passes lays them out)
DATA_LAYERS = ("tangent", "position", "normal", "v", "shading")
# and, only on request, the layers of named groups, exact passes and motion (docs/render.md)
LAYERS = DATA_LAYERS + ("lit", "cryptomatte", "motion")
SKIN_SAMPLES = (1, 2, 4, 8, 16, 32)   # GL sample counts are powers of two


# layers `half = true` stores as half (by name, or by prefix for those ending in "_"), and the beauty's colour.
# Why those and only those (half: 10-bit mantissa, relative rounding error <= 2^-11 ~ 0.05 %, finite to
# 65504): the colour layers are light and colour values a compositor grades, multiplies and adds, and
# 0.05 % is 8x finer than an 8-bit display step and finer than a 12-bit linear one (the usual choice for
# beauty and lighting AOVs); shadow_* and skin_shadow_* are masks in [0, 1]. The beauty's A stays float:
# it is the divisor of every premultiplied data layer (position / A, tangent / A, v / A, shading / A).
# depth, position, tangent, normal, v and shading are inputs for maths (relighting, depth of field,
# re-projection): a half position 3 units from the origin is only good to 1e-3, about a pixel at 1080p.
HALF_LAYERS = ("diffuse_", "specular_", "shadow_", "colour", "skin", "skin_")
HALF_BEAUTY = ("R", "G", "B")


def half_channels(layers) -> set:
    """The names (layers, and the beauty's R G B) that ``[render] half = true`` stores as half, for
    :func:`hairpass.exr.write`'s ``half``: every colour layer of ``layers``; never ``A``, ``depth``,
    ``position``, ``tangent``, ``normal``, ``v``, ``shading`` or a layer this table does not know."""
    out = set(HALF_BEAUTY)
    for name in layers:
        if any(name == p or (p.endswith("_") and name.startswith(p)) for p in HALF_LAYERS):
            out.add(name)
    return out


@dataclass(frozen=True)
class RenderSettings(Parameters):
    """The ``[render]`` section (every key optional)."""

    where: ClassVar[str] = "[render]"
    # keys added after scenes were written: left out of the digest while at their defaults
    ADDED: ClassVar[tuple[str, ...]] = ("cryptomatte_ranks", "motion_samples", "shutter", "crop")

    min_width: float = param(
        "float", 0.0, "0: every hair is drawn its true width (exact coverage at any width). > 0: the thinnest "
        "ribbon drawn, pixels; thinner hair is drawn this wide with its opacity lowered by the same factor "
        "(total coverage kept but spread over the wider band, as Unreal and TressFX do)", lo=0.0, hi=64.0)
    flatness: float = param(
        "float", 0.05, "tessellation: the most a segment may leave the hair's curve, pixels (chord error); a "
        "straight hair is one segment", lo=1e-3, hi=16.0)
    segment_px: float = param("float", 0.0, "> 0: also the longest projected segment, pixels (0: by flatness "
                                            "alone)", lo=0.0)
    rasteriser: str = param(
        "str", "compute", "who fills the ribbons: `compute` (a compute pass, each hair's pixels walked by one "
        "invocation; on llvmpipe, whose rasteriser spends most of its time on the set-up of thin triangles, "
        "the faster) or `gl` (a geometry shader and the GPU's rasteriser); the same coverage formula either "
        "way", choices=("compute", "gl"))
    max_segments: int = param("int", 16, "most segments per hair", lo=1, hi=32)
    masks: bool = param(
        "bool", True, "coverage masks (32 points a fragment): the fragments of a pixel combine by where they lie "
        "in it, an A-buffer; false: as if uncorrelated, 1 − Π(1 − α) (faster, too much coverage where hairs "
        "overlap)")
    shadow_footprint: bool = param(
        "bool", True, "shadow lookups average over what the pixel sees in the map (skin and hair); false: at the "
        "point, with the tent filter alone (aliases where a pixel covers several texels)")
    pool_mb: float = param(
        "float", 128.0, "fragment pool per tile at most, MiB (20 bytes a fragment), capped by the driver's largest "
        "storage block (llvmpipe: 128 MiB); a frame that needs less gets 1.3× its estimated fragments. Tiles are "
        "planned from the host's estimate so that none should overflow; one that does is split and rendered again",
        lo=0.01)
    tile: int = param("int", 0, "largest tile side, pixels (0: as large as the pool and the output buffer allow)",
                      lo=0)
    chunk: int = param("int", 262144, "hairs uploaded and drawn per chunk", lo=1)
    batch: int = param("int", 16, "fragments one resolve pass sorts per pixel (rounded up to a multiple of 8); "
                                  "deeper lists take more passes, never dropped", lo=1, hi=64)
    min_transmittance: float = param(
        "float", 1e-3, "the resolve stops blending a pixel once less light than this gets through its nearer hair "
        "(what it skips adds less than this to any pass); 0: blend every fragment", lo=0.0, hi=1.0, hi_open=True)
    depth_bias: float = param(
        "float", 0.5, "hair depth moved toward the eye by this many (drawn) widths before the skin holdout test: "
        "the front of the hair's cylinder, so roots lying on the skin are not hidden by it", lo=0.0)
    skin_samples: int = param(
        "int", 4, "samples per pixel of the skin's layers (below, *Antialiased skin edge*), clamped to the "
        "driver's most (llvmpipe: 4), logged once; 1 = one sample per pixel, the old binary edge. The hair's "
        "holdout depth is one sample per pixel whatever this is", choices=SKIN_SAMPLES)
    layers: tuple[str, ...] = param(
        "strs", DATA_LAYERS, "extra layers written beside the contract's passes; on request only: `lit` "
        "(lit_diffuse_<light>, lit_specular_<light>: shadowed, coloured, adding up to the beauty), "
        "`cryptomatte` (CryptoHair00…: an ID matte per group and the skin), `motion` (motion.X/Y: pixels "
        "to the next frame)", choices=LAYERS)
    cryptomatte_ranks: int = param("int", 6, "most Cryptomatte ranks (ids a pixel keeps, two a layer); "
                                             "no more are written than there are groups and skin", lo=1, hi=16)
    motion_samples: int = param(
        "int", 1, "time samples of true motion blur across the shutter (1: none): the hair and the skin are "
        "rendered at each sample, moved between the frame and its neighbour, and averaged; costs a frame's "
        "render per sample", lo=1, hi=64)
    shutter: tuple[float, float] = param(
        "interval", (-0.25, 0.25), "shutter open and close, in frames from the frame (a 180° shutter centred "
        "on it); the samples are stratified across it", lo=-1.0, hi=1.0)
    compression: str = param(
        "str", "zip", "EXR compression, lossless only. `zstd` is read back 2–4× faster by `hairpass comp` (the "
        "compositor's per-frame aim is met with it, see docs/comp.md) and makes smaller files, but only "
        "OpenEXR ≥ 3.4 reads it: keep `zip` for passes that go to other compositing packages",
        choices=tuple(LOSSLESS))
    crop: bool = param(
        "bool", True, "the EXR's data window is the box of the pixels with hair or skin in them (every channel is "
        "0 outside it, as EXR's convention reads a pixel outside the data window; the display window stays the "
        "whole frame): written and read faster by as much as the box is smaller (see *EXR output*); false: every "
        "pixel is stored")
    half: bool = param(
        "bool", False, "store the colour layers as 16-bit half floats (beauty R G B, `diffuse_*`, `specular_*`, "
        "`shadow_*`, `colour`, `skin*`); the data layers and the beauty's A stay float32. The EXR's "
        "`hairpassHalfChannels` attribute lists the half channels. A third smaller (see *EXR output*)")
