"""Hair as USD BasisCurves (usd-core): what Houdini, Blender and usdview open.

One prim ``/hair`` (``UsdGeom.BasisCurves``): type cubic, basis bezier, wrap nonperiodic, 4 vertices per
curve. ``widths`` and ``primvars:displayColor`` / ``displayOpacity`` are *varying* (root, tip: 2 per
curve); ``primvars:surface_normal`` (normal3f), ``primvars:st`` (the skin UV, texCoord2f),
``primvars:hair_rand`` (float) and ``primvars:triangle_id`` (int64) are *uniform* (1 per curve).
Arrays go through ``Vt.*Array.FromNumpy``, never element by element.
"""

from __future__ import annotations

import atexit
import dataclasses
import io
import json
import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np

from . import limits
from .errors import InputError
from .files import atomic_path, input_file
from .model import Hairs, check_hair_values

PRIM = "/hair"


def write(path, hairs: Hairs, prim: str = PRIM, up_axis: str = "Y") -> None:
    """Write ``hairs`` to a .usda / .usdc / .usd stage (whole or not at all)."""
    from pxr import Gf, Sdf, Usd, UsdGeom, Vt   # USD takes ~0.6 s to import: only for .usd files

    path = Path(path)
    if path.suffix not in (".usd", ".usda", ".usdc"):
        raise InputError("a USD file name ends in .usd, .usda or .usdc", path)
    n = len(hairs)
    with atomic_path(path) as tmp:
        stage = Usd.Stage.CreateNew(str(tmp))
        UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y if up_axis == "Y" else UsdGeom.Tokens.z)
        curves = UsdGeom.BasisCurves.Define(stage, prim)
        stage.SetDefaultPrim(curves.GetPrim())
        curves.CreateTypeAttr(UsdGeom.Tokens.cubic)
        curves.CreateBasisAttr(UsdGeom.Tokens.bezier)
        curves.CreateWrapAttr(UsdGeom.Tokens.nonperiodic)
        curves.CreateCurveVertexCountsAttr(Vt.IntArray.FromNumpy(np.full(n, 4, np.int32)))
        curves.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(hairs.P.reshape(-1, 3))))
        curves.CreateWidthsAttr(Vt.FloatArray.FromNumpy(np.ascontiguousarray(hairs.width.reshape(-1))))
        curves.SetWidthsInterpolation(UsdGeom.Tokens.varying)
        if n:
            b = hairs.bound()
            curves.CreateExtentAttr(Vt.Vec3fArray([Gf.Vec3f(*map(float, b[0])), Gf.Vec3f(*map(float, b[1]))]))
        api = UsdGeom.PrimvarsAPI(curves.GetPrim())
        colour = curves.CreateDisplayColorPrimvar(UsdGeom.Tokens.varying)
        colour.Set(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(hairs.colour.reshape(-1, 3))))
        opacity = curves.CreateDisplayOpacityPrimvar(UsdGeom.Tokens.varying)
        opacity.Set(Vt.FloatArray.FromNumpy(np.ascontiguousarray(hairs.opacity.reshape(-1))))
        api.CreatePrimvar("surface_normal", Sdf.ValueTypeNames.Normal3fArray, UsdGeom.Tokens.uniform).Set(
            Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(hairs.surface_normal)))
        api.CreatePrimvar("st", Sdf.ValueTypeNames.TexCoord2fArray, UsdGeom.Tokens.uniform).Set(
            Vt.Vec2fArray.FromNumpy(np.ascontiguousarray(hairs.surface_uv)))
        api.CreatePrimvar("hair_rand", Sdf.ValueTypeNames.FloatArray, UsdGeom.Tokens.uniform).Set(
            Vt.FloatArray.FromNumpy(np.ascontiguousarray(hairs.rand)))
        api.CreatePrimvar("triangle_id", Sdf.ValueTypeNames.Int64Array, UsdGeom.Tokens.uniform).Set(
            Vt.Int64Array.FromNumpy(np.ascontiguousarray(hairs.triangle_id)))
        stage.GetRootLayer().Save()
        del stage


def _array(attr, dtype, shape, path, what):
    v = attr.Get() if attr else None
    if v is None:
        return None
    a = _numbers(v, dtype, path, what)
    try:
        return a.reshape(shape)
    except ValueError:
        raise InputError(f"{what} has {a.size} values, which do not make {shape}", path) from None


