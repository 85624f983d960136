"""Write-behind: frame N's EXR is written by a process of its own while frame N+1 renders.

Why a process and not a thread: OpenEXR's Python bindings hold Python's lock while they compress,
and moderngl holds it while llvmpipe draws, so a writer thread and the render thread take turns
(measured: a 1 s write beside a busy thread took 10 s, and the thread beside it was stalled for 8 s
of them). A process has its own lock; the two cores are shared by the kernel instead.

How a frame travels: the render process copies the frame's layers into a block of shared memory
(the arrays the layers are views of, whole: a memcpy; the renderer's hair layers share one) (an anonymous ``memfd``, handed to the writer once as a file descriptor, so
nothing is left in ``/dev/shm`` whoever dies), sends the names, shapes, metadata and options down a
pipe, and goes on rendering. The writer calls :func:`hairpass.exr.write` on views of the block —
the same call, so the same bytes, as writing in the render process — and answers with the frame's
outcome. There is one block: the next frame waits for the block only if its render was quicker than
the last frame's write.

What the shot loop is told: a frame is done when its file has been renamed into place; a write that
failed (an ``OSError`` from a full disk, a path that is a folder, ...) is a failed frame with the
writer's message, and a writer process that died fails the frames it held and is started again for
the next. The file itself is written to a temporary name and renamed (``hairpass.files.atomic_path``),
so a killed run — render process or writer — leaves whole frames or none, and ``--resume`` sees only
complete files. The writer ignores Ctrl-C, so an interrupted shot still finishes the frames it has
rendered (the loop waits for them) before it stops.
"""

from __future__ import annotations

import logging
import mmap
import os
import time
from dataclasses import dataclass

import numpy as np

log = logging.getLogger("hairpass.shots")

_FREE = object()   # no write holds the block


@dataclass(frozen=True)
class WriteOutcome:
    """What became of one write: ``key`` as given to :meth:`WriteBehind.submit`; ``ok``; ``message``
    (why it failed); ``seconds`` the write took in the writer; ``half`` the channels stored as half."""

    key: object
    ok: bool
    message: str = ""
    seconds: float = 0.0
    half: tuple = ()


def available() -> bool:
    """Write-behind needs ``os.memfd_create`` (Linux) and file descriptors passed over a socket."""
    return hasattr(os, "memfd_create")


class WriteBehind:
    """A writer process for EXR frames; use as a context manager (``close`` waits for every write).

    ``submit(path, layers, meta, compression=, half=, crop=, offset=, size=, key=)`` (as
    :func:`hairpass.exr.write`'s) copies the layers into shared memory
    and returns at once (waiting first for the previous write if it still holds the block);
    ``poll()`` returns the :class:`WriteOutcome` of the writes finished since; ``drain()`` waits for
    all of them.
    """

    def __init__(self):
        self._proc = None
        self._conn = None
        self._fd = -1
        self._buf = None
        self._size = 0
        self._busy = _FREE         # key of the write that holds the block (_FREE: none)
        self._done: list[WriteOutcome] = []
        self.started = 0           # writer processes started (1 unless one died)

    # -- the render side -------------------------------------------------------------------------
    def submit(self, path, layers: dict, meta: dict | None = None, *, compression: str = "zip", half=False,
               crop=True, offset=(0, 0), size=None, key=None):
        self._wait_free()
        plan, need = _plan(layers)
        self._ensure(need)
        spec = []
        for name, how in plan:
            if how[0] == "view":     # a view of a float32 array sent whole: the writer makes the same view
                _, root, root_off, at, shape, strides = how
                if root is not None:
                    np.copyto(np.ndarray(root.shape, np.float32, buffer=self._buf, offset=root_off), root)
                spec.append((name, "view", at, shape, strides))
            else:                    # anything else: one plane per channel
                _, a, at = how
                h, w, c = a.shape
                dst = np.ndarray((c, h, w), np.float32, buffer=self._buf, offset=at)
                for i in range(c):
                    np.copyto(dst[i], a[..., i], casting="same_kind")
                spec.append((name, "planes", at, (c, h, w), None))
        half = half if isinstance(half, bool) else sorted(half)
        try:
            crop = crop if isinstance(crop, bool) else tuple(int(v) for v in crop)
            place = (tuple(int(v) for v in offset), None if size is None else tuple(int(v) for v in size))
            self._conn.send(("write", key, str(path), spec, dict(meta or {}), compression, half, crop, place))
        except (OSError, EOFError):
            self._died([key])
            return key
        self._busy = key
        return key

    def poll(self) -> list[WriteOutcome]:
        """The writes finished since the last call (in the order they were submitted)."""
        if self._busy is not _FREE and self._conn is not None:
            try:
                if self._conn.poll():
                    self._receive()
            except (OSError, EOFError):
                self._died([self._busy])
        done, self._done = self._done, []
        return done

    def drain(self) -> list[WriteOutcome]:
        self._wait_free()
        return self.poll()

    def close(self):
        """Wait for the last write, then stop the writer."""
        try:
            self._wait_free()
        finally:
            if self._conn is not None:
                try:
                    self._conn.send(("stop",))
                except (OSError, EOFError):
                    pass
            if self._proc is not None:
                try:
                    self._proc.wait(10)
                except Exception:
                    self._proc.kill()
                    self._proc.wait()
            self._release_block()
            if self._conn is not None:
                self._conn.close()
            self._proc = self._conn = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- internals -------------------------------------------------------------------------------
    def _wait_free(self):
        while self._busy is not _FREE:
            try:
                self._receive()
            except (OSError, EOFError):
                self._died([self._busy])

    def _receive(self):
        msg = self._conn.recv()
        kind, key = msg[0], msg[1]
        if kind == "done":
            self._done.append(WriteOutcome(key, True, "", msg[2], tuple(msg[3])))
        else:
            self._done.append(WriteOutcome(key, False, msg[2], msg[3]))
        if key == self._busy:
            self._busy = _FREE

    def _died(self, keys):
        code = None
        if self._proc is not None:
            try:
                code = self._proc.wait(1)
            except Exception:   # still running but its pipe is broken: stop it
                self._proc.kill()
                code = self._proc.wait()
        for k in keys:
            if k is not _FREE:
                self._done.append(WriteOutcome(k, False, f"the EXR writer process died (exit status {code}) "
                                                          "before this frame was written"))
        self._busy = _FREE
        if self._conn is not None:
            self._conn.close()
        self._proc = self._conn = None
        self._release_block()

    def _ensure(self, need: int):
        """A live writer holding a block of at least ``need`` bytes."""
        if self._proc is not None and self._proc.poll() is not None:
            self._died([])
        if self._proc is None:
            self._start()
        if need > self._size:
            self._release_block()
            size = max(need, 1)
            fd = os.memfd_create("hairpass-frame", os.MFD_CLOEXEC)
            os.ftruncate(fd, size)
            self._fd, self._size = fd, size
            self._buf = mmap.mmap(fd, size)
            from multiprocessing import reduction

            self._conn.send(("block", size))
            reduction.send_handle(self._conn, fd, self._proc.pid)

    def _start(self):
        """``python -m hairpass.shots.writer`` on one end of a socket pair: a fresh interpreter (no EGL
        context or llvmpipe threads inherited, and unlike multiprocessing's spawn it never re-runs
        the caller's ``__main__``)."""
        import socket
        import subprocess
        import sys
        from multiprocessing.connection import Connection

        ours, theirs = socket.socketpair()
        try:
            proc = subprocess.Popen([sys.executable, "-m", "hairpass.shots.writer", str(theirs.fileno())],
                                    pass_fds=(theirs.fileno(),), stdin=subprocess.DEVNULL)
        finally:
            theirs.close()
        self._proc, self._conn = proc, Connection(ours.detach())
        self.started += 1
        log.info("EXR writer process %d started", proc.pid)

    def _release_block(self):
        if self._buf is not None:
            try:
                self._buf.close()
            except BufferError:   # a view still refers to it: let the garbage collector close it
                pass
            self._buf = None
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1
        self._size = 0


