"""Multi-layer float EXR files, named as Nuke and OpenImageIO expect (``diffuse_key.R``).

Written through OpenEXR's official bindings, lossless (ZIP by default; ZIPS, PIZ, RLE, ZSTD or none
allowed; never DWA or B44, which are lossy), to a temporary name then renamed. ZSTD (OpenEXR ≥ 3.4)
reads 2-4× and writes about 1.5× faster than ZIP (bench/bench_comp.py) and makes smaller files, but readers built on an
older OpenEXR (most compositing packages today) cannot open it: it is for files hairpass itself reads
back (the renderer's passes on their way to ``hairpass comp``), never the default. Images in memory are (H, W) or (H, W, C)
float32 arrays with row 0 at the **top** of the picture.

Threads: OpenEXR compresses and decompresses a file's line blocks on its global thread pool. The
Python bindings (3.4-3.5) take ``num_threads`` only for reading; ``File.write`` uses the global pool,
whose size is 0 (everything on the calling thread) unless set, so :func:`write` sets it to
:data:`THREADS` once (``OpenEXR.set_global_thread_count``). On 2 cores that halves a 1080p ZIP write
(bench/bench_exr.py).

ZIP level: ZIP (and ZIPS) files are deflated at level :data:`ZIP_LEVEL` (1), not OpenEXR's default 4:
on the passes (float data, byte-split and delta-predicted by the codec) it takes 17 % less CPU for
files 0.2 % larger, and the file is the same ZIP any reader opens. The bindings have no argument for
it; the library's C API has (``exr_set_default_zip_compression_level``, openexr_base.h), exported by
the bindings' own module, so :func:`write` calls it once through ctypes (where the symbol is missing,
the library's default stays and nothing else changes).

Half: :func:`write` stores the channels named by ``half`` as 16-bit floats (a bool, or layer and
channel names) and says so twice: in the channel list (exrheader prints ``16-bit floating-point``)
and in the header attribute :data:`HALF_ATTR`, the comma-separated half channels. A channel chosen
half whose values do not fit half's range (finite, ``|x| <= 65504``) is written as float32 and the
log says so. Reading always returns float32.
"""

from __future__ import annotations

import ctypes
import functools
import logging
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import OpenEXR

from . import limits, parallel
from .errors import InputError
from .files import atomic_path, input_file

log = logging.getLogger("hairpass.exr")

# OpenEXR's own default is one thread; (de)compressing ZIP scanlines in parallel halves a 1080p read
THREADS = os.cpu_count() or 1

# deflate level of ZIP/ZIPS writes (OpenEXR's default is 4): bench/bench_exr.py, 300k frame, 2 cores:
# CPU 0.80 s against 0.97 s, 51.88 MB against 51.78 MB; levels 2-3 were no faster than 4
ZIP_LEVEL = 1

HALF_ATTR = "hairpassHalfChannels"   # header attribute: the channels stored as HALF, comma-separated
HALF_MAX = 65504.0                   # the largest finite half

LOSSLESS = {"zip": "ZIP_COMPRESSION", "zips": "ZIPS_COMPRESSION", "piz": "PIZ_COMPRESSION",
            "rle": "RLE_COMPRESSION", "zstd": "ZSTD_COMPRESSION", "none": "NO_COMPRESSION"}

# channel suffixes a layer of C components gets
_SUFFIXES = {1: ("Y",), 2: ("X", "Y"), 3: ("R", "G", "B"), 4: ("R", "G", "B", "A")}


def channel_names(layer: str, n: int) -> list[str]:
    """Channel names of a layer with ``n`` components; the beauty layer ("") has no prefix."""
    if layer == "depth" and n == 1:
        return ["depth.Z"]
    suffix = _SUFFIXES.get(n)
    if suffix is None:
        suffix = tuple(str(i) for i in range(n))
    return [f"{layer}.{s}" if layer else s for s in suffix]


