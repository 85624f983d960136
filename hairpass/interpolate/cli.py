"""``hairpass interpolate controlHairs.xml -o hair.rib | hair.usda | hair.usdc | hair.npz``.

The mode options are shared with the ``gerrycurl`` command (:func:`add_mode_arguments`).
"""

from __future__ import annotations

import argparse
import logging
import time
from dataclasses import fields
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..files import atomic_path, frame_path, has_pattern, parse_frames

log = logging.getLogger("hairpass.interpolate")
SUFFIXES = (".rib", ".gz", ".usd", ".usda", ".usdc", ".npz")


def add_mode_arguments(p: argparse.ArgumentParser):
    g = p.add_argument_group("interpolation")
    g.add_argument("--seed", type=int, default=0, help="global seed mixed into every triangle's stream")
    g.add_argument("--numpy", action="store_true", help="use the numpy reference instead of the Dr.Jit kernel")
    g.add_argument("--smooth-roots", choices=["pn", "phong"], default="", help="roots on a curved patch")
    g.add_argument("--clump", type=float, default=0.0, help="clump strength in [0, 1]")
    g.add_argument("--clump-size", type=float, default=0.02, help="clump spacing on the skin (object space)")
    g.add_argument("--clump-rate", type=float, default=1.0, help="clumping along the length ∝ (i/3)^rate")
    g.add_argument("--clump-noise", type=float, default=0.3, help="per-clump random strength reduction")
    g.add_argument("--lod", type=float, default=None, metavar="F", help="keep this fraction of the hairs")
    g.add_argument("--hairs-per-pixel", type=float, default=None,
                   help="level of detail from the RunProgram detail (or the scene camera)")
    g.add_argument("--lod-band", type=float, default=0.1, help="rank band over which hairs thin out")
    g.add_argument("--params", action="store_true", help="parameter-space interpolation (grow each hair)")
    g.add_argument("--no-guard", action="store_true", help="leave the control file's guard hairs out")


def options_from_args(args, **extra):
    from . import InterpolateOptions

    return InterpolateOptions(
        seed=args.seed, backend="numpy" if args.numpy else "jit", smooth_roots=args.smooth_roots,
        clump=args.clump, clump_size=args.clump_size, clump_rate=args.clump_rate,
        clump_noise=args.clump_noise, lod_fraction=args.lod, lod_hairs_per_pixel=args.hairs_per_pixel,
        lod_band=args.lod_band, params=args.params, guard=not args.no_guard, **extra).check()


def add_arguments(p: argparse.ArgumentParser):
    p.add_argument("control", help="control-hair file (.xml or compact), #### for frames")
    p.add_argument("-o", "--output", required=True, help="hair.rib (.rib.gz), hair.usda/.usdc or hair.npz")
    p.add_argument("--frames", help="frames, e.g. 1-24 (control and output names need ####)")
    p.add_argument("--binary", action="store_true", help="RIB: binary encoding")
    p.add_argument("--gzip", action="store_true", help="RIB: gzip the stream")
    add_mode_arguments(p)


def write_npz(path, hairs) -> None:
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.savez(f, **{fl.name: getattr(hairs, fl.name) for fl in fields(hairs)})


def read_npz(path):
    from ..model import Hairs

    try:
        with np.load(path, allow_pickle=False) as z:
            return Hairs(**{fl.name: z[fl.name] for fl in fields(Hairs)}).validate()
    except (KeyError, ValueError, TypeError, OSError) as e:
        raise InputError(f"not a hairpass hair .npz ({e})", path) from e


def write_hairs(path, ch, options, binary=False, gzip=None) -> int:
    """Interpolate ``ch`` and write the hairs by the suffix of ``path``; returns the hair count."""
    from . import interpolate, iter_interpolate
    from .. import rib, usd

    path = Path(path)
    suffix = path.suffix
    if suffix == ".gz" or suffix == ".rib":
        return rib.write(path, iter_interpolate(ch, options), binary=binary, gzip=gzip or suffix == ".gz")
    if suffix not in SUFFIXES:
        raise InputError(f"unknown output type '{suffix}': use one of {', '.join(SUFFIXES)}", path)
    hairs = interpolate(ch, options)
    if suffix == ".npz":
        write_npz(path, hairs)
    else:
        usd.write(path, hairs)
    return len(hairs)


def run(args) -> int:
    from .. import controlfile

    options = options_from_args(args)
    if args.frames:
        frames = parse_frames(args.frames)
        if not has_pattern(args.output):
            raise InputError(f"-o {args.output}: several frames need a #### pattern in the name")
    else:
        frames = [None]
    for frame in frames:
        src = frame_path(args.control, frame) if has_pattern(args.control) else Path(args.control)
        dst = frame_path(args.output, frame)
        t = time.perf_counter()
        ch = controlfile.read(src)
        n = write_hairs(dst, ch, options, binary=args.binary, gzip=args.gzip or None)
        log.info("%s: %d hairs -> %s in %.2f s", src, n, dst, time.perf_counter() - t)
    return 0
