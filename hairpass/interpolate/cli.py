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

from .. import controlfile, rib, usd
from ..errors import InputError
from ..files import atomic_path, frame_path, has_pattern, parse_frames
from ..model import Hairs
from ..param import value_text
from . import InterpolateOptions, interpolate, iter_interpolate

log = logging.getLogger("hairpass.interpolate")
SUFFIXES = (".rib", ".gz", ".usd", ".usda", ".usdc", ".npz")


def add_mode_arguments(p: argparse.ArgumentParser):
    """The interpolation options that have a flag; defaults and help from :class:`InterpolateOptions`."""
    g = p.add_argument_group("interpolation")
    decl = InterpolateOptions.declaration

    def value(name, kind, **kw):   # a flag with a value: its flag, default and meaning as declared
        o = decl(name)
        g.add_argument(o.cli, type=kind, default=o.default, help=f"{o.doc} (default {value_text(o.default)})", **kw)

    def switch(name, help_):
        g.add_argument(decl(name).cli, action="store_true", help=help_)

    value("seed", int)
    switch("backend", "use the numpy reference instead of the Dr.Jit kernel")
    value("smooth_roots", str, choices=["pn", "phong"])
    value("phong_alpha", float)
    value("clump", float)
    value("clump_size", float)
    value("clump_rate", float)
    value("clump_noise", float)
    value("lod_fraction", float, metavar="F")
    value("lod_hairs_per_pixel", float)
    value("lod_band", float)
    switch("params", decl("params").doc)
    switch("guard", "leave the control file's guard hairs out")


def options_from_args(args, **extra):
    return InterpolateOptions(
        seed=args.seed, backend="numpy" if args.numpy else "jit", smooth_roots=args.smooth_roots,
        phong_alpha=args.phong_alpha,
        clump=args.clump, clump_size=args.clump_size, clump_rate=args.clump_rate,
        clump_noise=args.clump_noise, lod_fraction=args.lod, lod_hairs_per_pixel=args.hairs_per_pixel,
        lod_band=args.lod_band, params=args.params, guard=not args.no_guard, **extra)


def mode_flags(options: dict) -> list[str]:
    """The command-line flags (gerrycurl's, ``hairpass interpolate``'s) that set ``options`` (name →
    value, as :meth:`hairpass.scene.Hair.interpolation` gives them): one for each value not at its default."""
    out = []
    for name, v in options.items():
        o = InterpolateOptions.declaration(name)
        if v == o.default or not o.cli:
            continue
        out += [o.cli] if o.kind == "bool" else [o.cli, value_text(v).strip('"')]
    return out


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
    try:
        with np.load(path, allow_pickle=False) as z:
            return Hairs(**{fl.name: z[fl.name] for fl in fields(Hairs)}).validate()
    except (KeyError, ValueError, TypeError, OSError) as e:
        raise InputError(f"not a hairpass hair .npz ({e})", path) from e


def write_hairs(path, ch, options, binary=False, gzip=None) -> int:
    """Interpolate ``ch`` and write the hairs by the suffix of ``path``; returns the hair count."""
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