def _numbers(v, dtype, path, what) -> np.ndarray:
    """A USD value as a numpy array of numbers; a value of another type (a string, a type USD itself
    does not know: ``UnregisteredValue``) is an InputError naming the attribute."""
    try:
        a = np.asarray(v, dtype)
    except (TypeError, ValueError):
        raise InputError(f"{what} holds {type(v).__name__} values, not numbers", path) from None
    return a


def read(path, prim: str | None = None) -> Hairs:
    """Every 4-vertex cubic Bezier BasisCurves prim of a stage (or just ``prim``) → Hairs.

    Counts and sizes are checked against each other, and the hairs' values like any file's
    (:func:`hairpass.model.check_hair_values`); USD's own errors become InputErrors naming the file.
    The stage is opened in a reader process of its own (:class:`_ReaderProcess`): USD's crate reader
    can crash on a damaged ``.usdc`` (the fuzz found a SIGSEGV), and that must end the read, not hairpass."""
    path = input_file(path, "USD file")
    if os.environ.get(IN_PROCESS) == "1":
        return read_here(path, prim)
    return _reader.read(path, prim)


IN_PROCESS = "HAIRPASS_USD_IN_PROCESS"   # "1": open stages in this process (the reader process itself)


def read_here(path, prim: str | None = None) -> Hairs:
    """:func:`read` in this process (a damaged file may crash it)."""
    from pxr import Tf   # USD takes ~0.6 s to import: only for .usd files

    path = input_file(path, "USD file")
    try:
        return _read(path, prim)
    except (Tf.ErrorException, UnicodeError, RuntimeError) as e:   # USD's own errors, and names it cannot decode
        try:
            why = " ".join(str(e).split())[:300]
        except UnicodeError:   # USD's message quotes the file's bytes, which are not UTF-8
            why = "its text is not UTF-8"
        raise InputError(f"USD cannot read it ({why})", path) from None


def _read(path: Path, prim: str | None) -> Hairs:
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.Open(str(path))
    if stage is None:
        raise InputError("USD could not open this file", path)
    prims = [stage.GetPrimAtPath(prim)] if prim else [p for p in stage.Traverse() if p.IsA(UsdGeom.BasisCurves)]
    parts = []
    total = 0
    for p in prims:
        c = UsdGeom.BasisCurves(p)
        if not c:
            raise InputError(f"{p.GetPath()} is not a BasisCurves prim", path)
        counts = _numbers(c.GetCurveVertexCountsAttr().Get() or [], np.int64, path, f"{p.GetPath()}.curveVertexCounts")
        n = len(counts)
        total += n
        limits.check("hairs", total, f"{p.GetPath()}: holds", path, fix="split the hair into several files")
        if (counts != 4).any() or c.GetTypeAttr().Get() != UsdGeom.Tokens.cubic or \
                c.GetBasisAttr().Get() != UsdGeom.Tokens.bezier:
            raise InputError(f"{p.GetPath()}: only cubic bezier curves of 4 vertices are read "
                             "(convert other curves to 4-CV Bezier first)", path)
        where = str(p.GetPath())
        P = _array(c.GetPointsAttr(), np.float32, (n, 4, 3), path, f"{where}.points")
        if P is None:
            raise InputError(f"{where} has no points", path)
        api = UsdGeom.PrimvarsAPI(p)

        def pv(name, dtype, per_curve_shape):
            v = api.GetPrimvar(name)
            if not v or not v.HasValue():
                return None
            a = _numbers(v.ComputeFlattened(), dtype, path, f"{where} primvars:{name}")
            interp = v.GetInterpolation()
            want = int(np.prod(per_curve_shape))
            try:
                if interp == UsdGeom.Tokens.constant:
                    a = np.broadcast_to(a.reshape((1,) + per_curve_shape[1:]) if len(per_curve_shape) > 1 and
                                        per_curve_shape[0] == 2 else a.reshape((1,) + per_curve_shape[-1:]),
                                        (n,) + per_curve_shape)
                return np.ascontiguousarray(a).reshape((n,) + per_curve_shape)
            except ValueError:
                raise InputError(f"{where} primvars:{name} ({interp}) has {a.size} values; {n} curves need "
                                 f"{n * want}", path) from None

        width = _array(c.GetWidthsAttr(), np.float32, (-1,), path, f"{where}.widths")
        if width is not None:
            width = np.broadcast_to(width, (n * 2,)) if width.size == 1 else width
            if width.size != n * 2:
                raise InputError(f"{where}.widths has {width.size} values; {n} curves need {2 * n} (varying: "
                                 "root and tip)", path)
            width = width.reshape(n, 2)
        opacity = pv("displayOpacity", np.float32, (2,))
        tid = pv("triangle_id", np.float64, ())
        if tid is not None and not (np.isfinite(tid).all() and (np.abs(tid) < 2**62).all()):
            raise InputError(f"{where} primvars:triangle_id holds a value that is not a 64-bit integer", path)
        with np.errstate(over="ignore", invalid="ignore"):
            hairs = Hairs.from_arrays(
                P, width=width, colour=pv("displayColor", np.float32, (2, 3)), opacity=opacity,
                surface_normal=pv("surface_normal", np.float32, (3,)), surface_uv=pv("st", np.float32, (2,)),
                triangle_id=None if tid is None else tid.astype(np.int64), rand=pv("hair_rand", np.float32, ()))
        parts.append(check_hair_values(hairs, path, f"{where}: curve"))
    return Hairs.concat(parts)


