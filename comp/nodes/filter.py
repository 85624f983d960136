"""Blur and Resize, with scikit-image."""

from __future__ import annotations

import math

import numpy as np

from hairpass import limits

from ..graph import Node, Param, Request, check_size, register
from ..image import Planes, full_box, take_box
from .io import proxy_format, resample


@register
class Blur(Node):
    """Gaussian blur of the main layer (premultiplied, so edges blur correctly); outside is black.

    Standard deviation `size` in full-size pixels (it scales with the proxy). A region of interest
    pulls a margin of 4σ + 1 pixels more from the input, so a region is exactly the crop of the whole.
    """

    params = (Param("size", "float", 1.0, "standard deviation of the Gaussian, pixels", lo=0.0),)

    def margin(self, req: Request) -> int:
        return math.ceil(4.0 * self["size"] * req.proxy) + 1

    def request(self, input, req):
        if req.box is None:
            return req
        m = self.margin(req)
        x0, y0, x1, y1 = req.box
        return Request(req.frame, (x0 - m, y0 - m, x1 + m, y1 + m), req.proxy)

    def compute(self, req, inputs):
        from skimage.filters import gaussian   # scikit-image takes ~1 s to import: only to blur

        p = inputs["in"]
        s = self["size"] * req.proxy
        main = p.main
        taps = 2 * math.ceil(4.0 * s) + 1   # skimage's kernel at truncate=4, along each of the two axes
        limits.check("filter", float(main.size) * taps * 2, f"{self.where()}a blur of size {self['size']:g} over "
                     f"{main.shape[2]}x{main.shape[1]} pixels would take", fix="lower the blur's size")
        if s > 0:
            main = gaussian(main, sigma=(0, s, s), mode="constant", cval=0.0, truncate=4.0,
                            preserve_range=True).astype(np.float32)
        want = p.box if req.box is None else req.box
        layers = {k: take_box(v, p.box, want) for k, v in p.layers.items()}
        layers[""] = take_box(main, p.box, want)
        return Planes(layers, p.format, want, p.meta)


@register
class Resize(Node):
    """Every layer resampled to `width` × `height` (0: from `scale`, or keeping the aspect ratio)."""

    params = (
        Param("width", "int", 0, "new width, pixels (0: from scale or height)", lo=0),
        Param("height", "int", 0, "new height, pixels (0: from scale or width)", lo=0),
        Param("scale", "float", 1.0, "size factor when width and height are 0", lo=1e-4),
        Param("order", "int", 1, "interpolation: 0 nearest, 1 bilinear, 3 bicubic", lo=0, hi=5),
    )

    def request(self, input, req):
        return Request(req.frame, None, req.proxy)

    def size(self, fmt: tuple[int, int], proxy: float) -> tuple[int, int]:
        w, h = self["width"], self["height"]
        if w == 0 and h == 0:
            return (max(1, round(fmt[0] * self["scale"])), max(1, round(fmt[1] * self["scale"])))
        full = (fmt[0] / proxy, fmt[1] / proxy)
        if w == 0:
            w = max(1, round(h * full[0] / full[1]))
        if h == 0:
            h = max(1, round(w * full[1] / full[0]))
        return proxy_format((w, h), proxy)

    def compute(self, req, inputs):
        p = inputs["in"]
        fmt = self.size(p.format, req.proxy)
        check_size(self, *fmt)
        box = full_box(fmt) if req.box is None else req.box
        layers = {k: take_box(resample(v, fmt, self["order"]), full_box(fmt), box) for k, v in p.layers.items()}
        return Planes(layers, fmt, box, p.meta)