@dataclass
class Image:
    """Layers of one frame. ``layers``: name -> (H, W, C) float32; "" is the beauty RGBA.

    ``offset`` (x, y; row 0 at the top) and ``size`` (width, height): where the layers lie in the whole
    picture (the EXR's display window) when they hold only part of it — the renderer's window, 0 outside
    by EXR's convention; size None: the layers are the whole picture.
    """

    layers: dict[str, np.ndarray] = field(default_factory=dict)
    meta: dict = field(default_factory=dict)
    offset: tuple[int, int] = (0, 0)
    size: tuple[int, int] | None = None

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, columns) of the layers."""
        for a in self.layers.values():
            return a.shape[:2]
        return (0, 0)

    def whole(self) -> "Image":
        """This Image with its layers the whole picture (0 round the part they held); itself if they are."""
        h, w = self.shape
        if self.size is None or (self.offset == (0, 0) and tuple(self.size) == (w, h)):
            return self
        (x, y), (W, H) = self.offset, self.size
        layers = {}
        for name, a in self.layers.items():
            full = np.zeros((H, W, *a.shape[2:]), a.dtype)
            full[y:y + h, x:x + w] = a
            layers[name] = full
        return Image(layers, self.meta)


def write(path, layers: dict[str, np.ndarray], meta: dict | None = None, compression: str = "zip",
          half=False, crop=True, offset=(0, 0), size=None) -> list[str]:
    """Write ``layers`` (name -> (H, W) or (H, W, C) float arrays) as one multi-layer EXR, atomically.

    ``crop``: the file's data window is the box of the pixels where any channel is not 0 (the display
    window stays the whole picture), as RenderMan's and Arnold's autocrop write it: the pixels outside
    are 0 by EXR's convention, so nothing is lost, and a frame whose hair and skin fill a third of it is
    written (and read) about three times faster. False: every pixel is stored; a box (y0, y1, x0, x1)
    (:func:`content_box` of these layers, found before): that box.

    ``offset`` (x, y; row 0 at the top) and ``size`` (width, height): the layers are the pixels from
    ``offset`` of a picture of ``size`` (the display window; default the layers' extent from
    ``offset``), 0 elsewhere — :class:`Image`'s fields of the same names; the data window lies within.

    ``half``: which channels to store as 16-bit floats — False (none: float32, the default), True
    (all), or a collection of names, each a layer (``"diffuse_key"``, ``""`` for the beauty) or a
    channel (``"R"``). Never chosen silently: the file's :data:`HALF_ATTR` lists the half channels
    (any such key in ``meta`` is replaced), and a channel whose values exceed half's range stays
    float32 with a warning. Returns the channels written as half.
    """
    if compression not in LOSSLESS:
        raise InputError(f"compression '{compression}' is not lossless; use one of {', '.join(LOSSLESS)}")
    _use_threads(OpenEXR)
    arrays = {}
    shape = None
    for name, a in layers.items():
        a = np.asarray(a)
        if a.ndim == 2:
            a = a[..., None]
        if shape is None:
            shape = a.shape[:2]
        elif a.shape[:2] != shape:
            raise ValueError(f"layer '{name}' is {a.shape[:2]}, the others {shape}")
        arrays[name] = a
    H, W = shape if shape is not None else (1, 1)
    ox, oy = (int(v) for v in offset)
    FW, FH = (int(v) for v in size) if size is not None else (ox + W, oy + H)
    if ox < 0 or oy < 0 or ox + W > FW or oy + H > FH:
        raise ValueError(f"layers of {W}x{H} at ({ox}, {oy}) are not within the {FW}x{FH} picture")
    if isinstance(crop, (bool, np.bool_)):
        y0, y1, x0, x1 = content_box(arrays.values(), H, W) if crop else (0, H, 0, W)
    else:
        y0, y1, x0, x1 = (int(v) for v in crop)
        if not (0 <= y0 < y1 <= H and 0 <= x0 < x1 <= W):
            raise ValueError(f"crop box {tuple(crop)} is not within the {W}x{H} picture")
    channels = {}
    halves: list[str] = []
    too_big: list[str] = []
    for name, planes in _planes(arrays, (y0, y1, x0, x1), H, W).items():
        for cname, plane in zip(channel_names(name, len(planes)), planes):
            if _wants_half(half, name, cname):
                if _fits_half(plane):
                    channels[cname] = plane.astype(np.float16)
                    halves.append(cname)
                    continue
                too_big.append(cname)
            channels[cname] = plane
    if too_big:
        log.warning("%s: %s exceed half's range (|x| > %g or not finite): written as float32", Path(path).name,
                    ", ".join(too_big), HALF_MAX)
    header = {"compression": getattr(OpenEXR, LOSSLESS[compression]), "type": OpenEXR.scanlineimage}
    for k, v in (meta or {}).items():
        if k not in (HALF_ATTR, "dataWindow", "displayWindow"):
            header[k] = _meta_value(v)
    header["displayWindow"] = _box(0, 0, FW, FH)
    header["dataWindow"] = _box(ox + x0, oy + y0, ox + x1, oy + y1)
    if halves:
        header[HALF_ATTR] = ",".join(sorted(halves))
    with atomic_path(path, suffix=".exr") as tmp:
        OpenEXR.File(header, channels, num_threads=THREADS).write(str(tmp))
    return sorted(halves)


def content_box(arrays, H: int, W: int) -> tuple[int, int, int, int]:
    """(y0, y1, x0, x1): the smallest box holding every pixel where any of ``arrays`` ((H, W) or
    (H, W, C)) is not 0 (NaN counts as content); one pixel at the top left where there is none (EXR's
    data window cannot be empty). Layers that are channel views of one (H, W, K) array (a render's)
    are looked at once, through that array; any other layer (a compositor's planar (C, H, W) array
    seen as (H, W, C)) channel by channel, never copied."""
    blocks, loose = {}, []
    for a in arrays:
        a = np.asarray(a)
        b = _pixel_block(a, H, W)
        if b is None:
            loose.append(a)
        else:
            blocks[id(b)] = b
    rows, cols = np.zeros(H, bool), np.zeros(W, bool)
    for b in blocks.values():
        nz = (b != 0).reshape(H, -1)
        rows |= nz.any(1)
        cols |= nz.any(0).reshape(W, -1).any(1)
    if loose:
        seen = np.zeros((H, W), bool)
        for a in loose:
            for i in range(a.shape[2] if a.ndim == 3 else 1):
                seen |= (a[..., i] if a.ndim == 3 else a) != 0
        rows |= seen.any(1)
        cols |= seen.any(0)
    rows, cols = np.flatnonzero(rows), np.flatnonzero(cols)
    if not len(rows):
        return 0, 1, 0, 1
    return int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1


def _pixel_block(a: np.ndarray, H: int, W: int) -> np.ndarray | None:
    """The C-contiguous (H, W, ...) array whose pixel (y, x) holds ``a``'s pixel (y, x) (``a``, or the
    array it is a channel view of), or None."""
    b = a
    while b is not None:
        if isinstance(b, np.ndarray) and b.flags.c_contiguous and b.shape[:2] == (H, W) \
                and b.strides[:2] == a.strides[:2] and b.dtype == a.dtype:
            lead = a.__array_interface__["data"][0] - b.__array_interface__["data"][0]
            if 0 <= lead < (b.strides[1] if b.ndim > 2 else b.itemsize):
                return b
        b = b.base if isinstance(b, np.ndarray) else None
    return None


def _planes(arrays: dict, box, H: int, W: int) -> dict[str, np.ndarray]:
    """Each layer's channels within ``box`` (y0, y1, x0, x1) as a C-contiguous float32 (C, h, w) array
    (what the bindings take: they ignore strides). Layers that are channel views of one pixel block (a
    render's) share one de-interleaved copy of its box, made once; the others get their own."""
    y0, y1, x0, x1 = box
    made: dict[int, np.ndarray] = {}
    out = {}
    for name, a in arrays.items():
        b = _pixel_block(a, H, W)
        if b is None or b.ndim != 3 or b.dtype != np.float32 or a.strides[2] <= 0 or a.strides[2] % b.itemsize:
            out[name] = _deinterleave(a[y0:y1, x0:x1])
            continue
        if id(b) not in made:
            made[id(b)] = _deinterleave(b[y0:y1, x0:x1])
        first = (a.__array_interface__["data"][0] - b.__array_interface__["data"][0]) // b.itemsize
        step = a.strides[2] // b.itemsize
        out[name] = made[id(b)][first:first + step * (a.shape[2] - 1) + 1:step]
    return out


def _deinterleave(v: np.ndarray) -> np.ndarray:
    """(h, w, C) any strides -> C-contiguous float32 (C, h, w), a few rows at a time: each block of rows
    stays in the cache while its C channels are taken out (5x quicker than a channel at a time, each
    pass over the whole array, on the 28 channels of a render's hair), the rows split over the cores
    (:mod:`hairpass.parallel`)."""
    h, w, c = v.shape
    out = np.empty((c, h, w), np.float32)
    rows = max(1, (1 << 20) // max(1, w * c * v.itemsize))

    def part(lo, hi):   # the row blocks of [lo, hi): the halves of a frame on two cores at once
        for r in range(lo, hi, rows):
            out[:, r:min(r + rows, hi)] = v[r:min(r + rows, hi)].transpose(2, 0, 1)
    parallel.map_parts(h, part, min_part=8 * rows)
    return out


def _box(x0: int, y0: int, x1: int, y1: int):
    """An EXR box2i of the pixels [x0, x1) x [y0, y1) (inclusive corners, as the header stores them)."""
    return (np.array([x0, y0], np.int32), np.array([x1 - 1, y1 - 1], np.int32))


def _wants_half(half, layer: str, channel: str) -> bool:
    if isinstance(half, (bool, np.bool_)):
        return bool(half)
    return layer in half or channel in half


def _fits_half(plane: np.ndarray) -> bool:
    if plane.dtype == np.float16:
        return True
    lo, hi = float(plane.min(initial=0.0)), float(plane.max(initial=0.0))
    return -HALF_MAX <= lo and hi <= HALF_MAX   # NaN compares false: stays float


_threads_set = False


def _use_threads(OpenEXR):
    """Size OpenEXR's global thread pool once (File.write ignores its own num_threads), and set the
    ZIP level (:data:`ZIP_LEVEL`)."""
    global _threads_set
    if not _threads_set:
        if hasattr(OpenEXR, "set_global_thread_count") and OpenEXR.global_thread_count() < THREADS:
            OpenEXR.set_global_thread_count(THREADS)
        set_zip_level(ZIP_LEVEL)
        _threads_set = True


@functools.cache
def _core():
    """OpenEXR's C API in the bindings' module (ctypes), or None where it is not exported."""
    try:
        lib = ctypes.CDLL(OpenEXR.__file__)
        for name, arg in (("exr_set_default_zip_compression_level", ctypes.c_int),
                          ("exr_get_default_zip_compression_level", ctypes.POINTER(ctypes.c_int))):
            f = getattr(lib, name)
            f.argtypes, f.restype = [arg], None   # both void (openexr_base.h)
        return lib
    except (OSError, AttributeError, TypeError):
        return None


def set_zip_level(level: int) -> bool:
    """Make ``level`` (1-9; -1 the library's default) the deflate level of every ZIP/ZIPS file this
    process writes from now on; False where the library does not offer it (its default then stays)."""
    lib = _core()
    if lib is None:
        return False
    lib.exr_set_default_zip_compression_level(int(level))
    return True


def zip_level() -> int | None:
    """The deflate level ZIP/ZIPS files are written at now (-1: the library's default), or None where
    the library does not say."""
    lib = _core()
    if lib is None:
        return None
    v = ctypes.c_int(0)
    lib.exr_get_default_zip_compression_level(ctypes.byref(v))
    return v.value


def _meta_value(v):
    if isinstance(v, np.ndarray):
        v = np.ascontiguousarray(v, dtype=np.float32)  # the bindings ignore strides (a transposed view)
        if v.shape == (4, 4):
            return v
        return v.tolist() if v.ndim else float(v)
    if isinstance(v, (bool, np.bool_)):
        return int(v)
    if isinstance(v, (int, float, str, np.floating, np.integer)):
        return v.item() if hasattr(v, "item") else v
    return str(v)


def read(path, layers: list[str] | None = None, planar: bool = False) -> Image:
    """Read an EXR into layers: channels grouped by the prefix before the last dot, each the size of
    the display window (a smaller data window, :func:`write`'s crop, is placed in it with 0 round it).

    ``layers`` restricts to those names ("" is the beauty); ``planar`` stacks each layer (C, H, W)
    instead of (H, W, C) (the compositor's layout). Raises :class:`InputError` naming the file.
    """
    path = input_file(path, "EXR file")
    part = _read_part(path)
    chans = part.channels
    place = _placement(part.header, path)
    groups: dict[str, list[str]] = {}
    for cname in chans:
        layer, _, _ = cname.rpartition(".")
        groups.setdefault(layer, []).append(cname)
    out = {}
    for layer, names in groups.items():
        if layers is not None and layer not in layers:
            continue
        names = _order(layer, names)
        if place is not None:   # a data window within the display window: straight into the layer
            (H, W), dst, src = place
            arr = np.zeros((len(names), H, W) if planar else (H, W, len(names)), np.float32)
            for i, n in enumerate(names):
                (arr[i] if planar else arr[..., i])[dst] = np.asarray(chans[n].pixels, np.float32)[src]
            out[layer] = arr
            continue
        planes = [np.asarray(chans[n].pixels, np.float32) for n in names]
        # one channel: a view, not a copy (a fifth of a render's channels are single)
        out[layer] = (planes[0][None] if planar else planes[0][..., None]) if len(planes) == 1 else \
            np.stack(planes, axis=0 if planar else -1)
    if layers is not None:
        missing = [l for l in layers if l not in out]
        if missing:
            have = ", ".join(sorted(l or "(beauty)" for l in groups))
            raise InputError(f"no layer {', '.join(repr(m) for m in missing)} (it has: {have})", path)
    meta = {k: v for k, v in part.header.items()}
    return Image(out, meta)


def _placement(header: dict, path: Path):
    """Where a channel's data-window pixels go in the display window: ((H, W) of the display window,
    its slices, the data window's slices) of their overlap (0 elsewhere, as EXR's convention has it;
    what lies outside the display window is left out); None where the two windows are the same."""
    (x0, y0), (x1, y1) = (tuple(int(v) for v in c) for c in header["dataWindow"])
    try:
        (X0, Y0), (X1, Y1) = (tuple(int(v) for v in c) for c in header["displayWindow"])
    except Exception:
        return None
    if (x0, y0, x1, y1) == (X0, Y0, X1, Y1):
        return None
    W, H = X1 - X0 + 1, Y1 - Y0 + 1
    if W < 1 or H < 1:
        raise InputError(f"its display window ({X0}, {Y0}) - ({X1}, {Y1}) is empty", path)
    limits.check("pixels", W * H, f"its display window {W}x{H} is", path,
                 fix="check the file (a damaged header can declare any size)")
    ox0, oy0, ox1, oy1 = max(x0, X0), max(y0, Y0), min(x1, X1) + 1, min(y1, Y1) + 1
    if ox0 >= ox1 or oy0 >= oy1:   # no overlap: nothing of the file shows
        ox0 = ox1 = X0
        oy0 = oy1 = Y0
    return ((H, W), (slice(oy0 - Y0, oy1 - Y0), slice(ox0 - X0, ox1 - X0)),
            (slice(oy0 - y0, oy1 - y0), slice(ox0 - x0, ox1 - x0)))


def _read_part(path: Path):
    """The first part of an EXR file, its pixels read, after its header says what they will cost: a data
    window within the pixels limit (a small damaged file can declare any size), channels sampled once a
    pixel; every channel read whole. Anything else is an InputError naming the file."""
    head = _open(path, header_only=True)
    if not head.parts:
        raise InputError("an EXR file without an image part", path)
    h = head.parts[0].header
    try:
        (x0, y0), (x1, y1) = (tuple(int(v) for v in c) for c in h["dataWindow"])
        chans = list(h["channels"])
    except Exception as e:
        raise InputError(f"an EXR header without a usable data window or channel list ({_one_line(e)})",
                         path) from None
    w, hgt = x1 - x0 + 1, y1 - y0 + 1
    if w < 1 or hgt < 1:
        raise InputError(f"its data window ({x0}, {y0}) - ({x1}, {y1}) is empty", path)
    limits.check("pixels", w * hgt, f"its data window {w}x{hgt} is", path,
                 fix="check the file (a damaged header can declare any size)")
    # a render's EXR has ~40 channels: more than 64 pictures' worth of channels counts against the limit
    limits.check("pixels", w * hgt * len(chans) / 64, f"its {len(chans)} channels of {w}x{hgt} count, at 64 "
                 "channels a picture, as", path, fix="check the file, or read fewer channels")
    sub = [c.name for c in chans if getattr(c, "xSampling", 1) != 1 or getattr(c, "ySampling", 1) != 1]
    if sub:
        raise InputError(f"channel {sub[0]} is subsampled: hairpass reads channels with one sample a pixel", path)
    f = _open(path, num_threads=THREADS)
    if not f.parts:
        raise InputError("cannot read its pixels: the file is truncated or damaged", path)
    part = f.parts[0]
    for name, c in part.channels.items():
        px = getattr(c, "pixels", None)
        if px is None or tuple(np.shape(px)) != (hgt, w):
            raise InputError(f"cannot read channel {name}'s pixels whole: the file is truncated or damaged", path)
    return part


def _open(path: Path, **kw):
    """``OpenEXR.File`` of ``path``, channels separate; the library's errors as an InputError."""
    import OpenEXR

    try:
        return OpenEXR.File(str(path), separate_channels=True, **kw)
    except Exception as e:
        raise InputError(f"not a readable EXR file ({_one_line(e)})", path) from None


def _one_line(e) -> str:
    return " ".join(str(e).split())[:200]


def _order(layer: str, names: list[str]) -> list[str]:
    want = ["R", "G", "B", "A", "X", "Y", "Z"]
    key = lambda n: (want.index(n.rpartition(".")[2]) if n.rpartition(".")[2] in want else 99, n)
    return sorted(names, key=key)


def layer_names(path) -> list[str]:
    """The channel names in an EXR file, from its header alone."""
    f = OpenEXR.File(str(path), separate_channels=True, header_only=True)
    return sorted(c.name if hasattr(c, "name") else str(c) for c in f.parts[0].header["channels"])
