"""Premultiply and Unpremultiply the main layer by its alpha."""

from __future__ import annotations

from ..graph import Node, register
from ..image import premultiply, unpremultiply


@register
class Premultiply(Node):
    """RGB × A."""

    def compute(self, req, inputs):
        return inputs["in"].with_rgba(premultiply(inputs["in"].rgba))


@register
class Unpremultiply(Node):
    """RGB / A where A > 0; unchanged where A = 0 (no infinities, no NaN)."""

    def compute(self, req, inputs):
        return inputs["in"].with_rgba(unpremultiply(inputs["in"].rgba))
