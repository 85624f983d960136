"""Cem Yuksel's HAIR format (cyHairFile.h): hair strands from other tools, read and written.

Layout (little-endian): ``"HAIR"``, uint32 hair_count, uint32 point_count, uint32 arrays bit field
(1 segments, 2 points, 4 thickness, 8 transparency, 16 colours), uint32 default segments, float default
thickness, float default transparency, float[3] default colour, char[88] info; then, in that order and
only where the bit is set: uint16 segments per hair, float[3] points, float thickness, float
transparency, float[3] colours. A hair with s segments has s+1 points.

A strand is a polyline; hairpass renders cubic Beziers. :func:`to_hairs` turns every segment of a
strand into one Bezier through the same two points with Catmull-Rom tangents, so the curve passes
through every point of the file and is C1 along the strand (the end segments reflect their neighbour).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InputError
from .files import atomic_path, read_input
from .model import COORD_MAX, Hairs

MAGIC = b"HAIR"
HEADER = struct.Struct("<4sIIIIff3f88s")  # 128 bytes
assert HEADER.size == 128

SEGMENTS, POINTS, THICKNESS, TRANSPARENCY, COLOURS = 1, 2, 4, 8, 16


@dataclass(frozen=True)
class HairFile:
    """The content of a HAIR file, arrays as stored (``None`` where the file leaves an array out).

    segments: (S,) uint16 segments per strand, or None (every strand has ``default_segments``)
    points: (P,) x 3 float32 every strand's points, strand after strand; P = sum(segments + 1)
    thickness: (P,) float32 or None; transparency: (P,) float32 or None; colour: (P, 3) float32 or None
    """

    points: np.ndarray
    segments: np.ndarray | None = None
    thickness: np.ndarray | None = None
    transparency: np.ndarray | None = None
    colour: np.ndarray | None = None
    default_segments: int = 0
    default_thickness: float = 1.0
    default_transparency: float = 0.0
    default_colour: tuple = (1.0, 1.0, 1.0)
    info: str = ""
    hair_count: int | None = None  # needed only when ``segments`` is None

    @property
    def n_strands(self) -> int:
        return len(self.segments) if self.segments is not None else int(self.hair_count or 0)

    def strand_segments(self) -> np.ndarray:
        """(S,) int64 segments of every strand (the array or the default)."""
        if self.segments is not None:
            return self.segments.astype(np.int64)
        return np.full(self.n_strands, self.default_segments, np.int64)


def read_file(path) -> HairFile:
    """Read a HAIR file exactly as stored; :class:`InputError` names the file and what is wrong."""
    path = Path(path)
    data = read_input(path, "HAIR file")
    if len(data) < HEADER.size:
        raise InputError(f"{len(data)} bytes: too short for the 128-byte HAIR header", path)
    magic, n_hair, n_point, flags, dseg, dthick, dtrans, r, g, b, info = HEADER.unpack_from(data)
    if magic != MAGIC:
        raise InputError(f"starts with {magic!r}, not b'HAIR': not a Cem Yuksel HAIR file", path)
    if not flags & POINTS:
        raise InputError(f"arrays bit field {flags} has no points array (bit 2): nothing to render", path)
    if flags & ~31:
        raise InputError(f"arrays bit field {flags} has unknown bits (known: 1, 2, 4, 8, 16)", path)
    off = HEADER.size

    def take(dtype, count, what):
        nonlocal off
        size = np.dtype(dtype).itemsize * count
        if off + size > len(data):
            raise InputError(f"file ends inside the {what} array ({len(data)} bytes, {off + size} needed): "
                             "truncated", path)
        a = np.frombuffer(data, dtype, count, off).copy()
        off += size
        return a

    segments = take("<u2", n_hair, "segments") if flags & SEGMENTS else None
    expect = int((segments.astype(np.int64) + 1).sum()) if segments is not None else n_hair * (dseg + 1)
    if expect != n_point:
        raise InputError(f"point count {n_point} but the strands' segments need {expect} points", path)
    points = take("<f4", 3 * n_point, "points").reshape(n_point, 3)
    thickness = take("<f4", n_point, "thickness") if flags & THICKNESS else None
    transparency = take("<f4", n_point, "transparency") if flags & TRANSPARENCY else None
    colour = take("<f4", 3 * n_point, "colours").reshape(n_point, 3) if flags & COLOURS else None
    if off != len(data):
        raise InputError(f"{len(data) - off} bytes left over after the arrays the header declares", path)
    _check_values(path, points, thickness, transparency, colour, dthick, dtrans, (r, g, b))
    return HairFile(points=points.astype(np.float32), segments=segments.astype(np.uint16) if segments is not None else None,
                    thickness=thickness, transparency=transparency, colour=colour, default_segments=dseg,
                    default_thickness=dthick, default_transparency=dtrans, default_colour=(r, g, b),
                    info=info.split(b"\0", 1)[0].decode("latin-1"), hair_count=n_hair)


def _check_values(path, points, thickness, transparency, colour, dthick, dtrans, dcolour):
    """NaN/inf points, negative or non-finite thickness, transparency outside [0, 1] and non-finite or
    negative colours are refused (arrays and the header's defaults), naming the first bad point."""
    def fail(what, i, v, want):
        raise InputError(f"{what}{'' if i is None else f' of point {i}'} is {v}: it must be {want}", path)

    finite = np.isfinite
    far = ~(np.abs(points) <= COORD_MAX).all(axis=1)
    if far.any():
        i = int(np.flatnonzero(far)[0])
        fail("the position", i, points[i].tolist(), f"finite and within ±{COORD_MAX:g}")
    for what, a, d, ok, want in (
            ("the thickness", thickness, dthick, lambda x: finite(x) & (x >= 0), "a finite number >= 0"),
            ("the transparency", transparency, dtrans, lambda x: (x >= 0) & (x <= 1), "in [0, 1]")):
        if a is None:
            if not ok(np.float32(d)):
                fail(f"the default {what[4:]} (header)", None, d, want)
        elif not ok(a).all():
            i = int(np.flatnonzero(~ok(a))[0])
            fail(what, i, float(a[i]), want)
    if colour is None:
        if not (finite(np.float32(dcolour)) & (np.float32(dcolour) >= 0)).all():
            fail("the default colour (header)", None, list(dcolour), "finite and >= 0")
    else:
        bad = ~(finite(colour) & (colour >= 0)).all(axis=1)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            fail("the colour", i, colour[i].tolist(), "finite and >= 0")


def write_file(path, hf: HairFile):
    """Write ``hf`` as a HAIR file, atomically (a reader of the same file gets the same bytes back)."""
    flags = POINTS
    flags |= SEGMENTS if hf.segments is not None else 0
    flags |= THICKNESS if hf.thickness is not None else 0
    flags |= TRANSPARENCY if hf.transparency is not None else 0
    flags |= COLOURS if hf.colour is not None else 0
    n_point = len(hf.points)
    need = int((hf.strand_segments() + 1).sum())
    if need != n_point:
        raise ValueError(f"HairFile: {n_point} points but the segments need {need}")
    info = hf.info.encode("latin-1")[:87]
    parts = [HEADER.pack(MAGIC, hf.n_strands, n_point, flags, int(hf.default_segments),
                         float(hf.default_thickness), float(hf.default_transparency),
                         *map(float, hf.default_colour), info)]
    for a, dtype in ((hf.segments, "<u2"), (hf.points, "<f4"), (hf.thickness, "<f4"),
                     (hf.transparency, "<f4"), (hf.colour, "<f4")):
        if a is not None:
            parts.append(np.ascontiguousarray(a, dtype).tobytes())
    with atomic_path(path) as tmp:
        Path(tmp).write_bytes(b"".join(parts))


def to_hairs(hf: HairFile) -> Hairs:
    """Strands as Bezier curves, one per segment (Catmull-Rom tangents): the curves pass through every point.

    Widths come from thickness, opacity is 1 − transparency, colours as stored; every curve of a strand
    gets the strand's ``rand`` (so shading variation is per strand) and ``triangle_id`` −1.
    """
    seg = hf.strand_segments()
    P = hf.points.astype(np.float32)
    start = np.concatenate([[0], np.cumsum(seg + 1)[:-1]]).astype(np.int64)
    keep = seg >= 1  # a strand of one point has no curve
    strand = np.repeat(np.arange(len(seg)), np.where(keep, seg, 0))
    local = np.arange(len(strand)) - np.repeat(np.cumsum(np.where(keep, seg, 0)) - np.where(keep, seg, 0),
                                               np.where(keep, seg, 0))
    i0 = start[strand] + local  # first point of each segment
    i1 = i0 + 1
    last = start[strand] + seg[strand]
    p0, p1 = P[i0], P[i1]
    # neighbours; at the strand's ends reflect the segment (p_-1 = 2 p0 - p1) so the end tangent is the chord
    pm = np.where((local == 0)[:, None], 2 * p0 - p1, P[np.maximum(i0 - 1, 0)])
    pn = np.where((i1 == last)[:, None], 2 * p1 - p0, P[np.minimum(i1 + 1, len(P) - 1)])
    cv = np.stack([p0, p0 + (p1 - pm) / 6, p1 - (pn - p0) / 6, p1], axis=1).astype(np.float32)

    def per_point(a, default, shape):
        if a is None:
            return np.broadcast_to(np.asarray(default, np.float32), (len(P),) + shape)
        return np.asarray(a, np.float32).reshape((len(P),) + shape)

    thick = per_point(hf.thickness, hf.default_thickness, ())
    opac = 1.0 - per_point(hf.transparency, hf.default_transparency, ())
    col = per_point(hf.colour, hf.default_colour, (3,))
    t = p1 - p0
    n = t / np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-12)
    # a stable per-strand random number (Knuth multiplicative hash of the strand index)
    rand = ((strand.astype(np.uint64) * np.uint64(0x9E3779B97F4A7C15)) >> np.uint64(40)).astype(np.float32) / np.float32(1 << 24)
    return Hairs(P=cv, width=np.stack([thick[i0], thick[i1]], 1).astype(np.float32),
                 colour=np.stack([col[i0], col[i1]], 1).astype(np.float32),
                 opacity=np.clip(np.stack([opac[i0], opac[i1]], 1), 0, 1).astype(np.float32),
                 surface_normal=n.astype(np.float32), surface_uv=np.zeros((len(cv), 2), np.float32),
                 triangle_id=np.full(len(cv), -1, np.int64), rand=rand).validate()


