"""Shuffle: build the main RGBA from any channels of the stream (how a pass becomes the picture)."""

from __future__ import annotations

import numpy as np

from ..graph import GraphError, Node, Param, register


@register
class Shuffle(Node):
    """Main R, G, B, A from named channels (`diffuse_key.R`, `shadow_key.Y`, `A`) or `0` / `1`.

    Other layers pass through unchanged.
    """

    pointwise = True

    params = (
        Param("red", "str", "R", "channel for R"),
        Param("green", "str", "G", "channel for G"),
        Param("blue", "str", "B", "channel for B"),
        Param("alpha", "str", "A", "channel for A"),
    )

    def compute(self, req, inputs):
        p = inputs["in"]
        h, w = p.size
        out = np.empty((4, h, w), np.float32)
        chans = p.channels()
        for i, k in enumerate(("red", "green", "blue", "alpha")):
            src = self[k]
            if src in ("0", "1"):
                out[i] = float(src)
                continue
            if src not in chans:
                raise GraphError(f"{self.where()}{k} = '{src}': no such channel "
                                 f"(there are: {', '.join(sorted(chans))}, or 0 / 1)")
            layer, j = chans[src]
            out[i] = p.layers[layer][j]
        return p.with_main(out)


def layer(read, name: str, alpha: str = "A") -> dict:
    """Shuffle parameters taking the layer ``name`` (1 or 3 channels) into RGB, ``alpha`` into A."""
    if name.endswith(".Y") or name.endswith(".Z"):
        return {"red": name, "green": name, "blue": name, "alpha": alpha}
    return {"red": f"{name}.R", "green": f"{name}.G", "blue": f"{name}.B", "alpha": alpha}
