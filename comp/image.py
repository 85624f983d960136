"""The value that flows between compositor nodes: the layers of one frame, or of a region of it.

A :class:`Planes` holds, like a Nuke stream, a main layer ``""`` (premultiplied R G B A, (h, w, 4)
float32) and any number of other layers (``diffuse_key`` (h, w, 3), ``shadow_key`` (h, w, 1), ...)
that nodes pass through untouched from their primary input. Arrays are shared, never copied, between
nodes; cached arrays are read-only, so a node that changes pixels always writes a new array.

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
    """Layers of one frame. ``layers[""]``: (h, w, 4) float32 premultiplied RGBA; others (h, w, C)."""

    layers: dict[str, np.ndarray]
    format: tuple[int, int]
    box: Box
    meta: dict = field(default_factory=dict)

    @property
    def rgba(self) -> np.ndarray:
        return self.layers[""]

    @property
    def size(self) -> tuple[int, int]:
        """(h, w) of the arrays."""
        return (self.box[3] - self.box[1], self.box[2] - self.box[0])

    def with_rgba(self, rgba: np.ndarray) -> "Planes":
        """The same stream with a new main layer."""
        return self.with_layers({"": rgba})

    def with_layers(self, new: dict[str, np.ndarray]) -> "Planes":
        layers = dict(self.layers)
        layers.update(new)
        return replace(self, layers=layers)

    def channels(self) -> dict[str, tuple[str, int]]:
        """Channel name (``A``, ``diffuse_key.R``, ``shadow_key.Y``) -> (layer, index)."""
        out = {}
        for layer, a in self.layers.items():
            for i, c in enumerate(channel_names(layer, a.shape[2])):
                out[c] = (layer, i)
        return out

    def channel(self, name: str) -> np.ndarray:
        """One channel as (h, w); raises KeyError listing the channels there are."""
        where = self.channels().get(name)
        if where is None:
            raise KeyError(f"no channel '{name}' (there are: {', '.join(sorted(self.channels()))})")
        layer, i = where
        return self.layers[layer][..., i]

    def nbytes_new(self, inputs) -> int:
        """Bytes of the arrays this stream holds that none of ``inputs`` holds (for the cache bound)."""
        seen = {id(a) for p in inputs if p is not None for a in p.layers.values()}
        return sum(a.nbytes for a in self.layers.values() if id(a) not in seen)


def planes(rgba: np.ndarray, **layers: np.ndarray) -> Planes:
    """A whole-picture stream from arrays: ``rgba`` (h, w, 4) and named layers (h, w, C) or (h, w)."""
    rgba = np.asarray(rgba, np.float32)
    h, w = rgba.shape[:2]
    out = {"": rgba}
    for k, a in layers.items():
        a = np.asarray(a, np.float32)
        out[k] = a[..., None] if a.ndim == 2 else a
    return Planes(out, (w, h), (0, 0, w, h))


def unpremultiply(rgba: np.ndarray) -> np.ndarray:
    """RGB / A where A > 0; where A = 0 the colour is left as it is (as Nuke and Shake do)."""
    out = rgba.copy()
    a = rgba[..., 3:4]
    np.divide(rgba[..., :3], a, out=out[..., :3], where=a > 0)
    return out


def premultiply(rgba: np.ndarray) -> np.ndarray:
    """RGB × A; A unchanged."""
    out = rgba.copy()
    out[..., :3] *= rgba[..., 3:4]
    return out


def luminance(rgb: np.ndarray) -> np.ndarray:
    """Rec.709 / sRGB luminance weights (the renderer's working primaries), (h, w)."""
    return rgb @ np.array([0.2126, 0.7152, 0.0722], np.float32)


def intersect(a: Box, b: Box) -> Box:
    x0, y0 = max(a[0], b[0]), max(a[1], b[1])
    return (x0, y0, max(x0, min(a[2], b[2])), max(y0, min(a[3], b[3])))


def full_box(format: tuple[int, int]) -> Box:
    return (0, 0, format[0], format[1])


def take_box(a: np.ndarray, have: Box, want: Box) -> np.ndarray:
    """The part ``want`` of an array that covers ``have``, zero where ``have`` does not reach."""
    if have == want:
        return a
    inner = intersect(have, want)
    h, w = want[3] - want[1], want[2] - want[0]
    if inner == (want[0], want[1], want[2], want[3]):
        return a[inner[1] - have[1]: inner[3] - have[1], inner[0] - have[0]: inner[2] - have[0]]
    out = np.zeros((h, w) + a.shape[2:], a.dtype)
    if inner[2] > inner[0] and inner[3] > inner[1]:
        out[inner[1] - want[1]: inner[3] - want[1], inner[0] - want[0]: inner[2] - want[0]] = \
            a[inner[1] - have[1]: inner[3] - have[1], inner[0] - have[0]: inner[2] - have[0]]
    return out