def _plan(layers: dict):
    """How each layer goes into the block, and the bytes needed. The renderer's hair layers are views
    of one float32 array: that array is copied whole (a memcpy) and each layer sent as a view of it;
    other layers are copied one plane per channel. [(name, how)], bytes."""
    plan, roots, offset = [], {}, 0
    for name, a in layers.items():
        a = np.asarray(a)
        if a.ndim == 2:
            a = a[..., None]
        root = a
        while isinstance(root.base, np.ndarray):
            root = root.base
        if a.dtype == np.float32 and root.dtype == np.float32 and root.flags.c_contiguous and root.nbytes:
            first = id(root) not in roots
            if first:
                roots[id(root)] = (root, offset)
                offset += root.nbytes
            r, r_off = roots[id(root)]
            delta = a.__array_interface__["data"][0] - r.__array_interface__["data"][0]
            plan.append((name, ("view", r if first else None, r_off, r_off + delta, a.shape, a.strides)))
        else:
            plan.append((name, ("planes", a, offset)))
            offset += a.size * 4
    return plan, max(offset, 1)


def serve(conn):
    """The writer process: ``block`` messages bring a shared block, ``write`` messages a frame in it."""
    import signal

    from multiprocessing import reduction

    from .. import exr

    signal.signal(signal.SIGINT, signal.SIG_IGN)   # finish what was rendered; the render side stops us
    buf = None
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):   # the render process is gone
            return
        if msg[0] == "stop":
            return
        if msg[0] == "block":
            fd = reduction.recv_handle(conn)
            if buf is not None:
                buf.close()
            buf = mmap.mmap(fd, msg[1])
            os.close(fd)
            continue
        _, key, path, spec, meta, compression, half, crop, (offset, size) = msg
        t0 = time.perf_counter()
        try:
            layers = {name: np.ndarray(shape, np.float32, buffer=buf, offset=off, strides=strides) if how == "view"
                      else np.moveaxis(np.ndarray(shape, np.float32, buffer=buf, offset=off), 0, -1)
                      for name, how, off, shape, strides in spec}
            halves = exr.write(path, layers, meta, compression=compression, half=half if isinstance(half, bool)
                               else set(half), crop=crop, offset=offset, size=size)
            del layers
            reply = ("done", key, time.perf_counter() - t0, halves)
        except Exception as e:   # OSError above all: the frame failed, the writer goes on
            reply = ("failed", key, f"EXR write failed: {type(e).__name__}: {e}", time.perf_counter() - t0)
        try:
            conn.send(reply)
        except (EOFError, OSError):
            return


if __name__ == "__main__":
    import sys
    from multiprocessing.connection import Connection

    serve(Connection(int(sys.argv[1])))
