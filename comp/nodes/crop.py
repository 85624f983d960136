"""Crop: cut the picture to a box."""

from __future__ import annotations

import math

from ..graph import GraphError, Node, Param, Request, register
from ..image import Planes


@register
class Crop(Node):
    """The picture cut to `box` = (x0, y0, x1, y1), full-size pixels, row 0 at the top; every layer.

    The result is a picture of size (x1 − x0) × (y1 − y0); where the box goes past the input it is black.
    """

    params = (Param("box", "box", (0, 0, 1920, 1080), "x0, y0, x1, y1 in pixels (x1 > x0, y1 > y0)"),)

    def scaled(self, proxy: float):
        x0, y0, x1, y1 = self["box"]
        if x1 <= x0 or y1 <= y0:
            raise GraphError(f"{self.where()}box {self['box']} is empty: x1 must exceed x0 and y1 y0")
        return (math.floor(x0 * proxy), math.floor(y0 * proxy), math.ceil(x1 * proxy), math.ceil(y1 * proxy))

    def request(self, input, req):
        c = self.scaled(req.proxy)
        if req.box is None:
            return Request(req.frame, c, req.proxy)
        x0, y0, x1, y1 = req.box
        return Request(req.frame, (x0 + c[0], y0 + c[1], x1 + c[0], y1 + c[1]), req.proxy)

    def compute(self, req, inputs):
        p = inputs["in"]
        c = self.scaled(req.proxy)
        fmt = (c[2] - c[0], c[3] - c[1])
        b = p.box
        return Planes(dict(p.layers), fmt, (b[0] - c[0], b[1] - c[1], b[2] - c[0], b[3] - c[1]), p.meta)
