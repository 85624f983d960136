"""The value that flows between compositor nodes: the layers of one frame, or of a region of it.

A :class:`Planes` holds, like a Nuke stream, a main layer ``""`` (premultiplied R G B A) and any
number of other layers (``diffuse_key`` RGB, ``shadow_key`` Y, ...) that nodes pass through untouched
from their primary input. Arrays are shared, never copied, between nodes; cached arrays are
read-only, so a node that changes pixels always writes a new array.

Layout: planar, (C, h, w) float32 per layer, so that a per-channel operation runs over contiguous
memory (4-10× faster in numpy than on interleaved (h, w, C) with broadcasting). The rest of hairpass
uses (h, w, C); :attr:`Planes.rgba` and :meth:`Planes.layer` give those views, :func:`planes` takes them.

Coordinates: row 0 is the top of the picture. ``box = (x0, y0, x1, y1)`` is where the arrays lie in
the whole picture (``format = (width, height)``), both at the evaluation's proxy scale.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from hairpass.exr import channel_names

Box = tuple[int, int, int, int]


@dataclass(frozen=True, eq=False)
class Planes:
    """Layers of one frame. ``layers[""]``: (4, h, w) float32 premultiplied RGBA; others (C, h, w)."""

    layers: dict[str, np.ndarray]
    format: tuple[int, int]
    box: Box
    meta: dict = field(default_factory=dict)

    @property
    def main(self) -> np.ndarray:
        """The main layer, planar (4, h, w)."""
        return self.layers[""]

    @property
    def rgba(self) -> np.ndarray:
        """The main layer as an (h, w, 4) view."""
        return self.layers[""].transpose(1, 2, 0)

    def layer(self, name: str) -> np.ndarray:
        """A layer as an (h, w, C) view."""
        return self.layers[name].transpose(1, 2, 0)

    @property
    def size(self) -> tuple[int, int]:
        """(h, w) of the arrays."""
        return (self.box[3] - self.box[1], self.box[2] - self.box[0])

    def with_main(self, main: np.ndarray) -> "Planes":
        """The same stream with a new main layer (4, h, w)."""
        return self.with_layers({"": main})

    def with_layers(self, new: dict[str, np.ndarray]) -> "Planes":
        layers = dict(self.layers)
        layers.update(new)
        return replace(self, layers=layers)

    def channels(self) -> dict[str, tuple[str, int]]:
        """Channel name (``A``, ``diffuse_key.R``, ``shadow_key.Y``) -> (layer, index)."""
        out = {}
        for layer, a in self.layers.items():
            for i, c in enumerate(channel_names(layer, a.shape[0])):
                out[c] = (layer, i)
        return out

    def channel(self, name: str) -> np.ndarray:
        """One channel as (h, w); raises KeyError listing the channels there are."""
        where = self.channels().get(name)
        if where is None:
            raise KeyError(f"no channel '{name}' (there are: {', '.join(sorted(self.channels()))})")
        layer, i = where
        return self.layers[layer][i]

    def nbytes_new(self, inputs) -> int:
        """Bytes of the arrays this stream holds that none of ``inputs`` holds (for the cache bound)."""
        seen = {id(a) for p in inputs if p is not None for a in p.layers.values()}
        return sum(a.nbytes for a in self.layers.values() if id(a) not in seen)


def planes(rgba: np.ndarray, **layers: np.ndarray) -> Planes:
    """A whole-picture stream from (h, w, 4) RGBA and named (h, w, C) or (h, w) layers."""
    def planar(a):
        a = np.asarray(a, np.float32)
        return np.ascontiguousarray((a[..., None] if a.ndim == 2 else a).transpose(2, 0, 1))

    main = planar(rgba)
    h, w = main.shape[1:]
    out = {"": main}
    out.update({k: planar(a) for k, a in layers.items()})
    return Planes(out, (w, h), (0, 0, w, h))


def unpremultiply(main: np.ndarray) -> np.ndarray:
    """(4, h, w): RGB / A where A > 0; where A = 0 the colour is left as it is (as Nuke and Shake do)."""
    out = np.empty_like(main)
    a = main[3]
    inv = np.divide(1.0, a, out=np.ones_like(a), where=a > 0)
    np.multiply(main[:3], inv, out=out[:3])
    out[3] = a
    return out


def premultiply(main: np.ndarray) -> np.ndarray:
    """(4, h, w): RGB × A; A unchanged."""
    out = np.empty_like(main)
    np.multiply(main[:3], main[3], out=out[:3])
    out[3] = main[3]
    return out


LUMA = np.array([0.2126, 0.7152, 0.0722], np.float32)


def luminance(rgb: np.ndarray) -> np.ndarray:
    """(3, h, w) -> (h, w): Rec.709 / sRGB luminance (the renderer's working primaries)."""
    return LUMA[0] * rgb[0] + LUMA[1] * rgb[1] + LUMA[2] * rgb[2]


def intersect(a: Box, b: Box) -> Box:
    x0, y0 = max(a[0], b[0]), max(a[1], b[1])
    return (x0, y0, max(x0, min(a[2], b[2])), max(y0, min(a[3], b[3])))


def full_box(format: tuple[int, int]) -> Box:
    return (0, 0, format[0], format[1])


def take_box(a: np.ndarray, have: Box, want: Box) -> np.ndarray:
    """The part ``want`` of a (C, h, w) array covering ``have``, zero where ``have`` does not reach."""
    if have == want:
        return a
    inner = intersect(have, want)
    h, w = want[3] - want[1], want[2] - want[0]
    src = a[:, inner[1] - have[1]: inner[3] - have[1], inner[0] - have[0]: inner[2] - have[0]]
    if inner == want:
        return src
    out = np.zeros(a.shape[:1] + (h, w), a.dtype)
    if inner[2] > inner[0] and inner[3] > inner[1]:
        out[:, inner[1] - want[1]: inner[3] - want[1], inner[0] - want[0]: inner[2] - want[0]] = src
    return out


def crop(p: Planes, box: Box) -> Planes:
    """The part ``box`` of a stream (views where the stream covers it, black beyond)."""
    if box == p.box:
        return p
    return replace(p, layers={k: take_box(v, p.box, box) for k, v in p.layers.items()}, box=box)


def join_rows(parts: list[Planes]) -> Planes:
    """Strips of rows, top first, as one stream (the box from the first's top to the last's bottom).

    A layer whose strips are consecutive views of one array (a layer passed through from a Read) is
    given back as a view of that array; the others are joined into a new one.
    """
    first, last = parts[0], parts[-1]
    box = (first.box[0], first.box[1], first.box[2], last.box[3])
    layers = {}
    for k in first.layers:
        strips = [p.layers[k] for p in parts]
        layers[k] = _adjoining(strips)
        if layers[k] is None:
            layers[k] = np.concatenate(strips, axis=1)
    return replace(first, layers=layers, box=box)


def _adjoining(strips: list[np.ndarray]) -> np.ndarray | None:
    """The (C, Σh, w) view that the (C, h_i, w) ``strips`` are consecutive rows of, or None."""
    base = strips[0].base
    s0 = strips[0]
    if base is None or any(a.base is not base or a.strides != s0.strides or a.shape[::2] != s0.shape[::2]
                           for a in strips):
        return None
    at = s0.__array_interface__["data"][0]
    for a in strips:
        if a.__array_interface__["data"][0] != at:
            return None
        at += a.shape[1] * a.strides[1]
    rows = sum(a.shape[1] for a in strips)
    view = np.lib.stride_tricks.as_strided(s0, (s0.shape[0], rows, s0.shape[2]), s0.strides, writeable=False)
    return view
