"""RenderMan RIB Curves out (ASCII, RIB's binary encoding, gzip) and back in (thesis §3.2, §4.1).

Hairs are written as cubic Bezier Curves of 4 vertices, in blocks of at most ``block`` curves per
``Curves`` request, so memory stays bounded whatever the hair count::

    Basis "bezier" 3 "bezier" 3
    Curves "cubic" [4 4 ...] "nonperiodic" "P" [...] "width" [...] "Cs" [...] "Os" [...]
           "surface_normal" [...] "surface_u" [...] "surface_v" [...] "hair_rand" [...] "triangle_id" [...]

Class sizes (RI spec 3.2, Curves): one segment per curve, so *varying* = 2 per curve (root, tip:
"width", "Cs", "Os"), *vertex* = 4 ("P"), *uniform* = 1. The skin normal at the root is declared
``uniform normal surface_normal`` — never "N", which would turn camera-facing curves into oriented
ribbons (DESIGN) — and the skin UV as ``uniform float surface_u / surface_v`` (thesis §4.3).

ASCII numbers are float32's shortest round-trip decimal (orjson's formatter, whole arrays at once), so
reading a file back gives exactly the floats that were written. Binary RIB (spec Appendix C) mixes
ASCII requests with encoded float arrays (0310+l: length, then big-endian IEEE floats) and encoded
integers (0203: 4 bytes). Byte 0377 never starts a token: it ends a RunProgram answer.
"""

from __future__ import annotations

import gzip as gzip_mod
import io
import re
import zlib
from pathlib import Path
from typing import BinaryIO, Iterable

import numpy as np
import orjson

from . import limits
from .errors import InputError
from .files import atomic_path, read_input
from .model import Hairs, check_hair_values

BLOCK = 10000
DECLARE = (b'Declare "surface_normal" "uniform normal"\n'
           b'Declare "surface_u" "uniform float"\n'
           b'Declare "surface_v" "uniform float"\n'
           b'Declare "hair_rand" "uniform float"\n'
           b'Declare "triangle_id" "uniform integer"\n')
BASIS = b'Basis "bezier" 3 "bezier" 3\n'
_COMMAS = bytes.maketrans(b",", b" ")
_INT32 = (np.iinfo(np.int32).min, np.iinfo(np.int32).max)


# ---- writing ---------------------------------------------------------------------------------------

def _ascii(a: np.ndarray) -> bytes:
    """A flat array as a RIB array ``[v v v]``: shortest round-trip decimals, formatted in C."""
    return orjson.dumps(np.ascontiguousarray(a).reshape(-1), option=orjson.OPT_SERIALIZE_NUMPY).translate(_COMMAS)


def _binary_floats(a: np.ndarray) -> bytes:
    a = np.ascontiguousarray(a, ">f4").reshape(-1)
    return b"\xcb" + len(a).to_bytes(4, "big") + a.tobytes()


def _binary_ints(a: np.ndarray) -> bytes:
    a = np.asarray(a).reshape(-1)
    if len(a) and (a.min() < _INT32[0] or a.max() > _INT32[1]):
        return _ascii(a.astype(np.int64))
    rec = np.empty((len(a), 5), np.uint8)
    rec[:, 0] = 0x83
    rec[:, 1:] = np.ascontiguousarray(a, ">i4").view(np.uint8).reshape(-1, 4)
    return b"[" + rec.tobytes() + b"]"


def curves(h: Hairs, binary: bool = False) -> bytes:
    """One ``Curves`` request for all of ``h`` (callers keep ``h`` to a block)."""
    n = len(h)
    bad = ~np.isfinite(h.P).all(axis=(1, 2)) | ~np.isfinite(h.width).all(axis=1)
    if bad.any():
        raise InputError(f"hair {int(np.flatnonzero(bad)[0])} has a non-finite point or width; "
                         "check the control hairs for NaN or inf")
    F, I = (_binary_floats, _binary_ints) if binary else (_ascii, _ascii)
    opacity = np.repeat(h.opacity[:, :, None], 3, axis=2)
    parts = [b'Curves "cubic" ', I(np.full(n, 4, np.int32)), b' "nonperiodic"\n "P" ', F(h.P),
             b'\n "width" ', F(h.width), b'\n "Cs" ', F(h.colour), b'\n "Os" ', F(opacity),
             b'\n "surface_normal" ', F(h.surface_normal), b'\n "surface_u" ', F(h.surface_uv[:, 0]),
             b'\n "surface_v" ', F(h.surface_uv[:, 1]), b'\n "hair_rand" ', F(h.rand),
             b'\n "triangle_id" ', I(h.triangle_id), b"\n"]
    return b"".join(parts)


