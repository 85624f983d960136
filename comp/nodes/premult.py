"""Premultiply and Unpremultiply the main layer by its alpha."""

from __future__ import annotations

from ..graph import Node, register
from ..image import premultiply, unpremultiply


@register
class Premultiply(Node):
    """RGB × A."""

    pointwise = True

    def compute(self, req, inputs):
        return inputs["in"].with_main(premultiply(inputs["in"].main))


@register
class Unpremultiply(Node):
    """RGB / A where A > 0; unchanged where A = 0 (no infinities, no NaN)."""

    pointwise = True

    def compute(self, req, inputs):
        return inputs["in"].with_main(unpremultiply(inputs["in"].main))
