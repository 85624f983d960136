"""Two-input merges: Multiply, Add, Subtract, Over, Inside, Outside, KeyMix.

Named inputs, never A/B: `fg` (foreground), `bg` (background), `mask`. Every merge passes the other
layers of its primary input through (`bg` where there is one, else `fg`). All inputs must be the same
size. Pixels are premultiplied RGBA throughout; the formulas are Shake's and Porter-Duff's.
"""

from __future__ import annotations

import numpy as np

from ..graph import Node, Param, register

_CHANNELS = Param("channels", "str", "rgba", "channels combined; the rest come from bg", choices=("rgb", "rgba"))
MASK_CHANNEL = Param("mask_channel", "str", "A", "channel of the mask input used (`A`, `R`, `shadow_key.Y`, ...)")


def mask_of(node: Node, mask) -> np.ndarray:
    """The (h, w, 1) mask channel of a node's mask input."""
    try:
        return mask.channel(node["mask_channel"])[..., None]
    except KeyError as e:
        from ..graph import GraphError

        raise GraphError(f"{node.where()}mask_channel: {e.args[0]}") from None


class _Arithmetic(Node):
    inputs = ("fg", "bg")
    params = (_CHANNELS,)

    def op(self, fg, bg):
        raise NotImplementedError

    def compute(self, req, inputs):
        fg, bg = inputs["fg"], inputs["bg"]
        self.same_size(fg, bg)
        n = 3 if self["channels"] == "rgb" else 4
        out = bg.rgba.copy()
        out[..., :n] = self.op(fg.rgba[..., :n], bg.rgba[..., :n])
        return bg.with_rgba(out)


@register
class Multiply(_Arithmetic):
    """fg × bg (per channel)."""

    def op(self, fg, bg):
        return fg * bg


@register
class Add(_Arithmetic):
    """fg + bg."""

    def op(self, fg, bg):
        return fg + bg


@register
class Subtract(_Arithmetic):
    """fg − bg (Shake's ISub: foreground minus background)."""

    def op(self, fg, bg):
        return fg - bg


@register
class Over(Node):
    """Premultiplied fg over bg: fg + bg × (1 − fg.A), all four channels."""

    inputs = ("fg", "bg")

    def compute(self, req, inputs):
        fg, bg = inputs["fg"], inputs["bg"]
        self.same_size(fg, bg)
        f = fg.rgba
        return bg.with_rgba(f + bg.rgba * (1.0 - f[..., 3:4]))


@register
class Inside(Node):
    """fg × m, m the mask's channel (fg held inside the mask)."""

    inputs = ("fg", "mask")
    params = (MASK_CHANNEL,)
    invert = False

    def compute(self, req, inputs):
        fg, mask = inputs["fg"], inputs["mask"]
        self.same_size(fg, mask)
        m = mask_of(self, mask)
        return fg.with_rgba(fg.rgba * ((1.0 - m) if self.invert else m))


@register
class Outside(Inside):
    """fg × (1 − m) (fg held out by the mask)."""

    invert = True


@register
class KeyMix(Node):
    """bg + (fg − bg) × m: fg where the mask is 1, bg where it is 0."""

    inputs = ("fg", "bg", "mask")
    params = (MASK_CHANNEL,)

    def compute(self, req, inputs):
        fg, bg, mask = inputs["fg"], inputs["bg"], inputs["mask"]
        self.same_size(fg, bg, mask)
        m = mask_of(self, mask)
        b = bg.rgba
        return bg.with_rgba(b + (fg.rgba - b) * m)
