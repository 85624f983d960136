"""Running a graph over frames: the output node to a file per frame, and every Write node."""

from __future__ import annotations

import logging
from pathlib import Path

from tqdm import tqdm

from hairpass.files import frame_path

from .graph import Graph, GraphError
from .nodes.io import write, write_preview

log = logging.getLogger("hairpass.comp")


def run(graph: Graph, frames: list[int] | None = None, output=None, png=None, display: str = "sRGB",
        layers: tuple[str, ...] = ("",), proxy: float = 1.0, roi=None, progress: bool = True,
        compression: str = "zip") -> list[Path]:
    """Evaluate ``graph`` for each frame (None: one still) and write the results.

    ``output``: EXR file or pattern for the output node's ``layers`` (``compression``, lossless, as
    hairpass.exr.LOSSLESS names them); ``png``: a preview of it through
    ``display``; besides these every Write node in the graph runs. Returns the files written. Each
    file is written whole or not at all, so a failed frame leaves the earlier ones intact.
    """
    writes = graph.writes()
    if output is None and png is None and not writes:
        raise GraphError("nothing to write: give an output (-o) or add a Write node to the graph")
    graph.check()
    written: list[Path] = []
    frames_ = [None] if not frames else list(frames)
    for f in tqdm(frames_, desc="comp", unit="frame", disable=not progress or not frames, leave=True):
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
        for w in writes:
            graph.evaluate(w, frame=f, roi=roi, proxy=proxy)
            written.append(frame_path(graph[w]["file"], f))
        log.info("frame %s: %d nodes computed, cache %.0f MiB", f, sum(graph.computed.values()),
                 graph.cache.bytes / 2**20)
        graph.cache.clear()  # a frame's results are of no use to the next one
    return written
