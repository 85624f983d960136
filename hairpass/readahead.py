"""The first frame's control-hair files read ahead, on the other core, while the process starts up.

A ``hairpass render`` process has two single-threaded stretches before its first frame can draw: its
own start-up (the EGL context, the sources' digest, the skin's OBJ) and the control file's XML (0.2 s
for Spot's 6.5 MB groom: expat and the reader's checks hold the interpreter's lock, so a thread would
not run beside it). :func:`start` forks a child that reads the files with :func:`controlfile.read`,
the same code the process would run, and sends each :class:`~hairpass.model.ControlHairs` back down
a pipe (pickled, about 0.5 MB for Spot); :func:`read_control` takes it where the file would have been
read. So the arrays are those of a read in the process itself.

What is taken is what the file holds now: a result is used only if the file's size and modification
time are those it had when the child was forked, and only for the path as given (a ControlHairs keeps
its ``path``). Where the child could not read a file, or died, or the file changed, the process reads
it itself, so an error is raised once, here, as it would be without the read-ahead.

Only from a process with one thread (a fork copies the calling thread alone: another thread's locks
would stay held in the child) and on systems with ``fork``; the child runs the reader and leaves with
``os._exit`` (no exit handlers, no flushing of the parent's buffers). Whatever was not taken is
dropped and its child stopped when the process ends (:func:`cancel`).
"""

from __future__ import annotations

import atexit
import logging
import os
import pickle
import signal

log = logging.getLogger("hairpass.readahead")

ENABLED = os.environ.get("HAIRPASS_READAHEAD", "1") != "0"   # HAIRPASS_READAHEAD=0: read in the process


def _stamp(path: str):
    st = os.stat(path)
    return st.st_size, st.st_mtime_ns


def single_threaded() -> bool:
    """Whether this process runs one thread (Linux: /proc/self/task; elsewhere not known: False)."""
    try:
        return len(os.listdir("/proc/self/task")) == 1
    except OSError:
        return False


class _Child:
    """A forked reader: its pid, the pipe's read end, and the (path, stamp) it reads, in order."""

    def __init__(self, pid: int, fd: int, wanted: list):
        self.pid = pid
        self.pipe = os.fdopen(fd, "rb")
        self.pending = list(wanted)
        self.got: dict = {}

    def take(self, path: str):
        """The ControlHairs read for ``path`` if the child read it and the file is unchanged, else None."""
        stamps = [s for p, s in self.pending if p == path]
        if path not in self.got and not stamps:
            return None
        while path not in self.got and self.pending:
            try:
                p, ok, value = pickle.load(self.pipe)
            except Exception:   # the child died or was stopped: the rest are read here
                self.close()
                break
            s = next(s for q, s in self.pending if q == p)
            self.pending.remove((p, s))
            self.got[p] = (s, value if ok else None)
        if not self.pending:
            self.close(finished=True)
        s, value = self.got.pop(path, (None, None))
        try:
            return value if value is not None and _stamp(path) == s else None
        except OSError:
            return None

    @property
    def active(self) -> bool:
        return self.pipe is not None or bool(self.got)

    def close(self, finished: bool = False):
        """Close the pipe and reap the child: ``finished``, it has sent everything and is leaving;
        else it may still be reading what nobody will take, and is stopped."""
        if self.pipe is None:
            return
        self.pipe.close()
        self.pipe = None
        self.pending.clear()
        try:
            if not finished and os.waitpid(self.pid, os.WNOHANG) == (0, 0):
                os.kill(self.pid, signal.SIGKILL)
            os.waitpid(self.pid, 0)
        except ChildProcessError:
            pass


_child: _Child | None = None
taken = 0   # control files this process took from a read-ahead (``--stats``: read_ahead)


def start(paths) -> bool:
    """Read the control-hair files ``paths`` (as the process will name them) in a forked child; False
    (nothing started) where one is already reading, the process has more than one thread, the system
    has no fork, or none of the files exists. The files are read in the order given."""
    global _child
    if (_child is not None and _child.active) or not ENABLED or not hasattr(os, "fork") or not single_threaded():
        return False
    wanted = []
    for p in dict.fromkeys(str(p) for p in paths):
        try:
            wanted.append((p, _stamp(p)))
        except OSError:
            pass   # missing: the process says so when it reads it
    if not wanted:
        return False
    from . import controlfile

    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:   # the child: read, send, leave
        code = 0
        try:
            os.close(r)
            with os.fdopen(w, "wb") as out:
                for p, _ in wanted:
                    try:
                        rec = (p, True, controlfile.read(p))
                    except Exception:   # the process reads it again and says why
                        rec = (p, False, None)
                    pickle.dump(rec, out, protocol=pickle.HIGHEST_PROTOCOL)
                    out.flush()
        except BaseException:
            code = 1
        os._exit(code)
    os.close(w)
    _child = _Child(pid, r, wanted)
    log.debug("reading %d control file(s) ahead in process %d", len(wanted), pid)
    return True


def read_control(path):
    """The control-hair file at ``path``: :func:`controlfile.read`'s ControlHairs, from the read-ahead
    where it read this path and the file is unchanged since."""
    global taken
    if _child is not None:
        got = _child.take(str(path))
        if got is not None:
            taken += 1
            return got
    from . import controlfile

    return controlfile.read(path)


def cancel():
    """Stop the read-ahead, dropping what was not taken."""
    global _child
    if _child is not None:
        _child.close()
        _child = None


atexit.register(cancel)
