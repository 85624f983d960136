"""Files written whole or not at all, and frame-numbered names.

Every output goes to a temporary name in the same folder and is renamed over the target, so a killed
run or a failed frame never leaves a half-written file or corrupts one already there. The temporary
name says whose it is (``.out.0001.<pid>@<host>~XXXXXXXX.part.exr``): a run that writes a file first
deletes the parts of that file left by processes of this host that are gone (a killed render, a farm
worker that died), so nothing is left for the next run to trip on. A write that fails — a full disk,
no permission — is an :class:`~hairpass.errors.OutputError` naming the file; the file already there
stays as it was.
"""

from __future__ import annotations

import errno
import os
import re
import socket
import stat
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

from .errors import HairpassError, InputError, OutputError

_HASHES = re.compile(r"#+")


@contextmanager
def atomic_path(path, suffix: str | None = None):
    """Yield a temporary path beside ``path``; on success rename it to ``path``, on error delete it.

    ``suffix`` keeps the file type visible to writers that look at the extension (default: path's own).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    suffix = path.suffix if suffix is None else suffix
    remove_stale_parts(path, suffix)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.{_owner()}~", suffix=".part" + suffix, dir=path.parent)
    except OSError as e:
        raise _output_error(path, e) from e
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())   # mkstemp makes 0600: give it the mode any tool's file gets
        os.replace(tmp, path)
    except BaseException as e:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if isinstance(e, OSError) and not isinstance(e, HairpassError):
            raise _output_error(path, e) from e
        code = _native_os_error(e)
        if code:   # a native writer (OpenEXR, USD) says "No space left on device" as a RuntimeError
            raise _output_error(path, OSError(code, os.strerror(code))) from e
        raise


def _native_os_error(e: BaseException) -> int:
    """The errno a library's RuntimeError quotes (its strerror text), or 0."""
    if not isinstance(e, RuntimeError):
        return 0
    text = str(e)
    for code in (errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EIO):
        if os.strerror(code) in text:
            return code
    return 0


def _output_error(path: Path, e: OSError) -> OutputError:
    why = {errno.ENOSPC: "no space left on the device", errno.EDQUOT: "over the disk quota",
           errno.EROFS: "the file system is read-only", errno.EACCES: "permission denied"}.get(e.errno)
    reason = why or " ".join(str(e.strerror or e).split())
    err = OutputError(f"{path}: cannot write it: {reason}; the file already there, if any, is untouched")
    err.errno, err.strerror, err.filename = e.errno, e.strerror, str(path)
    return err