def write_stream(out: BinaryIO, hairs: Hairs | Iterable[Hairs], binary: bool = False,
                 block: int = BLOCK, archive: bool = True) -> int:
    """Write hairs (one Hairs or an iterable of blocks) as an attribute block of Curves; return the count.

    ``archive``: begin with the ``##RenderMan RIB`` header (a file of its own, for ReadArchive); off for
    a RunProgram answer, which is spliced into the renderer's stream.
    """
    if isinstance(hairs, Hairs):
        hairs = [hairs]
    if archive:
        out.write(b"##RenderMan RIB\nversion 3.04\n")
    out.write(b"AttributeBegin\n" + DECLARE + BASIS)
    total = 0
    for part in hairs:
        for s in range(0, len(part), block):
            chunk = part.take(slice(s, s + block))
            out.write(curves(chunk, binary))
            total += len(chunk)
    out.write(b"AttributeEnd\n")
    return total


def write(path, hairs: Hairs | Iterable[Hairs], binary: bool = False, gzip: bool | None = None,
          block: int = BLOCK) -> int:
    """Write a RIB archive (whole or not at all). ``gzip`` None: by the ``.gz`` suffix."""
    path = Path(path)
    if gzip is None:
        gzip = path.suffix == ".gz"
    with atomic_path(path) as tmp, open(tmp, "wb") as raw:
        if gzip:
            with gzip_mod.GzipFile(fileobj=raw, mode="wb", compresslevel=1, mtime=0) as z:
                return write_stream(z, hairs, binary, block)
        return write_stream(raw, hairs, binary, block)


# ---- reading ---------------------------------------------------------------------------------------

# a number starts with a sign, a digit or a point (``Exposure`` is a request, not the number "E")
_TOKEN = re.compile(rb'\s*(?:#[^\n]*\n?\s*)*(?:"((?:[^"\\]|\\.)*)"|(\[)|(\])|'
                    rb'([-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?)(?![A-Za-z0-9_.])|'
                    rb'([A-Za-z_][A-Za-z0-9_]*))')


