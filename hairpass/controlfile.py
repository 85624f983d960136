"""The control-hair file: the XML of DESIGN's contract (thesis table 5.1) and a compact binary form.

``write(path, ch)``: ``.xml`` -> XML, any other suffix (``.hpc``, ``.npz``) -> compact.
``read(path)``: tells the two apart by content (a zip signature, or XML text), not by name.

**XML.** One ``<triangle id density restArea>`` per triangle holding three ``<point>``s in the triangle's
vertex order, with the contract's attributes ``normal uv rootWidth tipWidth rootColour tipColour cvs``
and these extras: ``id`` (the point's index: points shared by triangles are written again each time, as
the thesis' format does, and the reader folds them back into one), ``vertex`` (the skin vertex id),
``opacity`` (root tip), ``param-<name>`` (groom parameters for gerrycurl's parameter-space mode). Guard
hairs follow the triangles in ``<guard><hair cvs width colour opacity normal uv rand/></guard>``.
Floats are written as the shortest text that reads back as the same float32, so XML -> compact -> XML
is exact. The root element carries ``version="1"``, the counts, ``bound`` (the box holding every hair
interpolation can make, for RenderMan's procedural) and free-form ``meta`` attributes.

Reading streams (expat, via defusedxml's SAX reader with DTDs forbidden: no entity is ever declared,
expanded or fetched, so billion-laughs and XXE files are refused before anything is resolved), checks
counts and shapes, rejects NaN/inf and negative widths, densities and areas, and names the line of
every error.

**Compact** (``.hpc``): an uncompressed ``.npz`` (zip of ``.npy``, read with ``allow_pickle=False``)
holding each control hair once and the triangles as indices: ``format`` (``b"hairpass-control 1"``),
``triangle_id (T,) int64``, ``triangles (T, 3) int32``, ``density (T,) f4``, ``rest_area (T,) f4``,
``cvs (N, 4, 3) f4``, ``normal (N, 3) f4``, ``uv (N, 2) f4``, ``root_width (N,) f4``, ``tip_width (N,) f4``,
``root_colour (N, 3) f4``, ``tip_colour (N, 3) f4``, optional ``opacity (N, 2) f4``, ``vertex (N,) int64``,
``param.<name>``, ``guard.<field>`` (the Hairs fields) and ``meta`` (UTF-8 JSON of a str -> str dict).
"""

from __future__ import annotations

import json
import re
import warnings
from dataclasses import replace
from pathlib import Path
from xml.sax import SAXParseException

import numpy as np
from defusedxml.common import DefusedXmlException
from defusedxml.expatreader import DefusedExpatParser

from . import limits
from .errors import InputError
from .files import atomic_path, input_file
from .model import COORD_MAX, ControlHairs, Hairs
from .npfile import load_npz
from .numtext import strict_float, strict_int

FORMAT = b"hairpass-control 1"
VERSION = "1"

# XML point attribute -> (ControlHairs field, values per point, required)
POINT_ATTRS = {
    "normal": ("normal", 3, True), "uv": ("uv", 2, True),
    "rootWidth": ("root_width", 1, True), "tipWidth": ("tip_width", 1, True),
    "rootColour": ("root_colour", 3, True), "tipColour": ("tip_colour", 3, True),
    "opacity": ("opacity", 2, False), "cvs": ("cvs", 12, True),
}
GUARD_ATTRS = {"cvs": ("P", 12), "width": ("width", 2), "colour": ("colour", 6), "opacity": ("opacity", 2),
               "normal": ("surface_normal", 3), "uv": ("surface_uv", 2), "rand": ("rand", 1)}
_ROOT_RESERVED = {"version", "triangles", "points", "bound"}
_NONNEG = {"root_width", "tip_width", "density", "rest_area", "width", "opacity", "root_colour", "tip_colour",
           "colour"}
_UNIT = {"opacity"}   # at most 1 too


# ----------------------------------------------------------------------------------------------- write

def write(path, ch: ControlHairs) -> None:
    """Write ``ch``: XML if ``path`` ends in ``.xml``, else the compact form. Atomic."""
    ch.validate()
    _check_values(ch, str(path))
    if Path(path).suffix.lower() == ".xml":
        write_xml(path, ch)
    else:
        write_compact(path, ch)


