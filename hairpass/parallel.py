"""Host work split over the machine's cores, for the stretches of a frame where the GPU (llvmpipe's
threads) waits on the host: numpy lets go of the interpreter's lock inside its loops over large
arrays, so a few threads that each take their own part of the rows run at once. Each part's result is
its own and they are put back in order: the answer is the one a single thread gives.

    map_parts(n, fn)   [fn(lo, hi) for the parts of range(n)], a part per core, run at once
"""

from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor

WORKERS = max(1, min(8, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1))
MIN_PART = 4096   # rows: below this a part is not worth a thread

_pool: ThreadPoolExecutor | None = None
_lock = threading.Lock()


def _executor() -> ThreadPoolExecutor:
    global _pool
    with _lock:
        if _pool is None:
            _pool = ThreadPoolExecutor(max_workers=WORKERS, thread_name_prefix="hairpass-host")
        return _pool


def parts(n: int, count: int | None = None, min_part: int = MIN_PART) -> list[tuple[int, int]]:
    """range(n) cut into ``count`` (default: one per core) contiguous (lo, hi) parts of nearly equal
    size, none smaller than ``min_part`` rows (so fewer parts for a small n; one at least)."""
    count = WORKERS if count is None else count
    k = max(1, min(count, n // max(1, min_part)))
    return [(n * i // k, n * (i + 1) // k) for i in range(k)]


def map_parts(n: int, fn, count: int | None = None, min_part: int = MIN_PART) -> list:
    """[fn(lo, hi) for (lo, hi) in parts(n, count, min_part)], the parts run on the host threads at once
    (the last on the calling thread); an exception in any part is raised here."""
    ps = parts(n, count, min_part)
    if len(ps) == 1:
        return [fn(*ps[0])]
    futures = [_executor().submit(fn, lo, hi) for lo, hi in ps[:-1]]
    last = fn(*ps[-1])
    return [f.result() for f in futures] + [last]
