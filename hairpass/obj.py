"""Wavefront OBJ skins: read into a ``Mesh``, write one back.

What real files carry and this reader takes: ``v x y z [r g b]`` (a vertex colour after the position,
as MeshLab writes), ``vt u v [w]``, ``vn`` (not necessarily unit length: normalised here), faces with
``v``, ``v/vt``, ``v//vn``, ``v/vt/vn`` corners, negative (relative) indices, polygons (fan-triangulated
in file order, as the thesis' triangulate node did), and ``o g s mtllib usemtl l p`` (accepted, ignored).

Vertex ids stay exactly as in the file: the point id ``p`` (0-based order of the ``v`` lines) seeds the
groom's randomness, so nothing is welded, sorted or dropped. UVs are per face corner (seams: more ``vt``
than ``v``). ``vn`` are gathered per vertex: a vertex's normal is the normalised sum of the unit ``vn``
its corners name; vertices no ``vn`` reaches get the area-weighted face normal.

Errors name the file, the line and what was expected.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from .errors import InputError
from .files import atomic_path, read_input
from .model import COORD_MAX, Mesh
from .numtext import FLOAT, strict_float, strict_int
from .param import FLOAT_MAX

_IGNORED = {"o", "g", "s", "mtllib", "usemtl", "l", "p", "cstype", "deg", "vp", "#"}


def _floats(parts, lo, hi, path, lineno, what):
    """The numbers of one statement: plain decimals, finite and within float32's range (a skin's
    positions, UVs, normals and colours are float32 from here on)."""
    if not lo <= len(parts) <= hi:
        want = f"{lo}" if lo == hi else f"{lo} to {hi}"
        raise InputError(f"'{what}' needs {want} numbers, found {len(parts)}", path, lineno)
    try:
        vals = [strict_float(x) for x in parts]
    except ValueError:
        raise InputError(f"'{what}': not a number in '{_cut(' '.join(parts))}'", path, lineno) from None
    most = COORD_MAX if what == "v" else FLOAT_MAX
    for x, text in zip(vals, parts):
        if not abs(x) <= most:
            why = "NaN" if x != x else "infinite or beyond float32" if not abs(x) <= FLOAT_MAX else f"beyond ±{most:g}"
            raise InputError(f"'{what}': {_cut(text)} is {why}: every coordinate must be a finite number"
                             + (f" within ±{most:g}" if what == "v" else ""), path, lineno)
    return vals


def _cut(text: str, most: int = 60) -> str:
    """``text`` for a one-line message: line breaks escaped, cut to ``most`` characters."""
    text = str(text).replace("\r", "\\r")
    return text if len(text) <= most else text[:most - 3] + "..."


def face_normals(P: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(T, 3) float64 cross products (P1 - P0) x (P2 - P0): direction = normal, length = 2 x area."""
    P = P.astype(np.float64)
    a, b, c = P[triangles[:, 0]], P[triangles[:, 1]], P[triangles[:, 2]]
    return np.cross(b - a, c - a)


