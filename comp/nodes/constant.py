"""Constant: a picture of one colour."""

from __future__ import annotations

import numpy as np

from ..graph import Node, Param, check_size, register
from ..image import Planes, full_box
from .io import proxy_format


@register
class Constant(Node):
    """Every pixel (R, G, B, A) = (`colour`, `alpha`), taken as already premultiplied."""

    pointwise = True

    inputs = ()
    params = (
        Param("colour", "rgb", (0.0, 0.0, 0.0), "R, G, B (premultiplied)"),
        Param("alpha", "float", 1.0, "A"),
        Param("width", "int", 1920, "picture width, pixels", lo=1),
        Param("height", "int", 1080, "picture height, pixels", lo=1),
    )

    def compute(self, req, inputs):
        fmt = proxy_format((self["width"], self["height"]), req.proxy)
        check_size(self, *fmt)
        box = full_box(fmt) if req.box is None else req.box
        h, w = box[3] - box[1], box[2] - box[0]
        px = np.array(self["colour"] + (self["alpha"],), np.float32)
        return Planes({"": np.broadcast_to(px[:, None, None], (4, h, w)).copy()}, fmt, box)
