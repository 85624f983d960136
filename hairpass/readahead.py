"""Control-hair files read ahead, on the other core, by a reader process forked at start-up.

A ``hairpass render`` process has two single-threaded stretches before its first frame can draw: its
own start-up (the EGL context, the sources' digest, the skin's OBJ) and the control file's XML (0.2 s
for Spot's 6.5 MB groom: expat and the reader's checks hold the interpreter's lock, so a thread would
not run beside it). In a frame range each frame's control file is such a stretch again, with
llvmpipe's threads waiting on it. :func:`start` forks a reader while the process still has one thread
(later calls only ask it for more); the reader reads the files it is asked for, in order, with
:func:`controlfile.read`, the same code the process would run, and sends each
:class:`~hairpass.model.ControlHairs` back down a pipe (pickled, about 0.5 MB for Spot);
:func:`read_control` takes it where the file would have been read. So the arrays are those of a read
in the process itself: the shot loop asks for frame N + 1's files while frame N renders.

What is taken is what the file holds now: a result is used only if the file's size and modification
time are those it had when it was asked for, and only for the path as given (a ControlHairs keeps its
``path``). Where the reader could not read a file, or died, or the file changed, the process reads it
itself, so an error is raised once, here, as it would be without the read-ahead.

The reader is forked only from a process with one thread (a fork copies the calling thread alone:
another thread's locks would stay held in the child) and on systems with ``fork``; asking it for more
later is only writing to a pipe, safe with any threads. It leaves when the process closes its end of
the requests (:func:`cancel`, also at exit), with ``os._exit`` (no exit handlers, no flushing of the
parent's buffers); one still reading then is stopped.
"""

from __future__ import annotations

import atexit
import logging
import os
import pickle
import signal
from collections import deque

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


def _serve(requests, results):
    """The reader: each request (a pickled list of paths) read in order, a record (path, ok, value) sent
    for each path, until the requests end."""
    from . import controlfile

    while True:
        try:
            paths = pickle.load(requests)
        except EOFError:
            return
        for p in paths:
            try:
                rec = (p, True, controlfile.read(p))
            except Exception:   # the process reads it again and says why
                rec = (p, False, None)
            pickle.dump(rec, results, protocol=pickle.HIGHEST_PROTOCOL)
            results.flush()


class _Reader:
    """A forked reader: its pid, the two pipes, the (path, stamp) asked for and not yet received, in
    order, and the results received and not yet taken (by path, oldest first)."""

    def __init__(self, pid: int, requests: int, results: int):
        self.pid = pid
        self.requests = os.fdopen(requests, "wb")
        self.results = os.fdopen(results, "rb")
        self.pending: deque = deque()
        self.got: dict = {}

    @property
    def alive(self) -> bool:
        return self.results is not None

    def ask(self, paths) -> int:
        """Ask for ``paths`` (those that exist); how many were asked for."""
        wanted = []
        for p in paths:
            try:
                wanted.append((p, _stamp(p)))
            except OSError:
                pass   # missing: the process says so when it reads it
        if not wanted:
            return 0
        try:
            pickle.dump([p for p, _ in wanted], self.requests, protocol=pickle.HIGHEST_PROTOCOL)
            self.requests.flush()
        except OSError:   # the reader is gone
            self.close()
            return 0
        self.pending.extend(wanted)
        return len(wanted)

    def take(self, path: str):
        """The ControlHairs read for ``path`` if the reader read it and the file is unchanged, else None."""
        if path not in self.got and not any(p == path for p, _ in self.pending):
            return None
        while path not in self.got and self.pending:
            try:
                p, ok, value = pickle.load(self.results)
            except Exception:   # the reader died or was stopped: the rest are read here
                self.close()
                break
            _, s = self.pending.popleft()   # the records come in the order asked
            self.got.setdefault(p, deque()).append((s, value if ok else None))
        queue = self.got.get(path)
        if not queue:
            return None
        s, value = queue.popleft()
        if not queue:
            del self.got[path]
        try:
            return value if value is not None and _stamp(path) == s else None
        except OSError:
            return None

    def close(self):
        """End the requests and reap the reader (stopped if it is still reading)."""
        if self.results is None:
            return
        for f in (self.requests, self.results):
            try:
                f.close()
            except OSError:
                pass
        self.results = None
        busy = bool(self.pending)
        self.pending.clear()
        self.got.clear()
        try:
            if busy and os.waitpid(self.pid, os.WNOHANG) == (0, 0):
                os.kill(self.pid, signal.SIGKILL)   # still reading what nobody will take
            os.waitpid(self.pid, 0)
        except ChildProcessError:
            pass


_reader: _Reader | None = None
taken = 0   # control files this process took from the reader (``--stats``: read_ahead)


def start(paths=()) -> bool:
    """Ask the reader for the control-hair files ``paths`` (as the process will name them), forking it
    first where none runs; False where none can: the process has more than one thread, the system has
    no fork, or ``HAIRPASS_READAHEAD=0``. Asking a running reader is a write to a pipe, safe from a
    process with any threads (a frame range asks for each next frame so)."""
    global _reader
    if _reader is not None and _reader.alive:
        _reader.ask([str(p) for p in paths])
        return True
    if not ENABLED or not hasattr(os, "fork") or not single_threaded():
        return False
    from . import controlfile  # noqa: F401  (imported before the fork: the reader has it)

    try:
        req_r, req_w = os.pipe()
        res_r, res_w = os.pipe()
    except OSError:   # out of file descriptors: the process reads its own files
        return False
    try:
        pid = os.fork()
    except OSError:   # out of processes or memory: the same
        for fd in (req_r, req_w, res_r, res_w):
            os.close(fd)
        return False
    if pid == 0:   # the reader
        code = 0
        try:
            os.close(req_w)
            os.close(res_r)
            with os.fdopen(req_r, "rb") as requests, os.fdopen(res_w, "wb") as results:
                _serve(requests, results)
        except BaseException:
            code = 1
        os._exit(code)
    os.close(req_r)
    os.close(res_w)
    _reader = _Reader(pid, req_w, res_r)
    _reader.ask([str(p) for p in paths])
    log.debug("control files read ahead by process %d", pid)
    return True


def read_control(path):
    """The control-hair file at ``path``: :func:`controlfile.read`'s ControlHairs, from the reader where
    it read this path and the file is unchanged since it was asked for."""
    global taken
    if _reader is not None:
        got = _reader.take(str(path))
        if got is not None:
            taken += 1
            return got
    from . import controlfile

    return controlfile.read(path)


def cancel():
    """Stop the reader, dropping what was not taken."""
    global _reader
    if _reader is not None:
        _reader.close()
        _reader = None


atexit.register(cancel)
