"""How a batch process (``hairpass render``, ``hairpass comp``, a farm worker) treats freed memory.

glibc gives big blocks back to the system when they are freed (and its heap's top past a threshold),
so every frame of a batch pays again for fresh pages: the kernel zeroes each on first touch. That was
about a fifth of a 1080p composite's time, and 0.1-0.25 s of a 2048² deep shadow build (its node
pool read back into a new array). A batch allocates the same sizes frame after frame, so it keeps
them instead: blocks under 1 GiB come from the heap, and the heap is never trimmed (it stays at the
largest frame's size). Only the commands (for their own process) and a local farm (for its worker
processes, hairpass.shots.farm) call this; the library never does.
"""

from __future__ import annotations

import ctypes

_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3   # glibc's mallopt parameters (malloc.h)


def reuse_freed_memory() -> bool:
    """Keep freed memory in the process for the next frame; False where the C library is not glibc."""
    try:
        libc = ctypes.CDLL("libc.so.6")
        return bool(libc.mallopt(_M_MMAP_THRESHOLD, 1 << 30)) and bool(libc.mallopt(_M_TRIM_THRESHOLD, 2**31 - 1))
    except (OSError, AttributeError):
        return False
