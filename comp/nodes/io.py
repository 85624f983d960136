"""Read and Write: multi-layer EXR files by frame pattern; PNG/JPEG previews through a display transform."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from hairpass import exr
from hairpass.files import atomic_path, frame_path

from .. import colour
from ..graph import GraphError, Node, Param, Request, register
from ..image import Planes, full_box, take_box, unpremultiply

# header attributes every EXR has: not carried along as metadata
_STANDARD = {"channels", "compression", "dataWindow", "displayWindow", "lineOrder", "pixelAspectRatio",
             "screenWindowCenter", "screenWindowWidth", "type", "name", "version", "chunkCount", "tiles"}


def proxy_format(format: tuple[int, int], proxy: float) -> tuple[int, int]:
    """The picture size at a proxy scale (at least one pixel)."""
    return (max(1, math.ceil(format[0] * proxy)), max(1, math.ceil(format[1] * proxy)))


def resample(a: np.ndarray, size: tuple[int, int], order: int = 1) -> np.ndarray:
    """(C, h, w) to ``size`` = (w', h') with scikit-image (anti-aliased when shrinking)."""
    from skimage.transform import resize   # scikit-image takes ~1 s to import: only to resample

    h, w = size[1], size[0]
    if a.shape[1:] == (h, w):
        return a
    shrink = h < a.shape[1] or w < a.shape[2]
    return resize(a, (a.shape[0], h, w), order=order, anti_aliasing=shrink and order > 0,
                  preserve_range=True, mode="edge").astype(np.float32)


@register
class Read(Node):
    """An EXR file's layers: the beauty as the main RGBA, every other layer passed along by name, over
    the file's display window (a smaller data window, as hairpass writes, is 0 round it)."""

    inputs = ()
    params = (
        Param("file", "str", "", "EXR file or frame pattern (`out.####.exr`, `%04d`)"),
        Param("layers", "strs", (), "layers to keep besides the beauty (empty: all)"),
    )
    whole = True

    def path(self, frame) -> Path:
        if not self["file"]:
            raise GraphError(f"{self.where()}parameter 'file' is empty; give an EXR file or pattern")
        return frame_path(self["file"], frame)

    def source_key(self, req: Request) -> str:
        p = self.path(req.frame)
        try:
            st = os.stat(p)
        except OSError:
            return f"{p}:missing"
        return f"{os.path.abspath(p)}:{st.st_size}:{st.st_mtime_ns}"

    def compute(self, req, inputs):
        img = exr.read(self.path(req.frame), planar=True)
        keep = set(self["layers"]) | {""} if self["layers"] else None
        layers = {k: v for k, v in img.layers.items() if keep is None or k in keep}
        if keep is not None:
            missing = [k for k in keep if k not in layers and k]
            if missing:
                raise GraphError(f"{self.where()}{self.path(req.frame)} has no layer "
                                 f"{', '.join(repr(m) for m in missing)} (it has: {', '.join(sorted(img.layers))})")
        h, w = next(iter(img.layers.values())).shape[1:]
        fmt = (w, h)
        if "" not in layers:
            layers[""] = np.zeros((4, h, w), np.float32)
        elif layers[""].shape[0] != 4:  # RGB (or Y) without alpha: opaque
            a = layers[""]
            main = np.ones((4, h, w), np.float32)
            main[:3] = a[:3] if a.shape[0] >= 3 else a[:1]
            layers[""] = main
        if req.proxy != 1.0:
            fmt = proxy_format(fmt, req.proxy)
            layers = {k: resample(v, fmt) for k, v in layers.items()}
        box = full_box(fmt) if req.box is None else req.box
        layers = {k: take_box(v, full_box(fmt), box) for k, v in layers.items()}
        meta = {k: v for k, v in img.meta.items() if k not in _STANDARD}
        return Planes(layers, fmt, box, meta)


_PREVIEW = (".png", ".jpg", ".jpeg")


@register
class Write(Node):
    """Writes its input to a file each time it is pulled and passes the input through.

    `.exr`: the chosen layers, float, lossless, the data window the box of the pixels with content
    (the display window the whole picture). `.png` / `.jpg`: an 8-bit preview of the main layer
    through the display transform (alpha kept straight in PNG if `alpha` is set, otherwise the picture
    as seen over black).
    """

    params = (
        Param("file", "str", "", "output file or frame pattern (`comp.####.exr`, `.png`, `.jpg`)"),
        Param("layers", "strs", ("",), 'EXR layers to write ("" is the main RGBA; "*" all)'),
        Param("compression", "str", "zip", "EXR compression (lossless only)", choices=tuple(exr.LOSSLESS)),
        Param("half", "bool", False, "store EXR channels as float16"),
        Param("display", "str", "sRGB", "display transform for previews", choices=colour.DISPLAYS),
        Param("alpha", "bool", False, "PNG preview with straight alpha (else RGB over black)"),
        Param("quality", "int", 95, "JPEG quality", lo=1, hi=100),
    )
    cacheable = False

    def compute(self, req, inputs):
        p = inputs["in"]
        if not self["file"]:
            raise GraphError(f"{self.where()}parameter 'file' is empty; give an output file or pattern")
        write(p, frame_path(self["file"], req.frame), self.values, self.where())
        return p


def write(p: Planes, path, values: dict | None = None, where: str = ""):
    """Write a stream as EXR layers or as a preview, chosen by the file's extension."""
    v = {prm.name: prm.default for prm in Write.params}
    v.update(values or {})
    path = Path(path)
    if path.suffix.lower() in _PREVIEW:
        write_preview(p.rgba, path, v["display"], v["alpha"], v["quality"])
        return
    if path.suffix.lower() != ".exr":
        raise GraphError(f"{where}cannot write '{path}': use .exr, .png or .jpg")
    names = list(p.layers) if "*" in v["layers"] else list(v["layers"])
    missing = [n for n in names if n not in p.layers]
    if missing:
        raise GraphError(f"{where}no layer {', '.join(repr(m) for m in missing)} to write "
                         f"(there are: {', '.join(repr(k) for k in p.layers)})")
    meta = {k: val for k, val in p.meta.items()  # the input's attributes (camera matrices, frame, ...)
            if isinstance(val, (str, int, float)) or (isinstance(val, np.ndarray) and val.shape == (4, 4))}
    meta["software"] = "hairpass comp"
    exr.write(path, {n: p.layer(n) for n in names}, meta, compression=v["compression"], half=v["half"])


def write_preview(rgba: np.ndarray, path, display: str = "sRGB", alpha: bool = False, quality: int = 95):
    """An 8-bit PNG/JPEG of premultiplied (h, w, 4) RGBA through a display transform."""
    import imageio.v3 as iio   # imported with scikit-image (~1 s): only to write a preview

    path = Path(path)
    rgb = unpremultiply(rgba.transpose(2, 0, 1)).transpose(1, 2, 0)[..., :3] if alpha else rgba[..., :3]
    code = np.clip(colour.display(rgb, display), 0.0, 1.0)
    if alpha and path.suffix.lower() == ".png":
        code = np.concatenate([code, np.clip(rgba[..., 3:4], 0.0, 1.0)], axis=-1)
    px = np.round(code * 255.0).astype(np.uint8)
    kw = {"quality": quality} if path.suffix.lower() != ".png" else {}
    with atomic_path(path) as tmp:
        iio.imwrite(tmp, px, extension=path.suffix.lower(), **kw)