class _Lexer:
    """Tokens of a RIB stream, ASCII and binary mixed. Arrays come out as numpy arrays."""

    def __init__(self, data: bytes, path):
        self.d = data
        self.i = 0
        self.path = path

    def error(self, msg):
        line = self.d.count(b"\n", 0, self.i) + 1
        raise InputError(msg, self.path, line)

    def _skip_ws(self):
        d, n = self.d, len(self.d)
        while self.i < n:
            c = d[self.i]
            if c in b" \t\r\n":
                self.i += 1
            elif c == 0x23:  # '#'
                j = d.find(b"\n", self.i)
                self.i = n if j < 0 else j + 1
            else:
                return

    def next(self):
        """('req', name) | ('str', s) | ('num', x) | ('arr', ndarray) | ('end', None)."""
        self._skip_ws()
        d, i = self.d, self.i
        if i >= len(d):
            return ("end", None)
        c = d[i]
        if c >= 0x80:
            return self._binary(c)
        if c == 0x5B:  # '['
            return ("arr", self._array())
        m = _TOKEN.match(d, i)
        if not m:
            self.error(f"cannot read RIB at byte {i}: {d[i:i + 20]!r}")
        self.i = m.end()
        if m.group(1) is not None:
            return ("str", m.group(1).decode("latin-1"))
        if m.group(4) is not None:
            return ("num", float(m.group(4)))
        if m.group(5) is not None:
            return ("req", m.group(5).decode())
        self.error("unexpected ']'")

    def _need(self, n: int, what: str):
        """The stream must hold ``n`` more bytes after the current token's first byte."""
        if self.i + 1 + n > len(self.d):
            self.error(f"the file ends inside a binary {what} ({len(self.d) - self.i - 1} of {n} bytes): truncated")

    def _binary(self, c):
        d, i = self.d, self.i
        if 0x80 <= c <= 0x83:
            w = c - 0x80 + 1
            self._need(w, "integer")
            self.i = i + 1 + w
            return ("num", float(int.from_bytes(d[i + 1:i + 1 + w], "big", signed=True)))
        if 0x90 <= c <= 0x9F:
            n = c - 0x90
            self._need(n, "string")
            self.i = i + 1 + n
            return ("str", d[i + 1:i + 1 + n].decode("latin-1"))
        if 0xA0 <= c <= 0xA3:
            w = c - 0xA0 + 1
            self._need(w, "string length")
            n = int.from_bytes(d[i + 1:i + 1 + w], "big")
            self._need(w + n, "string")
            self.i = i + 1 + w + n
            return ("str", d[i + 1 + w:self.i].decode("latin-1"))
        if c == 0xA4:
            self._need(4, "float")
            self.i = i + 5
            return ("num", float(np.frombuffer(d, ">f4", 1, i + 1)[0]))
        if c == 0xA5:
            self._need(8, "double")
            self.i = i + 9
            return ("num", float(np.frombuffer(d, ">f8", 1, i + 1)[0]))
        if 0xC8 <= c <= 0xCB:
            w = c - 0xC8 + 1
            self._need(w, "float array length")
            n = int.from_bytes(d[i + 1:i + 1 + w], "big")
            self._need(w + 4 * n, f"array of {n} floats")
            start = i + 1 + w
            self.i = start + 4 * n
            return ("arr", np.frombuffer(d, ">f4", n, start).astype(np.float32))
        self.error(f"binary RIB token 0x{c:02x} is not supported (only encoded numbers, strings and "
                   "float arrays; requests must be ASCII)")

    def _array(self):
        d = self.d
        start = self.i + 1
        self.i = start
        self._skip_ws()
        if self.i < len(d) and d[self.i] == 0x83:  # our encoded int32 run
            j = self.i
            k = j
            while k < len(d) and d[k] == 0x83:
                k += 5
            if k > len(d):
                self.error("the file ends inside a binary integer array: truncated")
            rec = np.frombuffer(d, np.uint8, k - j, j).reshape(-1, 5)
            self.i = k
            self._skip_ws()
            if self.i >= len(d) or d[self.i] != 0x5D:
                self.error("unterminated binary integer array")
            self.i += 1
            return np.ascontiguousarray(rec[:, 1:]).view(">i4").reshape(-1).astype(np.int64)
        end = d.find(b"]", start)
        if end < 0:
            self.error("unterminated array '['")
        body = d[start:end]
        self.i = end + 1
        if b'"' in body:
            return [s.decode("latin-1") for s in re.findall(rb'"([^"]*)"', body)]
        words = body.split()
        if not words:
            return np.zeros(0, np.float64)
        if not all(_NUMBER.fullmatch(w) for w in words):
            bad = next(w for w in words if not _NUMBER.fullmatch(w))
            self.error(f"an array holds {bad[:40].decode('latin-1')!r}, which is not a number")
        return np.array(words, dtype=np.float64)


_NUMBER = re.compile(rb"[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?")


def _declared_name(token: str) -> str:
    return token.split()[-1] if " " in token.strip() else token


def parse(data: bytes, path="<rib>") -> Hairs:
    """Every 4-vertex cubic Bezier ``Curves`` of a RIB stream (ASCII or binary, not gzipped) → Hairs."""
    lex = _Lexer(data, path)
    basis = ("bezier", "bezier")
    parts: list[Hairs] = []
    total = 0
    tok = lex.next()
    while tok[0] != "end":
        kind, val = tok
        if kind == "req" and val == "Basis":
            args = [lex.next() for _ in range(4)]
            basis = (str(args[0][1]), str(args[2][1]))
            tok = lex.next()
            continue
        if kind == "req" and val == "Curves":
            ctype, nv, wrap = lex.next(), lex.next(), lex.next()
            if ctype != ("str", "cubic") or nv[0] != "arr" or wrap[0] != "str":
                lex.error('expected Curves "cubic" [nvertices] "nonperiodic" ...')
            if basis[1] != "bezier":
                lex.error(f'Curves with basis "{basis[1]}": only "bezier" is read')
            nvert = nv[1]
            if not isinstance(nvert, np.ndarray) or (len(nvert) and (nvert != 4).any()):
                lex.error("only Curves of 4 vertices (one cubic Bezier segment) are read")
            nvert = nvert.astype(np.int64)
            total += len(nvert)
            limits.check("hairs", total, "holds", lex.path, fix="split the hair into several files")
            params = {}
            tok = lex.next()
            while tok[0] == "str":
                name = _declared_name(tok[1])
                value = lex.next()
                if value[0] == "num":
                    value = ("arr", np.array([value[1]]))
                if value[0] != "arr":
                    lex.error(f'parameter "{name}" has no value array')
                if not isinstance(value[1], np.ndarray) and name in _NUMERIC:
                    lex.error(f'parameter "{name}" holds strings; it takes numbers')
                params[name] = np.asarray(value[1])
                tok = lex.next()
            parts.append(_hairs_from(params, len(nvert), lex))
            continue
        tok = lex.next()
    return Hairs.concat(parts) if parts else Hairs.empty()


