"""Evaluating a parameter's map at the control-hair roots: constant, texture by UV, or painted per vertex.

Textures: read and bilinearly filtered by :mod:`hairpass.image` (the shading maps' reader and sampler),
UV (0, 0) at the image's bottom-left (OBJ convention), wrapping (UVs outside [0, 1] repeat).
8/16-bit images are sRGB-decoded to linear unless the map says ``linear = true``; float images are
taken as they are.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np

from .. import image
from ..errors import InputError
from ..files import read_input
from ..model import Mesh
from ..npfile import load_npy
from ..numtext import strict_float
from .params import MapSpec

LUMA = np.array([0.2126, 0.7152, 0.0722], np.float32)


@lru_cache(maxsize=16)
def _load_texture(path: str, linear: bool) -> np.ndarray:
    """(H, W, 3) float32 linear RGB, row 0 at v = 0, read-only (shared by every lookup of the file)."""
    rgb = np.ascontiguousarray(image.read(path, srgb=not linear, what="texture")[..., :3])
    rgb.flags.writeable = False
    return rgb


def _value_file(path: Path, n_vertices: int) -> np.ndarray:
    """(V, 3) float32 per-vertex values of a ``.npy`` or a text file (one number or RGB per line), checked."""
    if path.suffix == ".npy":
        a = load_npy(path, "per-vertex value")
        if a.ndim not in (1, 2):
            raise InputError(f"a {a.ndim}-D array {a.shape}: expected one value (or RGB) per skin vertex, "
                             f"{n_vertices} of them (shape ({n_vertices},) or ({n_vertices}, 3))", path)
        with np.errstate(over="ignore", invalid="ignore"):
            a = a.astype(np.float32)
        a = a[:, None] if a.ndim == 1 else a
        first_bad = lambda bad: f"row {int(np.flatnonzero(bad.any(axis=1))[0])}"  # noqa: E731
        line_of = lambda bad: None  # noqa: E731
    else:
        try:
            text = read_input(path, "per-vertex value file").decode("utf-8")
        except UnicodeDecodeError as e:
            raise InputError(f"not UTF-8 text (byte {e.start}): one number (or r g b) per line", path) from None
        rows, lines = [], []
        for lineno, line in enumerate(text.splitlines(), 1):
            s = line.split("#", 1)[0].split()
            if not s:
                continue
            try:
                rows.append([strict_float(t) for t in s])
            except ValueError:
                raise InputError(f"not a number in '{line.strip()[:80]}'", path, lineno) from None
            lines.append(lineno)
            if len(rows[-1]) not in (1, 3) or len(rows[-1]) != len(rows[0]):
                raise InputError(f"expected {len(rows[0]) if len(rows) > 1 else '1 or 3'} values per line, "
                                 f"found {len(rows[-1])}", path, lineno)
        with np.errstate(over="ignore"):
            a = np.asarray(rows, np.float32).reshape(len(rows), len(rows[0]) if rows else 1)
        first_bad = lambda bad: "a value"  # noqa: E731
        line_of = lambda bad: lines[int(np.flatnonzero(bad.any(axis=1))[0])]  # noqa: E731
    if len(a) != n_vertices or a.shape[1] not in (1, 3):
        raise InputError(f"{a.shape} values: expected one value (or RGB) per skin vertex, {n_vertices} of them",
                         path)
    bad = ~np.isfinite(a)
    if bad.any():
        raise InputError(f"{first_bad(bad)} is NaN or infinite (or beyond float32's range): give finite numbers",
                         path, line_of(bad))
    return a if a.shape[1] == 3 else np.repeat(a, 3, axis=1)


def _channel(rgb: np.ndarray, channel: str) -> np.ndarray:
    if channel == "luma":
        return rgb @ LUMA
    return rgb[:, "rgb".index(channel)]


def evaluate(spec: MapSpec, mesh: Mesh, vertex: np.ndarray, uv: np.ndarray, components: int,
             name: str = "") -> np.ndarray:
    """The parameter at each point: (N,) for scalars, (N, 3) for colours. ``vertex``, ``uv``: per point."""
    n = len(vertex)
    value = np.asarray(spec.value, np.float32)
    if spec.constant:
        return np.broadcast_to(value, (n,) if components == 1 else (n, 3)).astype(np.float32)
    if spec.texture is not None:
        rgb = image.sample(_load_texture(str(spec.texture), spec.linear), uv)
    elif spec.vertex_colour:
        if mesh.vertex_colour is None:
            raise InputError(f"{name} is painted from vertex colours, but the skin has none "
                             "(the OBJ's 'v' lines need r g b after x y z)", mesh.path or None)
        rgb = mesh.vertex_colour[vertex]
    else:
        rgb = _value_file(spec.file, len(mesh.P))[vertex]
    if components == 1:
        return (value * _channel(rgb, spec.channel)).astype(np.float32)
    return (value[None, :] * rgb).astype(np.float32)


def check_range(values: np.ndarray, p, spec: MapSpec, mesh: Mesh) -> np.ndarray:
    """``values`` of the mapped parameter ``p`` (a :class:`~hairpass.param.Param`) at the points, refused
    with the map's file when one is not finite or leaves the parameter's range (a map multiplies the value:
    a float texture, a value file or vertex colours may hold anything)."""
    if spec.constant:
        return values
    bad = ~np.isfinite(values)
    if p.lo is not None:
        bad |= values < p.lo
    if p.hi is not None:
        bad |= values > p.hi
    if bad.any():
        source = spec.texture or spec.file or mesh.path or None
        by = "texture" if spec.texture else "value file" if spec.file else "vertex colours"
        i = int(np.flatnonzero(bad.reshape(len(values), -1).any(axis=1))[0])
        v = values.reshape(len(values), -1)[i]
        raise InputError(f"{p.name} mapped by this {by} is {v.tolist()} at point {i}: outside {p.interval()} "
                         f"({p.name} = value x map); give map values that keep it in range", source)
    return values


def comb_map(path: str, uv: np.ndarray) -> np.ndarray:
    """(N, 3) object-space comb directions from an RGB comb map (RGB*2-1, like an object-space normal map)."""
    return image.sample(_load_texture(path, True), uv) * 2.0 - 1.0