def vertex_normals(P: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(V, 3) float32 area-weighted unit vertex normals (zero for a vertex no triangle uses)."""
    fn = face_normals(P, triangles)
    n = np.zeros((len(P), 3), np.float64)
    for k in range(3):
        np.add.at(n, triangles[:, k], fn)
    return _unit(n).astype(np.float32)


def _unit(v: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(length > 0, v / np.where(length > 0, length, 1), 0)


def read(path) -> Mesh:
    """Read an OBJ skin. Vertex order, UV seams and polygon order are kept as in the file.

    The usual file (``v x y z``, ``vt u v``, ``vn``, triangles with one corner form and positive
    indices) is read by :func:`_read_plain`, whole blocks at a time; anything else — and anything wrong
    — by the statement-by-statement reader, which makes every error message."""
    path = Path(path)
    text = read_input(path, "OBJ file").decode("utf-8", errors="replace")
    mesh = _read_plain(text, path)
    return mesh if mesh is not None else _read_statements(text, path)


def _read_statements(text: str, path: Path) -> Mesh:
    """Every statement in turn: any file :func:`read` takes, and the messages naming the line."""
    P, C, VT, VN = [], [], [], []
    corners: list[tuple[int, int, int]] = []  # (v, vt, vn) 0-based, -1 = absent
    tris: list[tuple[int, int, int]] = []      # indices into corners
    face_of: list[int] = []
    n_faces = 0
    for lineno, line in enumerate(text.split("\n"), 1):   # lines as editors count them
        parts = line.split()
        if not parts:
            continue
        key = parts[0]
        if key == "v":
            vals = _floats(parts[1:], 3, 7, path, lineno, "v")
            if len(vals) == 6:
                C.append(vals[3:])
            elif len(vals) not in (3, 4):
                raise InputError(f"'v' takes x y z [w] or x y z r g b, found {len(vals)} numbers",
                                 path, lineno)
            elif C:
                raise InputError("a 'v' without a colour after others with one: colour every vertex or none",
                                 path, lineno)
            P.append(vals[:3])
            if C and len(C) != len(P):
                raise InputError("a 'v' with a colour after others without one: colour every vertex or none",
                                 path, lineno)
        elif key == "vt":
            VT.append(_floats(parts[1:], 1, 3, path, lineno, "vt")[:2] + ([0.0] if len(parts) == 2 else []))
        elif key == "vn":
            VN.append(_floats(parts[1:], 3, 3, path, lineno, "vn"))
        elif key == "f":
            if len(parts) < 4:
                raise InputError(f"a face needs at least 3 corners, found {len(parts) - 1}", path, lineno)
            first = len(corners)
            for tok in parts[1:]:
                corners.append(_corner(tok, len(P), len(VT), len(VN), path, lineno))
            for k in range(1, len(parts) - 2):  # fan: (0, k, k+1)
                tris.append((first, first + k, first + k + 1))
                face_of.append(n_faces)
            n_faces += 1
        elif key in _IGNORED or key.startswith("#"):
            continue
        else:
            raise InputError(f"unknown OBJ statement '{_cut(key)}' (expected v, vt, vn, f, o, g, s, mtllib, "
                             "usemtl)", path, lineno)
    if not P:
        raise InputError("no vertices ('v' lines): is this an OBJ file?", path)
    if not tris:
        raise InputError("no faces ('f' lines): a skin needs triangles or polygons", path)
    return _mesh(path, np.asarray(P, np.float32), np.asarray(C, np.float32) if C else None,
                 np.asarray(VT, np.float32).reshape(-1, 2) if VT else None,
                 np.asarray(VN, np.float64) if VN else None, np.asarray(corners, np.int64),
                 np.asarray(tris, np.int64), np.asarray(face_of, np.int32))


# _read_plain: the corner forms it takes (one for the whole file), as a pattern and the fields present
_CORNER_FORMS = {1: (r"[0-9]+", (0,)), 2: (r"[0-9]+/[0-9]+", (0, 1)), 3: (r"[0-9]+/[0-9]+/[0-9]+", (0, 1, 2)),
                 -2: (r"[0-9]+//[0-9]+", (0, 2))}
_NUMBERS = re.compile(rf"(?:{FLOAT.pattern})(?: (?:{FLOAT.pattern}))*", re.IGNORECASE | re.ASCII)


def _read_plain(text: str, path: Path) -> Mesh | None:
    """The usual OBJ, read block by block: ``v`` with 3 numbers (or 6, a colour, on every one), ``vt`` with
    2, ``vn`` with 3, faces all
    triangles whose corners share one form (``v``, ``v/vt``, ``v//vn``, ``v/vt/vn``) with positive
    indices to elements already read, and the statements :func:`read` ignores. The same checks as the
    statement reader (plain decimals, finite, within range, indices in range); None where the file is
    anything else or anything fails, and the statement reader then reads it (and names the fault)."""
    blocks: dict[str, list[str]] = {"v": [], "vt": [], "vn": [], "f": []}
    seen = []   # per face: (v, vt, vn) read before it
    for line in text.split("\n"):
        parts = line.split(None, 1)
        if not parts:
            continue
        key = parts[0]
        block = blocks.get(key)
        if block is not None:
            block.append(parts[1] if len(parts) > 1 else "")
            if key == "f":
                seen.append((len(blocks["v"]), len(blocks["vt"]), len(blocks["vn"])))
        elif key not in _IGNORED and not key.startswith("#"):
            return None
    if not blocks["v"] or not blocks["f"]:
        return None
    numbers = {}
    for key, n, most in (("v", 3, COORD_MAX), ("vt", 2, FLOAT_MAX), ("vn", 3, FLOAT_MAX)):
        rows = [b.split() for b in blocks[key]]
        if key == "v" and len(rows[0]) == 6:   # every vertex coloured (MeshLab's x y z r g b), or none
            n = 6
        if any(len(r) != n for r in rows):
            return None
        flat = " ".join(" ".join(r) for r in rows)
        if rows and not _NUMBERS.fullmatch(flat):
            return None
        try:
            a = np.array(flat.split(), np.float64).reshape(-1, n) if rows else np.zeros((0, n))
        except ValueError:   # a spelling numpy parses otherwise than Python ("infinity"): the statements
            return None
        if not np.all(np.abs(a) <= most):   # NaN fails too
            return None
        numbers[key] = a
    faces = [b.split() for b in blocks["f"]]
    if any(len(f) != 3 for f in faces):
        return None
    first = faces[0][0]
    form = -2 if "//" in first else first.count("/") + 1
    if form not in _CORNER_FORMS:
        return None
    pattern, fields = _CORNER_FORMS[form]
    flat = " ".join(" ".join(f) for f in faces)
    if not re.fullmatch(rf"{pattern}(?: {pattern})*", flat, re.ASCII):
        return None
    idx = np.array(re.split(r"[ /]+", flat), np.int64).reshape(-1, len(fields))
    limit = np.repeat(np.asarray(seen, np.int64)[:, list(fields)], 3, axis=0)
    if not np.all((idx >= 1) & (idx <= limit)):
        return None
    corners = np.full((len(idx), 3), -1, np.int64)
    corners[:, list(fields)] = idx - 1
    F = len(faces)
    v = numbers["v"].astype(np.float32)
    return _mesh(path, np.ascontiguousarray(v[:, :3]), np.ascontiguousarray(v[:, 3:]) if v.shape[1] == 6 else None,
                 numbers["vt"].astype(np.float32) if len(numbers["vt"]) else None,
                 numbers["vn"] if len(numbers["vn"]) else None, corners,
                 np.arange(3 * F, dtype=np.int64).reshape(F, 3), np.arange(F, dtype=np.int32))


def _mesh(path: Path, Pa: np.ndarray, C, VT, VN, corners_a: np.ndarray, tri_c: np.ndarray,
          face_of: np.ndarray) -> Mesh:
    """The Mesh of what a reader gathered: vertices (V, 3) float32, colours or None, ``vt`` (T, 2) or
    None, ``vn`` (N, 3) or None, corners (v, vt, vn) 0-based (-1: absent), triangles as corner triples,
    each triangle's face."""
    triangles = corners_a[tri_c, 0].astype(np.int32)
    uv = np.zeros((len(triangles), 3, 2), np.float32)
    if VT is not None:
        vt = np.asarray(VT, np.float32)[:, :2]
        ci = corners_a[tri_c, 1]
        uv = np.where((ci >= 0)[..., None], vt[np.maximum(ci, 0)], 0).astype(np.float32)
    N = vertex_normals(Pa, triangles)
    if VN is not None:
        vn = _unit(np.asarray(VN, np.float64))
        has = corners_a[:, 2] >= 0
        acc = np.zeros((len(Pa), 3), np.float64)
        np.add.at(acc, corners_a[has, 0], vn[corners_a[has, 2]])
        ok = np.linalg.norm(acc, axis=1) > 1e-12
        N[ok] = _unit(acc[ok]).astype(np.float32)
    return Mesh(P=Pa, N=N, triangles=triangles, uv=uv, vertex_colour=C,
                face=np.asarray(face_of, np.int32), path=str(path)).validate()


def check_pose(rest: Mesh, pose: Mesh) -> None:
    """Refuse a pose that is not the rest model deformed (same vertices in the same order, same faces),
    naming the pose's file: a frame truncated or re-exported must not be groomed or rendered."""
    if not rest.same_topology(pose):
        raise InputError(
            f"topology mismatch: this frame has {len(pose.P)} vertices and {len(pose.triangles)} triangles, the "
            f"rest pose '{rest.path or '<rest>'}' has {len(rest.P)} and {len(rest.triangles)} (or other faces): "
            "a frame must be the rest model deformed, same vertices in the same order (truncated or "
            "re-exported?)", pose.path or None)


def _corner(tok, nv, nvt, nvn, path, lineno):
    fields = tok.split("/")
    if len(fields) > 3 or not fields[0]:
        raise InputError(f"bad face corner '{_cut(tok)}': expected v, v/vt, v//vn or v/vt/vn", path, lineno)
    out = []
    for f, n, what in zip(fields + ["", ""], (nv, nvt, nvn), ("v", "vt", "vn")):
        if f == "":
            out.append(-1)
            continue
        try:
            i = strict_int(f)
        except ValueError:
            raise InputError(f"bad face corner '{_cut(tok)}': '{_cut(f)}' is not an integer index", path,
                             lineno) from None
        j = i - 1 if i > 0 else n + i  # negative: relative to the elements read so far
        if i == 0 or not 0 <= j < n:
            raise InputError(f"face corner '{_cut(tok)}': {what} index {_cut(str(i))} is out of range (1..{n} "
                             f"or -1..-{n} so far)", path, lineno)
        out.append(j)
    return tuple(out[:3])


def write(path, mesh: Mesh) -> None:
    """Write ``mesh`` as OBJ: every vertex (with its colour if any), per-corner UVs, unit normals,
    faces ``v/vt/vn`` with ``vn`` = the vertex's index. Reading it back gives the same mesh."""
    mesh.validate()
    uv = mesh.uv.reshape(-1, 2)
    uniq, inv = np.unique(uv, axis=0, return_inverse=True)
    inv = inv.reshape(-1, 3) + 1
    tri = mesh.triangles.astype(np.int64) + 1
    lines = ["# hairpass OBJ", f"# {len(mesh.P)} vertices, {len(mesh.triangles)} triangles"]
    if mesh.vertex_colour is not None:
        lines += [f"v {p[0]!r} {p[1]!r} {p[2]!r} {c[0]!r} {c[1]!r} {c[2]!r}"
                  for p, c in zip(mesh.P.tolist(), mesh.vertex_colour.tolist())]
    else:
        lines += [f"v {p[0]!r} {p[1]!r} {p[2]!r}" for p in mesh.P.tolist()]
    lines += [f"vt {t[0]!r} {t[1]!r}" for t in uniq.tolist()]
    lines += [f"vn {n[0]!r} {n[1]!r} {n[2]!r}" for n in mesh.N.tolist()]
    lines += [f"f {a}/{ta}/{a} {b}/{tb}/{b} {c}/{tc}/{c}"
              for (a, b, c), (ta, tb, tc) in zip(tri.tolist(), inv.tolist())]
    with atomic_path(path) as tmp:
        tmp.write_text("\n".join(lines) + "\n")