def _fmt(a: np.ndarray) -> list[str]:
    """Per row, its float32 values as shortest round-trip text joined by spaces."""
    a = np.asarray(a, np.float32)
    a = a.reshape(len(a), -1)
    # numpy's float32 str is the shortest text that reads back exactly — unless someone switched numpy to
    # its 1.13 print mode (colour-science does so on import), which rounds to 8 significant digits
    with np.printoptions(legacy=False):
        flat = [str(x) for x in a.ravel()]
    k = a.shape[1]
    if k == 1:
        return flat
    return [" ".join(flat[i:i + k]) for i in range(0, len(flat), k)]


def _esc(s: str) -> str:
    return (str(s).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;")
            .replace("\n", "&#10;").replace("\t", "&#9;").replace("\r", "&#13;"))


def _params(ch: ControlHairs) -> dict[str, np.ndarray]:
    out = {}
    for name, v in ch.params.items():
        v = np.asarray(v, np.float32)
        if len(v) != ch.n_points:
            raise ValueError(f"ControlHairs.params[{name!r}]: {len(v)} rows, expected {ch.n_points}")
        out[name] = v.reshape(ch.n_points, -1)
    return out


def xml_text(ch: ControlHairs) -> str:
    """The XML document for ``ch`` as one string."""
    return "".join(_xml_pieces(ch))


def _xml_pieces(ch: ControlHairs):
    """The XML document for ``ch``, a few thousand lines at a time (a file of millions of points is
    written without ever being one string)."""
    cols = {attr: _fmt(getattr(ch, field)) for attr, (field, _, _) in POINT_ATTRS.items()
            if getattr(ch, field) is not None}
    for name, v in _params(ch).items():
        cols[f"param-{name}"] = _fmt(v)
    names = list(cols)
    vert = ch.vertex.tolist() if ch.vertex is not None else None
    pts = []
    for i in range(ch.n_points):
        head = f'    <point id="{i}"' + (f' vertex="{vert[i]}"' if vert is not None else "")
        pts.append(head + "".join(f' {n}="{cols[n][i]}"' for n in names) + "/>\n")
    bound = " ".join(_fmt(ch.bound().reshape(1, 6)))
    meta = "".join(f' {k}="{_esc(v)}"' for k, v in ch.meta.items() if k not in _ROOT_RESERVED)
    yield ('<?xml version="1.0" encoding="UTF-8"?>\n'
           f'<controlHairs version="{VERSION}" triangles="{ch.n_triangles}" points="{ch.n_points}" '
           f'bound="{bound}"{meta}>\n')
    dens, area = _fmt(ch.density), _fmt(ch.rest_area)
    out = []
    for t, (a, b, c), d, r in zip(ch.triangle_id.tolist(), ch.triangles.tolist(), dens, area):
        out.append(f'  <triangle id="{t}" density="{d}" restArea="{r}">\n')
        out += (pts[a], pts[b], pts[c])
        out.append("  </triangle>\n")
        if len(out) > 5000:
            yield "".join(out)
            out = []
    yield "".join(out)
    if ch.guard is not None:
        g = ch.guard
        gcols = {attr: _fmt(getattr(g, field)) for attr, (field, _) in GUARD_ATTRS.items()}
        yield f'  <guard count="{len(g)}">\n'
        yield "".join("    <hair" + "".join(f' {a}="{gcols[a][i]}"' for a in GUARD_ATTRS) + "/>\n"
                      for i in range(len(g)))
        yield "  </guard>\n"
    yield "</controlHairs>\n"


def write_xml(path, ch: ControlHairs) -> None:
    pieces = _xml_pieces(ch)
    first = next(pieces)   # the columns are formatted (and any error raised) before the file is made
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8") as f:
        f.write(first)
        for piece in pieces:
            f.write(piece)


