""".npy and .npz files read without trusting their headers: nothing unpickled, nothing allocated that the
file does not hold.

``np.load`` allocates the shape a header declares before it reads the data (a 100-byte file can ask for
terabytes) and would unpack a compressed ``.npz`` member of any size. These readers check each array's
header first — a plain numeric dtype, a shape whose bytes the file (or the zip member) really holds —
and the bytes a zip unpacks to against the ``unpacked`` limit (:mod:`hairpass.limits`); every problem is an
:class:`~hairpass.errors.InputError` naming the file (and the member).
"""

from __future__ import annotations

import zipfile
import zlib
from pathlib import Path

import numpy as np
from numpy.lib import format as npformat

from . import limits
from .errors import InputError
from .files import input_file


def _header(f, path, where: str):
    """(shape, fortran, dtype) of the array whose header starts at ``f``'s position."""
    try:
        version = npformat.read_magic(f)
        if version == (1, 0):
            shape, fortran, dtype = npformat.read_array_header_1_0(f)
        elif version in ((2, 0), (3, 0)):
            shape, fortran, dtype = npformat.read_array_header_2_0(f)
        else:
            raise ValueError(f"format version {version}")
    except Exception as e:   # numpy parses the header's dict with ast: any of its errors
        raise InputError(f"{where}not a readable .npy array ({_one_line(e)})", path) from None
    if dtype.hasobject or dtype.fields is not None or dtype.subdtype is not None \
            or dtype.kind not in "biuf":
        raise InputError(f"{where}holds {dtype} values: only plain numbers (bool, int, float) are read", path)
    if any(not isinstance(n, int) or n < 0 for n in shape):
        raise InputError(f"{where}its header declares the shape {_one_line(shape)[:80]}: sizes are integers >= 0", path)
    return shape, fortran, dtype


def _one_line(e) -> str:
    return " ".join(str(e).split())[:200]


def _read(f, path, where: str, available: int | None) -> np.ndarray:
    start = f.tell()
    shape, fortran, dtype = _header(f, path, where)
    count = int(np.prod(shape, dtype=object)) if shape else 1
    nbytes = count * dtype.itemsize
    if available is not None and nbytes > available - (f.tell() - start):
        raise InputError(f"{where}its header declares {shape} {dtype} ({nbytes:,} bytes) but the file holds "
                         f"{max(available - (f.tell() - start), 0):,}: truncated or damaged", path)
    limits.check("unpacked", nbytes, f"{where}an array of", path, fix="check the file")
    data = f.read(nbytes)
    if len(data) != nbytes:
        raise InputError(f"{where}ends inside its array ({len(data):,} of {nbytes:,} bytes): truncated", path)
    a = np.frombuffer(data, dtype=dtype, count=count)
    a = a.reshape(shape[::-1]).transpose() if fortran else a.reshape(shape)
    return a.astype(dtype.newbyteorder("="), copy=True)


def load_npy(path, what: str = "") -> np.ndarray:
    """The array of a ``.npy`` file (native byte order, a copy)."""
    path = input_file(path, f"{what} file" if what else ".npy file")
    try:
        size = path.stat().st_size
        with open(path, "rb") as f:
            return _read(f, path, what, size)
    except OSError as e:
        raise InputError(f"cannot read it: {e.strerror or e}", path) from None


def load_npz(path) -> dict[str, np.ndarray]:
    """Every array of a ``.npz`` file (stored or deflated members), by name without ``.npy``."""
    path = input_file(path)
    out = {}
    try:
        with zipfile.ZipFile(path) as z:
            infos = z.infolist()
            limits.check("unpacked", sum(i.file_size for i in infos), "its members unpack to", path,
                         fix="check the file")
            for info in infos:
                name = info.filename[:-4] if info.filename.endswith(".npy") else info.filename
                if name in out:
                    raise InputError(f"two members named {info.filename!r}", path)
                with z.open(info) as f:
                    out[name] = _read(f, path, f"member {info.filename!r}: ", info.file_size)
    except (zipfile.BadZipFile, zipfile.LargeZipFile, NotImplementedError, EOFError, OSError, ValueError,
            RuntimeError, UnicodeError, zlib.error) as e:
        # a damaged member (bad CRC, bad deflate data, a size that lies) surfaces as one of these
        raise InputError(f"not a readable .npz (zip) file ({_one_line(e)})", path) from None
    return out