def from_hairs(hairs: Hairs, segments: int = 8, info: str = "hairpass") -> HairFile:
    """Bezier hairs as strands: each curve sampled at ``segments`` + 1 evenly spaced parameters.

    Width, opacity and colour are interpolated linearly from root to tip, as the renderer does.
    """
    if segments < 1:
        raise ValueError("segments must be >= 1")
    t = np.linspace(0, 1, segments + 1, dtype=np.float32)
    b = np.stack([(1 - t) ** 3, 3 * t * (1 - t) ** 2, 3 * t ** 2 * (1 - t), t ** 3], 1)  # (k, 4)
    pts = np.einsum("kc,hcd->hkd", b, hairs.P).reshape(-1, 3)
    lerp = lambda a: (a[:, :1] * (1 - t)[None, :, None] + a[:, 1:] * t[None, :, None])
    width = lerp(hairs.width[..., None]).reshape(-1)
    opacity = lerp(hairs.opacity[..., None]).reshape(-1)
    colour = lerp(hairs.colour).reshape(-1, 3)
    return HairFile(points=pts.astype(np.float32), segments=np.full(len(hairs), segments, np.uint16),
                    thickness=width.astype(np.float32), transparency=(1 - opacity).astype(np.float32),
                    colour=colour.astype(np.float32), default_segments=segments, info=info)


def read(path) -> Hairs:
    """A HAIR file as :class:`~hairpass.model.Hairs` (see :func:`to_hairs`)."""
    return to_hairs(read_file(path))


def write(path, hairs: Hairs, segments: int = 8):
    """Write hairs as a HAIR file (see :func:`from_hairs`)."""
    write_file(path, from_hairs(hairs, segments))