def write_compact(path, ch: ControlHairs) -> None:
    arrays = {"format": np.frombuffer(FORMAT, np.uint8)}
    for f in ("triangle_id", "triangles", "density", "rest_area", "cvs", "normal", "uv", "root_width",
              "tip_width", "root_colour", "tip_colour", "opacity", "vertex"):
        v = getattr(ch, f)
        if v is not None:
            arrays[f] = v
    for name, v in ch.params.items():
        arrays[f"param.{name}"] = np.asarray(v, np.float32)
    if ch.guard is not None:
        for f in ("P", "width", "colour", "opacity", "surface_normal", "surface_uv", "triangle_id", "rand"):
            arrays[f"guard.{f}"] = getattr(ch.guard, f)
    arrays["meta"] = np.frombuffer(json.dumps({str(k): str(v) for k, v in ch.meta.items()}).encode(), np.uint8)
    with atomic_path(path, suffix=".npz") as tmp:
        with open(tmp, "wb") as f:
            np.savez(f, **arrays)


# ------------------------------------------------------------------------------------------------ read

def read(path) -> ControlHairs:
    """Read a control-hair file, XML or compact (told apart by content)."""
    path = input_file(path, "control-hair file")
    try:
        with open(path, "rb") as f:
            head = f.read(4)
    except OSError as e:
        raise InputError(f"cannot read the control-hair file: {e.strerror or e}", path) from None
    if head == b"PK\x03\x04":
        return read_compact(path)
    return read_xml(path)


def read_compact(path) -> ControlHairs:
    d = load_npz(path)
    if d.get("format") is None or d["format"].tobytes() != FORMAT:
        raise InputError("a zip file but not a hairpass compact control-hair file (no 'format' entry "
                         f"{FORMAT.decode()!r})", path)
    try:
        meta = json.loads(d.pop("meta").tobytes().decode()) if "meta" in d else {}
        if not isinstance(meta, dict) or not all(isinstance(k, str) and isinstance(v, str) for k, v in meta.items()):
            raise ValueError("'meta' must be a JSON object of strings")
        params = {k[6:]: d.pop(k) for k in list(d) if k.startswith("param.")}
        guard = {k[6:]: d.pop(k) for k in list(d) if k.startswith("guard.")}
        d.pop("format")
        known = {"triangle_id", "triangles", "density", "rest_area", "cvs", "normal", "uv", "root_width",
                 "tip_width", "root_colour", "tip_colour", "opacity", "vertex"}
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"unknown entries {sorted(unknown)}")
        ch = ControlHairs(**d, params=params, guard=Hairs(**guard).validate() if guard else None, meta=meta)
        ch.validate()
        for name, v in params.items():
            if v.dtype != np.float32 or v.ndim not in (1, 2) or len(v) != ch.n_points:
                raise ValueError(f"param.{name} is {v.dtype} {v.shape}, expected float32 ({ch.n_points},) or "
                                 f"({ch.n_points}, k)")
    except (TypeError, ValueError, KeyError, UnicodeError) as e:
        raise InputError(f"compact control-hair file is malformed: {' '.join(str(e).split())[:300]}", path) from None
    _check_values(ch, path)
    _check_cost(ch, path)
    return replace(ch, path=str(path))


def _check_cost(ch: ControlHairs, path, line_of=None) -> None:
    """Refuse a file whose triangles would grow more hairs than the hairs limit (before any is grown)."""
    e = ch.density.astype(np.float64) * ch.rest_area.astype(np.float64)
    total = float(e.sum()) + (len(ch.guard) if ch.guard is not None else 0)
    most = limits.limit("hairs")
    if most and not total <= most:
        i = int(np.argmax(e)) if len(e) else 0
        worst = (f" (triangle {int(ch.triangle_id[i])}: density {float(ch.density[i]):g} × restArea "
                 f"{float(ch.rest_area[i]):g})") if len(e) else ""
        limits.check("hairs", total, f"would grow{worst}", path, None if line_of is None else line_of(i))


