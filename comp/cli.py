"""``hairpass comp``: run a graph file, or a preset (the Shake tree, or the exact one), over a frame range.

    hairpass comp GRAPH.json -o comp.####.exr [--frames 1-24]
    hairpass comp --preset shake -i out.####.exr -o comp.####.exr [--frames 1-24] [--save-graph graph.json]
    hairpass comp --preset exact -i out.####.exr -o comp.####.exr     (the lit layers summed: the beauty)
                  [--png comp.####.png] [--set bright_key.value=0.5] [--compression zstd] [--workers 2]
"""

from __future__ import annotations

import json
import sys

from hairpass.errors import InputError
from hairpass.exr import LOSSLESS
from hairpass.files import parse_frames
from hairpass.memory import reuse_freed_memory

from . import batch, fileformat, presets
from .graph import GraphError


def add_arguments(p):
    p.add_argument("graph", nargs="?", help="a graph file (JSON), or none with --preset")
    p.add_argument("--preset", choices=sorted(presets.PRESETS),
                   help="a built-in graph: shake = the thesis' Shake tree; exact = the lit layers summed "
                        "(renders with \"lit\" in [render] layers), the beauty to float precision")
    p.add_argument("-i", "--input", help="the passes EXR (pattern) the preset reads, e.g. out.####.exr")
    p.add_argument("-o", "--output", help="EXR file or pattern for the output node (comp.####.exr)")
    p.add_argument("--frames", help="frames: 1-24, 1-24x2, 7 or 1,5,9 (without: one still)")
    p.add_argument("--png", help="also a PNG/JPEG preview per frame through --display (comp.####.png)")
    p.add_argument("--display", default="sRGB", choices=["sRGB", "Rec.709", "ACES"], help="preview display")
    p.add_argument("--lights", help="the preset's lights, comma separated (default: from the input's layers)")
    p.add_argument("--save-graph", metavar="GRAPH.json", help="write the graph (after --set) to a file")
    p.add_argument("--set", action="append", default=[], metavar="NODE.PARAM=VALUE",
                   help="change a parameter before running (VALUE is JSON, or a plain string)")
    p.add_argument("--proxy", type=float, default=1.0, help="evaluate at this scale, in (0, 1]")
    p.add_argument("--compression", default="zip", metavar="NAME",
                   help="-o's EXR compression, lossless: zip (default), zips, piz, rle, zstd (fast, needs "
                        "OpenEXR >= 3.4 to read), none")
    p.add_argument("--threads", type=int, default=None, metavar="N",
                   help="threads computing strips of the picture (default: every core)")
    p.add_argument("--workers", type=int, default=0, metavar="N",
                   help="composite the frames on a local farm of N processes (as hairpass render --workers)")
    p.add_argument("--scheduler", metavar="tcp://HOST:8786", help="composite the frames on a running Dask cluster")
    p.add_argument("--no-progress", action="store_true",
                   help="no progress bar (there is one only when stderr is a terminal; -v logs a line per frame)")


def _apply_set(g, spec: str):
    key, eq, raw = spec.partition("=")
    node, dot, param = key.partition(".")
    if not eq or not dot:
        raise GraphError(f"--set '{spec}': write NODE.PARAM=VALUE, e.g. bright_key.value=0.5")
    try:
        value = json.loads(raw)
    except (json.JSONDecodeError, RecursionError):
        value = raw
    if node not in g.nodes:
        raise GraphError(f"--set '{spec}': no node '{node}' in the graph; its nodes: {', '.join(g.nodes)}")
    g[node].set(**{param: value})


def run(args) -> int:
    """The command; an error without a file of its own (a node's) names the graph file."""
    try:
        return _run(args)
    except InputError as e:
        if e.path is None and args.graph:
            raise e.at(args.graph) from None
        raise


def _run(args) -> int:
    if bool(args.graph) == bool(args.preset):
        raise GraphError("give a graph file or --preset shake|exact (one of them)")
    if args.preset:
        if not args.input:
            raise GraphError(f"--preset {args.preset} needs the passes to read: -i out.####.exr")
        lights = [l for l in args.lights.split(",") if l] if args.lights else None
        g = presets.PRESETS[args.preset](args.input, lights)
    else:
        if args.input or args.lights:
            raise GraphError("-i and --lights are for --preset; a graph file names its own inputs")
        g = fileformat.load(args.graph)
    for s in args.set:
        _apply_set(g, s)
    if args.compression not in LOSSLESS:
        raise GraphError(f"--compression {args.compression}: use a lossless one: {', '.join(LOSSLESS)}")
    if args.workers < 0:
        raise GraphError(f"--workers {args.workers}: give 0 (no farm) or more")
    if args.threads is not None:
        if args.threads < 1:
            raise GraphError(f"--threads {args.threads}: give 1 or more")
        g.threads = args.threads
    g.check()
    if args.save_graph:
        fileformat.save(g, args.save_graph)
    if args.output is None and args.png is None and not g.writes():
        if args.save_graph:
            return 0
        raise GraphError("nothing to write: give -o comp.####.exr (or --png, or a graph with Write nodes)")
    frames = parse_frames(args.frames) if args.frames else None
    reuse_freed_memory()  # frame after frame of the same sizes
    written = batch.run(g, frames, args.output, args.png, args.display, proxy=args.proxy,
                        progress=False if args.no_progress else None, compression=args.compression, workers=args.workers,
                        scheduler=args.scheduler)
    if getattr(args, "verbose", False):
        for w in written:
            print(w, file=sys.stderr)
    return 0
