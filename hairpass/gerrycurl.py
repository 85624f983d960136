"""The ``gerrycurl`` command (thesis §5.3): control hairs in, RIB Curves out.

``gerrycurl f controlHairs.xml [options]``  RIB on standard output (ASCII; ``--binary``, ``--gzip``).
``gerrycurl``  RenderMan's RunProgram procedural: for each line ``detail datablock`` on standard input
(the datablock being the control file's name, optionally followed by the same options, e.g.
``controlHairs.xml --hairs-per-pixel 4``) answer with RIB and then one byte ``\\377``, flushed; loop
until end of input. An error is reported on standard error and answered with an empty (but well
formed) RIB block and ``\\377``, so the renderer's stream never breaks.
"""

from __future__ import annotations

import argparse
import gzip
import logging
import math
import os
import shlex
import sys

from . import controlfile, limits, rib
from .errors import HairpassError, InputError
from .files import input_file
from .interpolate import iter_interpolate
from .interpolate.cli import add_mode_arguments, options_from_args
from .numtext import strict_float

END = b"\377"
log = logging.getLogger("gerrycurl")


class _DatablockParser(argparse.ArgumentParser):
    """A datablock's options: argparse that raises instead of printing (a RunProgram's standard output
    is the renderer's RIB stream: help or usage text there would break it) and has no -h."""

    def error(self, message):
        raise InputError(f"bad options in the datablock: {message} (a datablock is the control file's name, "
                         "then options of gerrycurl f)")

    def exit(self, status=0, message=None):
        raise InputError(f"bad options in the datablock: {(message or '').strip() or 'exit requested'}")

    def print_help(self, file=None):
        raise InputError("no help in a datablock: run `gerrycurl --help` in a terminal")

    print_usage = print_help


def _parser(datablock: bool = False) -> argparse.ArgumentParser:
    """gerrycurl's command line; ``datablock``: the parser of a RunProgram request's options."""
    cls = _DatablockParser if datablock else argparse.ArgumentParser
    p = cls(prog="gerrycurl", description=__doc__.split("\n")[0], add_help=not datablock, allow_abbrev=False,
            formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("mode", nargs="?", choices=["f"], help="f: read FILE, write RIB to stdout")
    p.add_argument("file", nargs="?", help="control-hair file (.xml or compact)")
    p.add_argument("--binary", action="store_true", help="RIB binary encoding")
    p.add_argument("--gzip", action="store_true", help="gzip the RIB stream (f mode)")
    p.add_argument("-v", "--verbose", action="store_true")
    add_mode_arguments(p)
    if not datablock:
        limits.add_arguments(p)
    return p


class _Cache:
    """The last control file read, kept while its size and mtime stay the same (one per frame)."""

    def __init__(self):
        self.key = None
        self.ch = None

    def get(self, path):
        st = os.stat(input_file(path, "control-hair file"))
        key = (os.path.abspath(path), st.st_size, st.st_mtime_ns)
        if key != self.key:
            self.ch, self.key = controlfile.read(path), key
        return self.ch


def emit(out, ch, args, detail: float | None = None, archive: bool = False) -> int:
    options = options_from_args(args, lod_detail=detail if args.hairs_per_pixel else None)
    return rib.write_stream(out, iter_interpolate(ch, options), binary=args.binary, archive=archive)


def run_program(stdin, stdout, base_args, parser=None) -> int:
    """Answer RunProgram requests until end of input; returns the number of failed requests.

    Each request is checked whole (its detail, its datablock's options, the control file) before any
    of its RIB is written; a bad one is answered with an empty block and said on standard error."""
    cache = _Cache()
    failed = 0
    parser = _parser(datablock=True)
    for raw in stdin:
        line = raw.decode("utf-8", "replace").strip()
        if not line:
            continue
        try:
            detail_text, _, block = line.partition(" ")
            try:
                detail = strict_float(detail_text)
            except ValueError:
                raise InputError(f"the detail {detail_text[:40]!r} is not a number: a request is "
                                 "`detail datablock`") from None
            if not (math.isfinite(detail) and detail >= 0):
                raise InputError(f"the detail {detail_text[:40]!r} must be a finite number >= 0 (the bound's "
                                 "area in pixels)")
            try:
                words = shlex.split(block)
            except ValueError as e:
                raise InputError(f"the datablock {block[:60]!r} does not split into words ({e})") from None
            if not words:
                raise HairpassError("the datablock is empty: give the control-hair file's name")
            args = parser.parse_args(["f", words[0], *words[1:]], namespace=argparse.Namespace(**vars(base_args)))
            if not args.file or args.file.startswith("-"):
                raise InputError(f"the datablock {block[:60]!r} does not start with the control file's name")
            emit(stdout, cache.get(args.file), args, detail=detail)
        except (HairpassError, OSError) as e:
            failed += 1
            msg = " ".join(str(e).split())
            print(f"gerrycurl: error: {msg}", file=sys.stderr, flush=True)
            stdout.write(b"AttributeBegin\nAttributeEnd\n")
        stdout.write(END)
        stdout.flush()
    return failed


def main(argv: list[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    limits.apply_arguments(args)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="gerrycurl: %(message)s", stream=sys.stderr)
    out = sys.stdout.buffer
    if args.mode is None:
        if args.file:
            parser.error("a file needs the f mode: gerrycurl f controlHairs.xml")
        run_program(sys.stdin.buffer, out, args)
        return 0
    if not args.file:
        parser.error("f mode needs a file: gerrycurl f controlHairs.xml")
    try:
        ch = controlfile.read(args.file)
        if args.gzip:
            with gzip.GzipFile(fileobj=out, mode="wb", compresslevel=1, mtime=0) as z:
                emit(z, ch, args, archive=True)
        else:
            emit(out, ch, args, archive=True)
        out.flush()
    except HairpassError as e:
        print(f"gerrycurl: error: {e}", file=sys.stderr)
        return 1
    except BrokenPipeError:
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
