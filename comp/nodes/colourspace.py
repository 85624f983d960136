"""ColourSpace (linear primaries, colour-science) and DisplayTransform (sRGB, Rec.709, ACES view)."""

from __future__ import annotations

import numpy as np

from .. import colour
from ..graph import Node, Param, register
from ..image import premultiply, unpremultiply


@register
class ColourSpace(Node):
    """Linear RGB from `src` to `dst` primaries (3×3 matrix, Bradford white adaptation); alpha untouched.

    A matrix commutes with premultiplication, so premultiplied input is fine.
    """

    pointwise = True

    params = (
        Param("src", "str", "Rec.709", "input primaries (linear)", choices=colour.SPACES),
        Param("dst", "str", "ACEScg", "output primaries (linear)", choices=colour.SPACES),
    )

    def compute(self, req, inputs):
        p = inputs["in"]
        out = np.empty_like(p.main)
        m = colour.matrix(self["src"], self["dst"])
        out[:3] = (m @ p.main[:3].reshape(3, -1)).reshape(p.main[:3].shape)
        out[3] = p.main[3]
        return p.with_main(out)


@register
class DisplayTransform(Node):
    """Scene-linear to display code values: sRGB or BT.709 encoding (not clamped), or an ACES view
    through OpenColorIO's built-in config. Alpha is never touched."""

    pointwise = True

    params = (
        Param("display", "str", "sRGB", "the display encoding", choices=colour.DISPLAYS),
        Param("src", "str", "Rec.709", "primaries of the linear input", choices=colour.SPACES),
        Param("view", "str", colour.ACES_VIEW, "OpenColorIO view for display ACES"),
        Param("unpremultiply", "bool", False, "transform the unpremultiplied colour, then premultiply again"),
    )

    def compute(self, req, inputs):
        p = inputs["in"]
        main = unpremultiply(p.main) if self["unpremultiply"] else p.main.copy()
        rgb = np.moveaxis(main[:3], 0, -1)
        main[:3] = np.moveaxis(colour.display(rgb, self["display"], self["src"], self["view"]), -1, 0)
        return p.with_main(premultiply(main) if self["unpremultiply"] else main)