def _umask() -> int:
    """This process's umask, read without changing it where Linux says it (/proc), else by setting it back."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except OSError:
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


_HOST = socket.gethostname().replace("~", "-").replace("/", "-") or "host"
STALE_ELSEWHERE_S = 24 * 3600   # a part left by another host is deleted once it is this old


def _owner() -> str:
    return f"{os.getpid()}@{_HOST}"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:   # someone else's process
        return True
    return True


def remove_stale_parts(path, suffix: str | None = None) -> list[Path]:
    """Delete the temporary parts of ``path`` that no running writer owns: those of processes of this host
    that are gone, those of other hosts older than a day, and unowned ones (older hairpass) older than
    an hour. Returns what was deleted."""
    path = Path(path)
    suffix = path.suffix if suffix is None else suffix
    own = re.compile(re.escape(f".{path.stem}.") + r"(?:(\d+)@([^~/]*)~)?[^/]*" + re.escape(".part" + suffix))
    gone = []
    try:
        names = [n for n in os.listdir(path.parent) if n.startswith(f".{path.stem}.") and own.fullmatch(n)]
    except OSError:
        return gone
    now = time.time()
    for name in names:
        m = own.fullmatch(name)
        p = path.parent / name
        try:
            age = now - p.stat().st_mtime
        except OSError:
            continue
        pid, host = m.group(1), m.group(2)
        if pid is None:
            stale = age > 3600
        elif host == _HOST:
            stale = int(pid) != os.getpid() and not _alive(int(pid))
        else:
            stale = age > STALE_ELSEWHERE_S
        if stale:
            try:
                p.unlink()
                gone.append(p)
            except OSError:
                pass
    return gone


def write_bytes(path, data: bytes):
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def write_text(path, text: str):
    write_bytes(path, text.encode())


def frame_path(pattern, frame: int | None) -> Path:
    """``out.####.exr`` with frame 7 → ``out.0007.exr`` (one ``#`` per digit; ``%04d`` works too).

    With ``frame`` None the pattern must be a plain name.
    """
    s = str(pattern)
    if frame is None:
        if _HASHES.search(s) or "%0" in s:
            raise InputError(f"'{s}' has a frame pattern but no frame was given (use --frames)")
        return Path(s)
    if "%" in s and re.search(r"%0?\d*d", s):
        return Path(s % frame)
    m = list(_HASHES.finditer(s))
    if not m:
        raise InputError(f"'{s}' has no frame pattern (####) but several frames were asked for")
    last = m[-1]
    return Path(s[: last.start()] + f"{frame:0{len(last.group())}d}" + s[last.end():])


def has_pattern(pattern) -> bool:
    s = str(pattern)
    return bool(_HASHES.search(s)) or bool(re.search(r"%0?\d*d", s))


def frame_file(pattern, frame):
    """An input's file for ``frame``: ``pattern`` with the frame put in; a plain name serves every frame
    (a still skin, one cache file)."""
    return frame_path(pattern, frame if has_pattern(pattern) else None)


def parse_frames(spec: str) -> list[int]:
    """``1-24``, ``1-24x2``, ``7``, ``1,5,9`` (and mixtures, ``1-3,10``) → sorted unique frames."""
    frames: set[int] = set()
    spec = str(spec).replace(" ", "")
    for part in spec.split(","):
        if not part:
            raise InputError(f"--frames '{spec}': an empty item between commas; use 1-24, 1-24x2, 7 or 1,5,9")
        m = re.fullmatch(r"(-?\d+)(?:-(-?\d+)(?:x(\d+))?)?", part, re.ASCII)
        if not m:
            raise InputError(f"--frames '{spec}': bad frame range '{part}'; use 1-24, 1-24x2, 7 or 1,5,9")
        a = int(m.group(1))
        b = int(m.group(2)) if m.group(2) is not None else a
        step = int(m.group(3)) if m.group(3) else 1
        if a < 0 or b < 0:
            raise InputError(f"--frames '{spec}': frame {min(a, b)} is negative; frames are numbered from 0 "
                             "(a file name pads the number: out.0007.exr)")
        if b < a or step < 1:
            raise InputError(f"--frames '{spec}': bad frame range '{part}': the end is before the start or the "
                             "step is < 1")
        if b - a > MAX_FRAMES * step or b > 10 ** 9:
            raise InputError(f"--frames '{spec}': '{part}' is more than {MAX_FRAMES:,} frames or numbers past "
                             "1e9; give the frames of one shot")
        frames.update(range(a, b + 1, step))
    return sorted(frames)


MAX_FRAMES = 1_000_000   # frames one --frames may name (a range like 1-99999999999 would fill the memory)


def input_file(path, what: str = "file") -> Path:
    """``path`` as a Path when it names a file that can be read; else an InputError saying why (missing,
    a folder, a name too long, no permission) — never an OSError reaching the user."""
    p = Path(path)
    try:
        st = os.stat(p)
        if not stat.S_ISDIR(st.st_mode) and not os.access(p, os.R_OK):
            raise PermissionError(errno.EACCES, "permission denied")
    except FileNotFoundError:
        raise InputError(f"no such {what}", p) from None
    except (OSError, ValueError) as e:   # ValueError: a NUL byte in the name
        raise InputError(f"cannot open the {what}: {getattr(e, 'strerror', None) or e}", p) from None
    if stat.S_ISDIR(st.st_mode):
        raise InputError(f"a folder, not a {what}", p)
    return p


def read_input(path, what: str = "file") -> bytes:
    """The bytes of an input file (:func:`input_file`'s errors, and a read that fails, as InputErrors)."""
    p = input_file(path, what)
    try:
        return p.read_bytes()
    except OSError as e:
        raise InputError(f"cannot read the {what}: {e.strerror or e}", p) from None
