"""Cryptomatte: a matte from names, read from a Cryptomatte's rank layers (hairpass.cryptomatte)."""

from __future__ import annotations

import re

import numpy as np

from hairpass import cryptomatte

from ..graph import GraphError, Node, Param, register


def rank_layers(p, layer: str) -> list[np.ndarray]:
    """The stream ``p``'s rank layers of the Cryptomatte ``layer`` (``<layer>00``, ``<layer>01``, …), in
    rank order, (4, h, w) each; empty if it has none."""
    pattern = re.compile(re.escape(layer) + r"\d\d")
    return [p.layers[k] for k in sorted(p.layers) if pattern.fullmatch(k) and p.layers[k].shape[0] == 4]


@register
class Cryptomatte(Node):
    """The matte of the named objects — hair groups (`mane`, `whiskers`) and `skin` — from the rank layers
    of a Cryptomatte 1.2 (`CryptoHair00`, `CryptoHair01`, …: id and coverage pairs): each name's
    coverage summed over every rank that holds its id (MurmurHash3_32 of the name). Over a hairpass render
    the hair groups' mattes add up to the beauty's A. `output`: `alpha` (the input with the matte as its
    alpha), `matte` (the matte in R, G, B and A: to view, or to feed a `mask` input) or `keyed` (the
    input's RGBA × the matte: the picked groom alone, premultiplied). Names the file's manifest lacks are
    an error listing those it has. Other layers pass through unchanged. Read it at full size: a proxy
    resamples the ids, which then match nothing.
    """

    pointwise = True

    params = (
        Param("names", "strs", (), "the objects to pick (hair group names, `skin`)"),
        Param("layer", "str", cryptomatte.HAIR, "the Cryptomatte's name: its rank layers are <layer>00, <layer>01, …"),
        Param("output", "str", "alpha", "`alpha`, `matte` or `keyed` (see above)", choices=("alpha", "matte", "keyed")),
    )

    def ranks(self, p) -> list[np.ndarray]:
        """The stream's rank layers of this Cryptomatte, in rank order (4, h, w) each."""
        found = rank_layers(p, self["layer"])
        if not found:
            have = sorted({re.sub(r"\d\d$", "", k) for k in p.layers if re.search(r"\d\d$", k)})
            raise GraphError(f"{self.where()}no rank layers {self['layer']}00, {self['layer']}01, … in the input "
                             f"(Cryptomattes there: {', '.join(have) or 'none'})")
        return found

    def check_names(self, p) -> None:
        found = cryptomatte.find(p.meta, self["layer"])
        if found is None:
            return   # no manifest (made in memory): any name may be asked for
        missing = [n for n in self["names"] if n not in found[1]]
        if missing:
            raise GraphError(f"{self.where()}names {missing} are not in {self['layer']}'s manifest "
                             f"(it has: {', '.join(sorted(found[1]))})")

    def compute(self, req, inputs):
        p = inputs["in"]
        self.check_names(p)
        m = cryptomatte.matte(self.ranks(p), self["names"], planar=True)
        if self["output"] == "matte":
            out = np.broadcast_to(m, (4,) + m.shape).copy()
        elif self["output"] == "keyed":
            out = p.main * m
        else:
            out = p.main.copy()
            out[3] = m
        return p.with_main(out.astype(np.float32, copy=False))