def _check_values(ch: ControlHairs, path, lines=None):
    """NaN/inf anywhere and negative widths/densities/areas/opacities are refused."""
    def fail(name, arr, bad, what):
        i = int(np.flatnonzero(bad.reshape(len(arr), -1).any(axis=1))[0])
        line = None if lines is None else lines.get(name, lambda i: None)(i)
        val = arr.reshape(len(arr), -1)[i]
        raise InputError(f"{name}[{i}] = {val.tolist()}: {what}", path, line)

    fields = ["density", "rest_area", "cvs", "normal", "uv", "root_width", "tip_width", "root_colour",
              "tip_colour", "opacity"]
    for f in fields:
        a = getattr(ch, f)
        if a is None or not len(a):
            continue
        if not np.isfinite(a).all():
            fail(f, a, ~np.isfinite(a), "not a finite number (NaN or inf)")
        if f == "cvs" and not (np.abs(a) <= COORD_MAX).all():
            fail(f, a, ~(np.abs(a) <= COORD_MAX), f"a position beyond ±{COORD_MAX:g}")
        if f in _NONNEG and (a < 0).any():
            fail(f, a, a < 0, "negative: widths, densities, areas, colours and opacities must be >= 0")
        if f in _UNIT and (a > 1).any():
            fail(f, a, a > 1, "over 1: opacities are in [0, 1]")
    for name, a in ch.params.items():
        if len(a) and not np.isfinite(a).all():
            fail(f"param-{name}", a, ~np.isfinite(a), "not a finite number (NaN or inf)")
    if ch.guard is not None:
        for f in ("P", "width", "colour", "opacity", "surface_normal", "surface_uv", "rand"):
            a = getattr(ch.guard, f)
            if len(a) and not np.isfinite(a).all():
                fail(f"guard {f}", a, ~np.isfinite(a), "not a finite number (NaN or inf)")
            if f == "P" and len(a) and not (np.abs(a) <= COORD_MAX).all():
                fail("guard P", a, ~(np.abs(a) <= COORD_MAX), f"a position beyond ±{COORD_MAX:g}")
            if f in _NONNEG and len(a) and (a < 0).any():
                fail(f"guard {f}", a, a < 0, "negative")
            if f in _UNIT and len(a) and (a > 1).any():
                fail(f"guard {f}", a, a > 1, "over 1: opacities are in [0, 1]")
            if f == "rand" and len(a) and not ((a >= 0) & (a <= 1)).all():
                fail("guard rand", a, ~((a >= 0) & (a <= 1)), "not in [0, 1]: a hair's random number")