_NUMERIC = {"P", "width", "constantwidth", "Cs", "Os", "surface_normal", "surface_u", "surface_v", "hair_rand",
            "triangle_id"}


def _hairs_from(p: dict, n: int, lex) -> Hairs:
    def get(name, per, shape):
        a = p.get(name)
        if a is None:
            return None
        if a.size == 1 and per != 1:
            a = np.repeat(a, n * per)
        if a.size != n * per * int(np.prod(shape)):
            lex.error(f'"{name}" has {a.size} values; {n} curves need {n * per * int(np.prod(shape))}')
        return a.reshape((n,) + ((per,) if per > 1 else ()) + shape)

    P = get("P", 4, (3,))
    if P is None:
        lex.error('Curves without "P"')
    width = get("width", 2, ())
    if width is None and "constantwidth" in p:
        cw = p["constantwidth"].reshape(-1)
        if cw.size != 1:
            lex.error(f'"constantwidth" has {cw.size} values; it takes one')
        width = np.full((n, 2), float(cw[0]))
    cs = get("Cs", 2, (3,))
    os_ = get("Os", 2, (3,))
    u, v = get("surface_u", 1, ()), get("surface_v", 1, ())
    uv = np.stack([u, v], axis=1) if u is not None and v is not None else None
    tid = get("triangle_id", 1, ())
    if tid is not None and not (np.isfinite(tid).all() and (np.abs(tid) < 2**62).all() and (tid == np.round(tid)).all()):
        lex.error('"triangle_id" holds a value that is not an integer')
    if os_ is not None and not (os_ == os_[:, :, :1]).all():
        lex.error('"Os" differs between R, G and B: hair opacity is one number per vertex (R = G = B)')
    with np.errstate(over="ignore", invalid="ignore"):
        h = Hairs.from_arrays(P, width=width, colour=cs, opacity=None if os_ is None else os_[:, :, 0],
                              surface_normal=get("surface_normal", 1, (3,)), surface_uv=uv,
                              triangle_id=None if tid is None else np.asarray(tid).astype(np.int64),
                              rand=get("hair_rand", 1, ()))
    try:
        return check_hair_values(h, lex.path, "curve")
    except InputError as e:
        lex.error(e.message)


def read_curves(path) -> Hairs:
    """Read the hair Curves of a RIB archive (ASCII, binary or gzipped, by content)."""
    path = Path(path)
    data = read_input(path, "RIB file")
    if data[:2] == b"\x1f\x8b":
        data = _gunzip(data, path)
    return parse(data, path)


def _gunzip(data: bytes, path) -> bytes:
    """A gzip stream (members one after another) unpacked, within the ``unpacked`` limit."""
    most = limits.limit("unpacked") or float("inf")
    out, pos = [], 0
    size = 0
    try:
        while pos < len(data):
            d = zlib.decompressobj(wbits=31)
            chunk = d.decompress(data[pos:], int(min(most - size + 1, 2**31 - 1)))
            size += len(chunk)
            out.append(chunk)
            if size > most:
                limits.check("unpacked", size, "unpacks to more than", path, fix="check the file")
            if not d.eof:
                raise InputError("the gzip stream ends early: truncated", path)
            pos = len(data) - len(d.unused_data)
            if d.unused_data and d.unused_data[:2] != b"\x1f\x8b":
                break   # trailing bytes after the last member (gzip itself ignores them too)
    except zlib.error as e:
        raise InputError(f"broken gzip stream ({e})", path) from None
    return b"".join(out)


def to_bytes(hairs: Hairs, binary: bool = False, block: int = BLOCK, archive: bool = False) -> bytes:
    buf = io.BytesIO()
    write_stream(buf, hairs, binary, block, archive)
    return buf.getvalue()
