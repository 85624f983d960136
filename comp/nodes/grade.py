"""Grade: gain, offset, gamma and saturation per channel, on unpremultiplied colour."""

from __future__ import annotations

import numpy as np

from ..graph import Node, Param, register
from ..image import luminance, premultiply, unpremultiply


@register
class Grade(Node):
    """c₁ = c·gain + offset; c₂ = c₁^(1/gamma) where c₁ > 0 (else c₁); out = Y + saturation·(c₂ − Y).

    Y is the Rec.709 luminance of c₂. With `premultiplied`, the colour is divided by alpha first and
    multiplied back after, so the grade does not darken soft edges.
    """

    pointwise = True

    params = (
        Param("gain", "rgb", (1.0, 1.0, 1.0), "multiplier per channel"),
        Param("offset", "rgb", (0.0, 0.0, 0.0), "added per channel after the gain"),
        Param("gamma", "rgb", (1.0, 1.0, 1.0), "gamma per channel (c^(1/gamma))", lo=1e-3),
        Param("saturation", "rgb", (1.0, 1.0, 1.0), "saturation per channel (0 grey, 1 unchanged)", lo=0.0),
        Param("premultiplied", "bool", True, "the input is premultiplied: grade the unpremultiplied colour"),
    )

    def identity(self) -> bool:
        """Whether the grade leaves every value as it is (the Shake preset's per-light gains at rest)."""
        return (all(float(x) == 1.0 for k in ("gain", "gamma", "saturation") for x in self[k])
                and all(float(x) == 0.0 for x in self["offset"]))

    def compute(self, req, inputs):
        p = inputs["in"]
        if not self["premultiplied"] and self.identity():
            return p   # c·1 + 0 is c, bit for bit: nothing to compute (streams are never changed in place)
        main = unpremultiply(p.main) if self["premultiplied"] else p.main.copy()
        col = lambda k: np.float32(self[k])[:, None, None]
        c = main[:3] * col("gain") + col("offset")
        g = col("gamma")
        if np.any(g != 1.0):
            c = np.where(c > 0, np.power(np.maximum(c, 0), 1.0 / g), c)
        s = col("saturation")
        if np.any(s != 1.0):
            y = luminance(c)
            c = y + s * (c - y)
        main[:3] = c
        return p.with_main(premultiply(main) if self["premultiplied"] else main)