class _Reader:
    """Raw expat handlers (under defusedxml's guards): collect strings while streaming, convert in bulk at the end."""

    def __init__(self, path):
        self.path = path
        self.parser = None           # the expat parser (for line numbers)
        self.root = None
        self.tri_id, self.tri_dens, self.tri_area, self.tri_line = [], [], [], []
        self.tri_pts: list[int] = []
        self.cur: list[int] | None = None
        self.cur_line = 0
        self.points: dict = {}       # key -> index
        self.pt_vals: list[tuple] = []
        self.pt_line: list[int] = []
        self.pt_vertex: list = []
        self.layout = None           # the attribute names of the first point
        self.guard: list[tuple] | None = None
        self.guard_line: list[int] = []
        self.guard_count = None
        self.stack: list[str] = []
        self.in_point = False
        self.pt_attrs: list[dict] = []

    def err(self, msg, line=None):
        return InputError(msg, self.path, self.parser.CurrentLineNumber if line is None else line)

    def handlers(self):
        """(start, end) expat handlers; the point path is a closure over locals (it runs ~400k times for
        100k triangles: attribute lookups on self would be a third of the read time)."""
        points_get, pt_attrs, other, r = self.points.get, self.pt_attrs, self._other, self

        def start(name, attrs):
            cur = r.cur
            if name == "point" and cur is not None and not r.in_point:
                r.in_point = True
                pid = attrs.get("id")
                i = points_get(pid) if pid is not None else None
                if i is None:
                    i = r._new_point(attrs, pid)
                elif attrs != pt_attrs[i]:  # a point written again must be the same point
                    raise r.err(f"<point id=\"{pid}\"> differs from its first appearance at line {r.pt_line[i]}")
                if len(cur) == 3:
                    raise r.err(f"<triangle id=\"{r.tri_id[-1]}\"> has more than 3 <point>s")
                cur.append(i)
            else:
                other(name, attrs)

        def end(name):
            if r.in_point:
                r.in_point = False
            else:
                r._end(name)

        return start, end

    def _other(self, name, attrs):
        parent = "point" if self.in_point else (self.stack[-1] if self.stack else None)
        if name == "triangle" and parent == "controlHairs":
            try:
                self.tri_id.append(attrs["id"])
                self.tri_dens.append(attrs["density"])
                self.tri_area.append(attrs["restArea"])
            except KeyError as e:
                raise self.err(f"<triangle> lacks the attribute {e} (needs id, density, restArea)") from None
            extra = len(attrs) != 3 and set(attrs) - {"id", "density", "restArea"}   # 3 found: no other
            if extra:
                raise self.err(f"<triangle> has unknown attribute(s) {sorted(extra)}")
            self.cur = []
            self.cur_line = self.parser.CurrentLineNumber
            self.tri_line.append(self.cur_line)
        elif name == "hair" and parent == "guard":
            extra = set(attrs) - set(GUARD_ATTRS)
            missing = set(GUARD_ATTRS) - set(attrs)
            if extra or missing:
                raise self.err(f"<hair> in <guard>: unknown {sorted(extra)}, missing {sorted(missing)}")
            self.guard.append(tuple(attrs[a] for a in GUARD_ATTRS))
            self.guard_line.append(self.parser.CurrentLineNumber)
        elif name == "guard" and parent == "controlHairs":
            if self.guard is not None:
                raise self.err("a second <guard>: guard hairs go in one <guard> element")
            self.guard = []
            self.guard_count = attrs.get("count")
        elif name == "controlHairs" and parent is None and self.root is None:
            if attrs.get("version") != VERSION:
                raise self.err(f"controlHairs version={attrs.get('version')!r}: this reader knows version {VERSION}")
            self.root = dict(attrs)
        else:
            where = f"inside <{parent}>" if parent else "as the root"
            raise self.err(f"unexpected <{name}> {where} (a control-hair file is <controlHairs> of <triangle>s of "
                           "3 <point>s, then an optional <guard>)")
        self.stack.append(name)

    def _end(self, name):
        self.stack.pop()
        if name == "triangle":
            if len(self.cur) != 3:
                raise self.err(f"<triangle id=\"{self.tri_id[-1]}\"> has {len(self.cur)} <point>s, expected 3",
                               self.cur_line)
            self.tri_pts += self.cur
            self.cur = None

    def _new_point(self, attrs, pid) -> int:
        if self.layout is None or len(attrs) != len(self.layout) + (pid is not None) + ("vertex" in attrs) \
                or any(a not in attrs for a in self.layout):
            self._layout(attrs)
        key = pid if pid is not None else tuple(sorted(attrs.items()))
        i = self.points.get(key)
        if i is not None:  # no ids: identical text is the same point
            return i
        i = self.points[key] = len(self.pt_vals)
        self.pt_vals.append(tuple(attrs[a] for a in self.layout))
        self.pt_attrs.append(attrs)
        self.pt_line.append(self.parser.CurrentLineNumber)
        self.pt_vertex.append(attrs.get("vertex"))
        return i

    def _layout(self, attrs):
        names = [a for a in attrs if a not in ("id", "vertex")]
        for a in names:
            if a not in POINT_ATTRS and not a.startswith("param-"):
                raise self.err(f"<point> has unknown attribute '{a}' (known: id, vertex, {', '.join(POINT_ATTRS)}, "
                               "param-<name>)")
        for a, (_, _, req) in POINT_ATTRS.items():
            if req and a not in attrs:
                raise self.err(f"<point> lacks the attribute '{a}'")
        if self.layout is not None and sorted(names) != sorted(self.layout):
            raise self.err(f"<point> has attributes {sorted(names)}, the first point had {sorted(self.layout)}: "
                           "every point needs the same ones")
        if self.layout is None:
            self.layout = names


