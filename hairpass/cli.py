"""The ``hairpass`` command. Each subcommand lives in its stage's module, which provides
``add_arguments(parser)`` and ``run(args) -> int``. Only the module of the subcommand being run is
imported (so ``hairpass --help`` and one stage's command do not load every stage): the one place where
the project's own imports wait. Errors become one line on stderr and a non-zero exit, never a traceback.
"""

from __future__ import annotations

import argparse
import atexit
import importlib
import logging
import os
import sys
import time

IMPORTED = time.perf_counter()   # for start-up timings where /proc is not there

# numpy's products here are small (4x4 transforms, a few thousand rows): OpenBLAS's threads would spin on
# after each one, taking a core from llvmpipe's (interleaved A/B: 0.5-1 s less CPU a 30k frame). Before
# numpy's first import; a value the user set stays, and the write-behind and farm workers inherit it.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from . import __version__, limits
from .errors import HairpassError

DESCRIPTION = ("Short hair and fur: groom control hairs on a skin, interpolate them at render time, render "
               "float passes and composite them. Each command below has its own --help.")

# subcommand -> (module, one-line help); the contract of shared/DESIGN.md
COMMANDS = {
    "demo": ("hairpass.demo", "the built-in creature, groomed, rendered and composited"),
    "groom": ("hairpass.groom.cli", "control hairs on a skin OBJ -> control-hair file"),
    "interpolate": ("hairpass.interpolate.cli", "control-hair file -> hair as RIB, USD or .npz"),
    "render": ("hairpass.shots.cli", "render a scene's passes to float EXR"),
    "rib": ("hairpass.ribscene", "the whole scene as RIB for a RenderMan-compliant renderer"),
    "comp": ("comp.cli", "run a compositing graph (or the Shake preset) over frames"),
    "review": ("hairpass.review", "pictures of the passes for review"),
}


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The whole command line; ``only``: import just that subcommand's module for its options (the
    others keep their one-line help), so ``hairpass render`` does not import the compositor."""
    p = argparse.ArgumentParser(prog="hairpass", description=DESCRIPTION)
    p.add_argument("--version", action="version", version=f"hairpass {__version__}")
    p.add_argument("-v", "--verbose", action="store_true", help="say more (GL renderer, timings)")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, (module, help_) in COMMANDS.items():
        sp = sub.add_parser(name, help=help_, description=help_)
        sp.set_defaults(_module=module)
        if only is not None and name != only:
            continue
        try:
            mod = importlib.import_module(module)
        except ImportError as e:
            sp.set_defaults(_missing=str(e))
            continue
        mod.add_arguments(sp)
        limits.add_arguments(sp)
    return p


def _subcommand(argv: list[str]) -> str:
    """The subcommand named in ``argv`` (the first word that is one), or "" for none."""
    for a in argv:
        if a in COMMANDS:
            return a
        if not a.startswith("-"):
            break
    return ""


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser(_subcommand(argv)).parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="hairpass: %(message)s", stream=sys.stderr)
    limits.apply_arguments(args)
    return run_guarded(lambda: importlib.import_module(args._module).run(args), args)


def entry() -> None:
    """The installed command: :func:`main`, then out without tearing the interpreter down, as clang's
    ``-disable-free`` does: the exit handlers run and the streams and logs are flushed, but the frame's
    arrays, the GL context and every module are left to the system to take back (0.1-0.2 s of a 3 s
    render). Every file is already whole by then: written to a temporary name and renamed."""
    code = main()
    try:
        atexit._run_exitfuncs()
        logging.shutdown()
        sys.stdout.flush()
        sys.stderr.flush()
    except BaseException:   # a closed pipe on flush: say so by the exit code, as the interpreter would
        code = code or 120
    os._exit(code)


def run_guarded(fn, args=None) -> int:
    """Run ``fn``; turn hairpass and OS errors into one line and an exit code."""
    if args is not None and getattr(args, "_missing", None):
        print(f"hairpass: error: {args.command} is not available ({args._missing})", file=sys.stderr)
        return 2
    try:
        return int(fn() or 0)
    except HairpassError as e:
        print(f"hairpass: error: {e}", file=sys.stderr)
        return 1
    except OSError as e:
        name = f"{e.filename}: " if getattr(e, "filename", None) else ""
        print(f"hairpass: error: {name}{e.strerror or e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("hairpass: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
