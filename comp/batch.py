"""Running a graph over frames: the output node to a file per frame, and every Write node.

Frames run one after another in this process (each on every core, in strips), or as tasks on the
render farm of ``hairpass render`` (:mod:`hairpass.shots.farm`: ``workers`` local Dask processes, one
thread each, or a running cluster at ``scheduler``). The EXR bindings decode a ZIP file on one
thread while holding Python's lock, so frames in parallel processes are what keeps every core busy
over a sequence; each farm frame is computed on one thread. Every worker gets the graph as its JSON
file text (declarative: nothing but data crosses), with the files it reads and writes as absolute
paths.
"""

from __future__ import annotations

import logging
import os
import sys
from pathlib import Path

from tqdm import tqdm

from hairpass.files import frame_path

from .fileformat import dumps, from_dict, loads, to_dict
from .graph import Graph, GraphError
from .nodes.io import write, write_preview

log = logging.getLogger("hairpass.comp")


def run(graph: Graph, frames: list[int] | None = None, output=None, png=None, display: str = "sRGB",
        layers: tuple[str, ...] = ("",), proxy: float = 1.0, roi=None, progress: bool | None = None,
        compression: str = "zip", workers: int = 0, scheduler: str | None = None, client=None) -> list[Path]:
    """Evaluate ``graph`` for each frame (None: one still) and write the results.

    ``output``: EXR file or pattern for the output node's ``layers`` (``compression``, lossless, as
    hairpass.exr.LOSSLESS names them); ``png``: a preview of it through ``display``; besides these
    every Write node in the graph runs. ``progress``: a bar on stderr for a frame range (None: only when
    stderr is a terminal; a log gets a line per frame with -v). ``workers`` / ``scheduler``: the frames as farm tasks (see the
    module), or on ``client``, a ``distributed.Client`` kept open across runs. Returns the files
    written. Each file is written whole or not at all, so a failed frame leaves the others intact; on the farm every other frame still runs, and the failures are raised
    together at the end.
    """
    writes = graph.writes()
    if output is None and png is None and not writes:
        raise GraphError("nothing to write: give an output (-o) or add a Write node to the graph")
    graph.check()
    frames_ = [None] if not frames else list(frames)
    opts = dict(output=output, png=png, display=display, layers=tuple(layers), proxy=proxy, roi=roi,
                compression=compression)
    bar = tqdm(total=len(frames_), desc="comp", unit="frame", leave=True, file=sys.stderr,
               disable=True if not frames or progress is False else (None if progress is None else False))
    written: list[Path] = []
    try:
        if workers or scheduler or client is not None:
            written = _farm(graph, frames_, opts, workers, scheduler, bar, client)
        else:
            for f in frames_:
                written += frame(graph, f, **opts)
                bar.update(1)
    finally:
        bar.close()
    return written


def frame(graph: Graph, f: int | None, output=None, png=None, display: str = "sRGB", layers=("",),
          proxy: float = 1.0, roi=None, compression: str = "zip") -> list[Path]:
    """One frame of :func:`run`: the files it wrote."""
    written = []
    if output is not None or png is not None:
        p = graph.evaluate(frame=f, roi=roi, proxy=proxy)
        if output is not None:
            path = frame_path(output, f)
            write(p, path, {"layers": tuple(layers), "compression": compression})
            written.append(path)
        if png is not None:
            path = frame_path(png, f)
            write_preview(p.rgba, path, display)
            written.append(path)
    for w in graph.writes():
        graph.evaluate(w, frame=f, roi=roi, proxy=proxy)
        written.append(frame_path(graph[w]["file"], f))
    log.info("%s: %d nodes computed, cache %.0f MiB, wrote %s", "still" if f is None else f"frame {f}",
             sum(graph.computed.values()), graph.cache.bytes / 2**20, ", ".join(str(p) for p in written) or "nothing")
    graph.cache.clear()  # a frame's results are of no use to the next one
    return written


def _task(text: str, f: int | None, opts: dict, threads: int) -> list[str] | str:
    """A farm task: one frame of the graph file ``text``; the files written, or the error as text."""
    try:
        g = loads(text)
        g.threads = threads
        return [str(p) for p in frame(g, f, **opts)]
    except Exception as e:  # reported with its frame; the other frames go on
        return f"{type(e).__name__}: {e}"


def _absolute(graph: Graph) -> Graph:
    """A copy of the graph whose Read and Write files are absolute paths (workers may run elsewhere)."""
    d = to_dict(graph)
    for n in d["nodes"]:
        if n["type"] in ("Read", "Write") and n["params"].get("file"):
            n["params"]["file"] = os.path.abspath(n["params"]["file"])
    return from_dict(d)


def _farm(graph: Graph, frames: list, opts: dict, workers: int, scheduler: str | None, bar, client) -> list[Path]:
    from hairpass.shots import farm   # the farm (Dask, and hairpass.shots' renderer): only for --workers

    text = dumps(_absolute(graph))
    opts = dict(opts, **{k: os.path.abspath(opts[k]) for k in ("output", "png") if opts[k] is not None})
    # one thread a frame: the farm's parallelism is its frames (a local farm has a process per core,
    # a Dask worker with several threads runs as many frames at once)
    jobs = [(text, f, opts, 1) for f in frames]
    done, failed = {}, []

    def on_done(job, result):
        if isinstance(result, str):
            failed.append((job[1], result))
            bar.write(f"hairpass: comp frame {job[1]} failed: {result}", file=sys.stderr)
        else:
            done[job[1]] = [Path(p) for p in result]
        bar.update(1)

    fail = lambda job, msg: f"no worker finished it ({msg})"
    if client is not None:
        farm.run(client, _task, jobs, on_done, fail)
    else:
        with farm.client(workers, scheduler) as c:
            farm.run(c, _task, jobs, on_done, fail)
    if failed:
        failed.sort(key=lambda x: (x[0] is None, x[0]))
        raise GraphError(f"{len(failed)} of {len(frames)} frames failed: " +
                         "; ".join(f"frame {f}: {m}" for f, m in failed[:3]) + (" ..." if len(failed) > 3 else ""))
    return [p for f in frames for p in done.get(f, [])]