def _parse_columns(rows: list[tuple], names: list[str], widths: list[int], lines: list[int], path, what,
                   dtype=np.float32) -> list[np.ndarray]:
    """Bulk-convert string columns (numpy's C text parser); on a bad count or token, name the row's line."""
    out = []
    for j, (name, k) in enumerate(zip(names, widths)):
        col = [r[j] for r in rows]
        counts = np.fromiter(map(len, map(str.split, col)), np.int64, len(col))
        if k is None:  # free width (params): the first row decides
            k = int(counts[0]) if len(col) else 1
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # numpy warns (not raises) when text stops parsing
            try:
                a = np.fromstring(" ".join(col), dtype=np.float64, sep=" ") if col else np.zeros(0)
            except (ValueError, DeprecationWarning):
                a = None
        if a is None or a.size != counts.sum():
            for i, s in enumerate(col):
                try:
                    [strict_float(x) for x in s.split()]
                except ValueError:
                    raise InputError(f"{what} {name}=\"{_cut(s)}\": not a number", path, lines[i]) from None
            raise InputError(f"{what} {name}: a value numpy cannot read as a number (write plain decimals)", path,
                             lines[0] if lines else None)
        bad = np.flatnonzero(counts != k)
        if len(bad):
            i = int(bad[0])
            raise InputError(f"{what} {name}=\"{_cut(col[i])}\": {counts[i]} numbers, expected {k}", path, lines[i])
        out.append(a.astype(dtype).reshape(len(col), k))
    return out


def read_xml(path) -> ControlHairs:
    r = _Reader(str(path))

    class Parser(DefusedExpatParser):
        def reset(self):  # keep defusedxml's guards, put our lean handlers on the same expat parser
            super().reset()
            self._parser.StartElementHandler, self._parser.EndElementHandler = r.handlers()
            # a control file's text between elements is only layout: not handed to Python at all (the
            # SAX handler that received it did nothing with it, 3 calls a point)
            self._parser.CharacterDataHandler = None
            r.parser = self._parser

    p = Parser(forbid_dtd=True, forbid_entities=True, forbid_external=True, bufsize=1 << 20)
    try:
        with open(path, "rb") as f:
            p.parse(f)
    except SAXParseException as e:
        raise InputError(f"not well-formed XML: {e.getMessage()} (column {e.getColumnNumber()}); "
                         "is the file truncated?", path, e.getLineNumber()) from None
    except DefusedXmlException as e:
        line = r.parser.CurrentLineNumber if r.parser is not None else None
        raise InputError(f"refused: {type(e).__name__} ({e}); a control-hair file has no DTD and no entities "
                         "(a guard against billion-laughs and external-entity attacks)", path, line) from None
    except (LookupError, UnicodeError, ValueError) as e:   # encoding="bogus" or "utf-16" (expat: "multi-byte
        # encodings are not supported"), or bytes that are not in the encoding
        line = r.parser.CurrentLineNumber if r.parser is not None else None
        raise InputError(f"cannot decode the text ({' '.join(str(e).split())[:200]}); a control-hair file is "
                         "UTF-8 XML", path, line) from None
    except RecursionError:
        raise InputError("nested too deeply", path) from None
    if r.root is None:
        raise InputError("no <controlHairs> root element", path)
    return _assemble(r, path)