class _ReaderProcess:
    """One ``python -m hairpass.usd --serve`` process per hairpass process, started at the first read
    and kept: requests are JSON lines on its stdin, answers a status byte, a length and the hairs as an
    ``.npz`` (or the error's message) on its stdout. If it dies (USD crashed on the file), the read is
    an InputError naming the file, and the next read starts a new one."""

    def __init__(self):
        self.proc = None
        self.lock = threading.Lock()

    def _start(self):
        env = dict(os.environ, **{IN_PROCESS: "1"})
        self.proc = subprocess.Popen([sys.executable, "-m", "hairpass.usd", "--serve"], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, env=env)

    def read(self, path: Path, prim: str | None) -> Hairs:
        with self.lock:
            if self.proc is None or self.proc.poll() is not None:
                self._start()
            try:
                self.proc.stdin.write((json.dumps({"path": str(path), "prim": prim}) + "\n").encode())
                self.proc.stdin.flush()
                head = self.proc.stdout.read(9)
                payload = self.proc.stdout.read(int.from_bytes(head[1:], "little")) if len(head) == 9 else b""
            except (BrokenPipeError, OSError):
                head = b""
            if len(head) < 9:
                code = self.proc.wait()
                self.proc = None
                how = f"signal {signal.Signals(-code).name}" if code < 0 else f"exit status {code}"
                raise InputError(f"USD crashed reading it ({how}): the file is damaged, or not what its name says; "
                                 "export it again", path)
        if head[:1] == b"E":
            raise InputError(payload.decode("utf-8", "replace"), path)
        if head[:1] != b"K":
            raise RuntimeError(f"the USD reader process failed on {path}: {payload.decode('utf-8', 'replace')}")
        with np.load(io.BytesIO(payload), allow_pickle=False) as z:
            return Hairs(**{f.name: z[f.name] for f in dataclasses.fields(Hairs)}).validate()

    def close(self):
        if self.proc is not None and self.proc.poll() is None:
            self.proc.stdin.close()
            self.proc.wait()


_reader = _ReaderProcess()
atexit.register(_reader.close)


def _serve():
    """The reader process's loop (``python -m hairpass.usd --serve``)."""
    out = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)   # whatever else prints to standard output (USD's diagnostics) goes to stderr
    for line in sys.stdin:
        job = json.loads(line)
        try:
            h = read_here(job["path"], job["prim"])
            buf = io.BytesIO()
            np.savez(buf, **{f.name: getattr(h, f.name) for f in dataclasses.fields(Hairs)})
            status, payload = b"K", buf.getvalue()
        except InputError as e:
            status, payload = b"E", e.message.encode()
        except Exception as e:   # a bug: the caller raises it as one
            status, payload = b"X", f"{type(e).__name__}: {e}".encode("utf-8", "replace")
        out.write(status + len(payload).to_bytes(8, "little") + payload)
        out.flush()


if __name__ == "__main__" and sys.argv[1:] == ["--serve"]:
    _serve()
