"""Pictures as float arrays: the one image reader, bilinear sampler and sRGB transfer of every stage
(the groom's maps, the shading maps and the skin's texture, the groom's preview).

An image here is (H, W, C) float32 with row 0 at the **bottom**: texture coordinates (u, v) = (0, 0)
are the picture's bottom-left corner, as in OBJ files and GL textures, and texel (i, j) has its centre at
((i + ½) / W, (j + ½) / H). (EXR files and the compositor keep row 0 at the top: :mod:`hairpass.exr`.)

The sRGB curves are IEC 61966-2-1's, in float64: colour-science's ``cctf_decoding`` and
``cctf_encoding`` give the same bits (a test checks), but importing it takes seconds.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import exr, limits
from .errors import InputError
from .files import atomic_path, input_file

F = np.float32


def srgb_to_linear(x) -> np.ndarray:
    """sRGB-encoded values in [0, 1] → linear light (float32); never for alpha or data."""
    x = np.asarray(x, np.float64)
    return np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4).astype(F)


def linear_to_srgb(x) -> np.ndarray:
    """Linear light → sRGB-encoded values (float32), not clamped: clip to [0, 1] first for 8-bit."""
    x = np.asarray(x, np.float64)
    return np.where(x <= 0.0031308, x * 12.92, 1.055 * np.abs(x) ** (1 / 2.4) - 0.055).astype(F)


def _check_size(path: Path, what: str) -> None:
    """The picture's size from its header (Pillow opens lazily), within the pixels limit before it is
    decoded: a small damaged file can declare any size."""
    from PIL import Image

    try:
        with Image.open(path) as im:
            w, h = im.size
    except Exception:   # not a format Pillow knows (TIFF variants, ...): the decoder decides
        return
    limits.check("pixels", w * h, f"the {what} is {w}x{h} =", path)


def read(path, srgb: bool, what: str = "image") -> np.ndarray:
    """A picture file as (H, W, 4) float32 linear RGBA, row 0 at the bottom.

    8/16-bit files: ``srgb`` decodes the colour channels from sRGB (a colour picture), else value / max
    (a data map). EXR and other float files are taken as linear. Grey is repeated into RGB; alpha is
    kept or 1. ``what`` names the picture in errors ("texture", "[shading] map").
    """
    import skimage.io   # ~1 s to import: only when a picture is read

    path = input_file(path, what)
    if path.suffix.lower() == ".exr":
        layers = exr.read(path).layers
        img = layers.get("") if "" in layers else next(iter(layers.values()), None)
        if img is None:
            raise InputError("the EXR has no channels", path)
        img = np.asarray(img, F)
    else:
        _check_size(path, what)
        try:
            raw = skimage.io.imread(str(path))
        except Exception as e:
            reason = " ".join(str(e).split())[:200]
            raise InputError(f"cannot read the {what} ({reason}); use PNG, JPEG, TIFF or EXR", path) from None
        if raw.dtype.kind not in "buif":
            raise InputError(f"cannot read the {what}: its pixels are {raw.dtype}", path)
        if np.issubdtype(raw.dtype, np.integer):
            img = raw.astype(F) / F(np.iinfo(raw.dtype).max)
            if srgb:
                colour = img[..., :3] if img.ndim == 3 else img
                colour = srgb_to_linear(colour)
                img = np.concatenate([colour, img[..., 3:]], -1) if img.ndim == 3 else colour
        else:
            img = raw.astype(F)
    if img.ndim == 2:
        img = img[..., None]
    if img.ndim != 3 or img.shape[2] not in (1, 2, 3, 4):
        raise InputError(f"{what} of shape {img.shape}: expected grey, RGB or RGBA", path)
    c = img.shape[2]
    one = np.ones_like(img[..., :1])
    if c in (1, 2):
        img = np.concatenate([np.repeat(img[..., :1], 3, -1), img[..., 1:2] if c == 2 else one], -1)
    elif c == 3:
        img = np.concatenate([img, one], -1)
    return np.ascontiguousarray(img[::-1], F)


def sample(img, uv) -> np.ndarray:
    """Bilinear lookup of ``img`` (H, W, C) at ``uv`` (..., 2): (..., C) float32. Row 0 is v = 0,
    coordinates repeat: GL's ``LINEAR`` with ``REPEAT``, in float32 as a GPU computes it."""
    img = np.asarray(img, F)
    h, w = img.shape[:2]
    uv = np.asarray(uv, F)
    x = uv[..., 0] * F(w) - F(0.5)
    y = uv[..., 1] * F(h) - F(0.5)
    x0, y0 = np.floor(x), np.floor(y)
    fx, fy = (x - x0)[..., None], (y - y0)[..., None]
    x0, y0 = x0.astype(np.int64), y0.astype(np.int64)
    x1, y1 = (x0 + 1) % w, (y0 + 1) % h
    x0, y0 = x0 % w, y0 % h
    bottom = img[y0, x0] * (1 - fx) + img[y0, x1] * fx
    top = img[y1, x0] * (1 - fx) + img[y1, x1] * fx
    return (bottom * (1 - fy) + top * fy).astype(F)


def write_srgb_png(path, linear: np.ndarray) -> None:
    """Write (H, W, 3) linear RGB, row 0 at the top, as an 8-bit sRGB PNG (clipped to [0, 1]), atomically."""
    import skimage.io   # ~1 s to import: only when a picture is written

    x = linear_to_srgb(np.clip(linear, 0, 1))
    with atomic_path(path) as tmp:
        skimage.io.imsave(tmp, (x * 255 + 0.5).astype(np.uint8), check_contrast=False)