def _assemble(r: _Reader, path) -> ControlHairs:
    """The :class:`ControlHairs` of what the reader collected, every value checked (errors with lines)."""
    T, N = len(r.tri_id), len(r.pt_vals)
    for attr, n in (("triangles", T), ("points", N)):
        if attr in r.root and r.root[attr] != str(n):
            raise InputError(f"<controlHairs {attr}=\"{r.root[attr]}\"> but the file holds {n}: truncated or "
                             "edited by hand?", path, 1)
    _order_points(r, N, path)
    layout = r.layout or []
    widths = [POINT_ATTRS[a][1] if a in POINT_ATTRS else None for a in layout]
    cols = dict(zip(layout, _parse_columns(r.pt_vals, layout, widths, r.pt_line, path, "<point>")))
    tid, dens, area = _triangle_columns(r, T, path)
    vertex = _vertex_column(r, N, path)

    def field(attr, shape):
        a = cols.get(attr)
        return None if a is None else np.ascontiguousarray(a.reshape((N,) + shape))

    guard = _guard(r, path)
    params = {a[6:]: np.ascontiguousarray(cols[a].reshape(N) if cols[a].shape[1] == 1 else cols[a])
              for a in layout if a.startswith("param-")}
    ch = ControlHairs(
        triangle_id=tid,
        triangles=np.array(r.tri_pts, dtype=np.int32).reshape(T, 3),
        density=dens.reshape(T), rest_area=area.reshape(T),
        cvs=field("cvs", (4, 3)), normal=field("normal", (3,)), uv=field("uv", (2,)),
        root_width=field("rootWidth", ()), tip_width=field("tipWidth", ()),
        root_colour=field("rootColour", (3,)), tip_colour=field("tipColour", (3,)),
        opacity=field("opacity", (2,)), vertex=vertex, params=params, guard=guard,
        meta={k: v for k, v in r.root.items() if k not in _ROOT_RESERVED},
    )
    if N == 0:
        empty = np.zeros((0,), np.float32)
        ch = ControlHairs(triangle_id=tid, triangles=np.zeros((0, 3), np.int32), density=empty,
                          rest_area=empty, cvs=np.zeros((0, 4, 3), np.float32),
                          normal=np.zeros((0, 3), np.float32), uv=np.zeros((0, 2), np.float32),
                          root_width=empty, tip_width=empty, root_colour=np.zeros((0, 3), np.float32),
                          tip_colour=np.zeros((0, 3), np.float32), guard=guard, meta=ch.meta)
    lines = {"density": lambda i: r.tri_line[i], "rest_area": lambda i: r.tri_line[i]}
    for f in ("cvs", "normal", "uv", "root_width", "tip_width", "root_colour", "tip_colour", "opacity"):
        lines[f] = lambda i: r.pt_line[i]
    for name in params:
        lines[f"param-{name}"] = lambda i: r.pt_line[i]
    for f in ("P", "width", "colour", "opacity", "surface_normal", "surface_uv", "rand"):
        lines[f"guard {f}"] = lambda i: r.guard_line[i]
    _check_values(ch.validate(), path, lines)
    _check_cost(ch, path, lambda i: r.tri_line[i] if i < len(r.tri_line) else None)
    return replace(ch, path=str(path))


def _order_points(r: _Reader, N: int, path) -> None:
    """Where the points have ids, put them (and the triangles' references to them) in id order."""
    if N and all(isinstance(k, str) for k in r.points):  # ids given: the points take their own indices
        ids = _point_ids(r, N, path)
        if not np.array_equal(np.sort(ids), np.arange(N)):
            bad = int(np.flatnonzero(np.sort(ids) != np.arange(N))[0])
            raise InputError(f"point ids must be 0..{N - 1}, each once; id {bad} is missing or out of range",
                             path, r.pt_line[int(np.argsort(ids)[bad])])
        order = np.argsort(ids)
        r.pt_vals = [r.pt_vals[i] for i in order]
        r.pt_line = [r.pt_line[i] for i in order]
        r.pt_vertex = [r.pt_vertex[i] for i in order]
        r.tri_pts = ids[np.asarray(r.tri_pts, np.int64)].tolist()
    elif any(isinstance(k, str) for k in r.points):
        raise InputError("some <point>s have an id and some have none: give every point an id or none", path)


def _point_ids(r: _Reader, N: int, path) -> np.ndarray:
    """The points' ids (int64, in the order the points were first seen, which is their index)."""
    keys = list(r.points)
    ids = _plain_ints(keys)
    if ids is not None:
        return ids
    ids = np.empty(N, np.int64)
    for i, k in enumerate(keys):
        try:
            ids[i] = strict_int(k)
        except (ValueError, OverflowError):
            raise InputError(f"<point id=\"{_cut(k)}\">: not an integer 0..{N - 1}", path, r.pt_line[i]) from None
    return ids


