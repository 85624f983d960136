"""``hairpass render SCENE.toml -o out.####.exr [--frames 1-24] [--resume] [--workers N] [--scheduler URL]
[--dashboard]``."""

from __future__ import annotations

import argparse

from ..errors import InputError
from ..files import parse_frames
from ..memory import reuse_freed_memory
from . import render_shot


def add_arguments(p: argparse.ArgumentParser):
    p.add_argument("scene", metavar="SCENE.toml", help="the scene file")
    p.add_argument("-o", "--output", required=True, metavar="out.####.exr",
                   help="EXR per frame; #### is the frame number (a plain name for a still)")
    p.add_argument("--frames", metavar="1-24", help="frames: 1-24, 1-24x2, 7, 1,5,9 (default: one still)")
    p.add_argument("--resume", action="store_true",
                   help="skip frames whose EXR is already complete (readable, every pass, right size)")
    farm = p.add_mutually_exclusive_group()
    farm.add_argument("--workers", type=int, default=0, metavar="N",
                      help="render on a local Dask cluster of N worker processes")
    farm.add_argument("--scheduler", metavar="tcp://HOST:8786", help="render on a running Dask cluster")
    p.add_argument("--dashboard", action="store_true",
                   help="serve the local farm's Dask dashboard on port 8787 (needs bokeh) and print its address")
    cache = p.add_mutually_exclusive_group()
    cache.add_argument("--cache", metavar="DIR",
                       help="cache folder of interpolated hair and shadow maps (default $XDG_CACHE_HOME/hairpass/hairs)")
    cache.add_argument("--no-cache", action="store_true", help="interpolate every frame and build every shadow map, store nothing")
    p.add_argument("--cache-size", type=float, default=10.0, metavar="GB",
                   help="the cache folder's budget: the least recently used entries (hair, shadow maps) are deleted past it (default 10; 0: no limit)")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress bar on stderr (default: when stderr is a terminal)")
    p.add_argument("--stats", metavar="FILE.json",
                   help="write each frame's timings (start-up, load, skin, hair, EXR write, ...) to this JSON file")


def process_age() -> float:
    """Seconds since this process started (Linux: from /proc; elsewhere since hairpass was imported)."""
    import os
    import time

    try:
        with open("/proc/self/stat") as f:
            start_ticks = int(f.read().rpartition(")")[2].split()[19])
        with open("/proc/uptime") as f:
            uptime = float(f.read().split()[0])
        return uptime - start_ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        from .. import cli

        return time.perf_counter() - cli.IMPORTED


def run(args) -> int:
    reuse_freed_memory()  # frame after frame of the same sizes
    frames = parse_frames(args.frames) if args.frames else None
    cache = False if args.no_cache else (args.cache or True)
    if args.cache_size < 0:
        raise InputError(f"--cache-size {args.cache_size:g}: give a size in GB, or 0 for no limit")
    cache_size = int(args.cache_size * 2**30) or None
    startup = process_age()
    result = render_shot(args.scene, args.output, frames, resume=args.resume, workers=args.workers,
                         scheduler=args.scheduler, cache=cache, progress=args.progress,
                         dashboard=args.dashboard, cache_size=cache_size)
    if args.stats:
        _write_stats(args.stats, result, startup)
    result.raise_for_failures()
    return 0


def _write_stats(path, result, startup: float):
    import dataclasses
    import json

    from ..files import write_text

    frames = [{k: v for k, v in dataclasses.asdict(r).items() if k not in ("code",)} for r in result.results]
    from .. import readahead

    write_text(path, json.dumps({"startup_s": startup, "shot_s": result.seconds, "skipped": result.skipped,
                                 "read_ahead": readahead.taken, "frames": frames}, indent=1, default=str))
