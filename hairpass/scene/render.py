"""The ``[render]`` section: the renderer's own settings (docs/render.md's table is made from these)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ..exr import LOSSLESS
from ..param import Parameters, param

# the hair data layers the renderer can write beside DESIGN's passes (hairpass.render.passes lays them out)
DATA_LAYERS = ("tangent", "position", "normal", "v", "shading")
SKIN_SAMPLES = (1, 2, 4, 8, 16, 32)   # GL sample counts are powers of two


@dataclass(frozen=True)
class RenderSettings(Parameters):
    """The ``[render]`` section (every key optional)."""

    where: ClassVar[str] = "[render]"

    min_width: float = param(
        "float", 1.0, "thinnest ribbon drawn, pixels; thinner hair is drawn this wide with its opacity lowered "
        "by the same factor (coverage kept, as Unreal and TressFX do)", lo=0.0, hi=64.0, lo_open=True)
    segment_px: float = param("float", 6.0, "target projected length of one tessellated segment, pixels",
                              lo=0.0, lo_open=True)
    max_segments: int = param("int", 16, "most segments per hair", lo=1, hi=32)
    pool_mb: float = param(
        "float", 128.0, "fragment pool per tile, MiB (16 bytes a fragment), capped by the driver's largest storage "
        "block (llvmpipe: 128 MiB). Tiles are planned from a host estimate so that none should overflow; one "
        "that does is split and rendered again", lo=0.01)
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
    layers: tuple[str, ...] = param("strs", DATA_LAYERS, "extra layers written beside the contract's passes",
                                    choices=DATA_LAYERS)
    compression: str = param(
        "str", "zip", "EXR compression, lossless only. `zstd` is read back 2–4× faster by `hairpass comp` (the "
        "compositor's per-frame aim is met with it, see docs/comp.md) and makes smaller files, but only "
        "OpenEXR ≥ 3.4 reads it: keep `zip` for passes that go to other compositing packages",
        choices=tuple(LOSSLESS))