def _triangle_columns(r: _Reader, T: int, path):
    """(ids int64, density, rest area) of the triangles; ids must be integers, each once."""
    tid = _int_column(r.tri_id, r.tri_line, path, "<triangle id")
    dens, area = _parse_columns(list(zip(r.tri_dens, r.tri_area)), ["density", "restArea"], [1, 1],
                                r.tri_line, path, "<triangle>")
    if len(np.unique(tid)) != T:
        dup = tid[np.flatnonzero(np.diff(np.sort(tid)) == 0)[0]]
        raise InputError(f"triangle id {dup} appears twice: ids must be unique", path,
                         r.tri_line[int(np.flatnonzero(tid == dup)[1])])
    return tid, dens, area


# a column of plain decimal integers of at most 18 digits (within int64), one a line: the whole column
# checked by one match, where strict_int took a regex match a value
_INTS = re.compile(r"[-+]?[0-9]{1,18}(?:\n[-+]?[0-9]{1,18})*", re.ASCII)


def _plain_ints(texts: list[str]) -> np.ndarray | None:
    """(n,) int64 of ``texts`` where every one is a plain decimal integer within :data:`_INTS`'s 18
    digits, else None (the caller's per-value path then names the bad one)."""
    if _INTS.fullmatch("\n".join(texts)):
        try:   # a value holding a line break of its own passes the match but not int()
            return np.array(list(map(int, texts)), dtype=np.int64)
        except ValueError:
            pass
    return None


def _int_column(texts: list[str], lines: list[int], path, what: str) -> np.ndarray:
    """(n,) int64 of decimal integer attributes; a bad or out-of-range one named with its line."""
    ints = _plain_ints(texts)
    if ints is not None:
        return ints
    for i, t in enumerate(texts):
        try:
            v = strict_int(t)
        except ValueError:
            raise InputError(f"{what}=\"{_cut(t)}\">: not an integer", path, lines[i]) from None
        if not -2**63 <= v < 2**63:
            raise InputError(f"{what}=\"{_cut(t)}\">: out of the 64-bit integer range", path, lines[i])
    return np.array([int(t) for t in texts], dtype=np.int64)


def _cut(text: str, most: int = 60) -> str:
    """``text`` for a one-line message: line breaks escaped, cut to ``most`` characters."""
    text = str(text).replace("\n", "\\n").replace("\r", "\\r")
    return text if len(text) <= most else text[:most - 3] + "..."


def _vertex_column(r: _Reader, N: int, path) -> np.ndarray | None:
    """The points' skin vertex (int64), or None where no point gives one; all or none must."""
    if N and all(v is not None for v in r.pt_vertex):
        v = _int_column(r.pt_vertex, r.pt_line, path, "<point vertex")
        if (v < 0).any():
            i = int(np.flatnonzero(v < 0)[0])
            raise InputError(f"<point vertex=\"{r.pt_vertex[i]}\">: a skin vertex id is >= 0", path, r.pt_line[i])
        return v
    if any(v is not None for v in r.pt_vertex):
        i = next(i for i, v in enumerate(r.pt_vertex) if v is None)
        raise InputError("this <point> has no vertex attribute while others have one", path, r.pt_line[i])
    return None


def _guard(r: _Reader, path) -> Hairs | None:
    """The ``<guard>`` element's hairs, or None without one."""
    if r.guard is None:
        return None
    G = len(r.guard)
    if r.guard_count is not None and r.guard_count != str(G):
        raise InputError(f"<guard count=\"{r.guard_count}\"> but it holds {G} <hair>s", path)
    gc = _parse_columns(r.guard, list(GUARD_ATTRS), [k for _, k in GUARD_ATTRS.values()], r.guard_line, path,
                        "<hair>")
    g = dict(zip(GUARD_ATTRS, gc))
    return Hairs(P=g["cvs"].reshape(G, 4, 3), width=g["width"], colour=g["colour"].reshape(G, 2, 3),
                 opacity=g["opacity"], surface_normal=g["normal"], surface_uv=g["uv"],
                 triangle_id=np.full(G, -1, np.int64), rand=g["rand"].reshape(G)).validate()


__all__ = ["read", "write", "read_xml", "read_compact", "write_xml", "write_compact", "xml_text"]
