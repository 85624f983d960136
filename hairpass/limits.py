"""What one input may cost: every limit in one place, with the flags and variables that raise it.

A farm runs hairpass on files made by other tools and other people. Before a stage allocates, it
estimates what its input will cost — hairs from density × area, pixels from a resolution or a crop,
texels from a shadow resolution, a blur's kernel, the bytes a compressed file unpacks to — and refuses
with the figure when it is over the limit::

    controlHairs.xml: would grow 3.1e+10 hairs, over the limit of 4e+06; lower the density
    (or the rest areas), or raise the limit with --max-hairs or HAIRPASS_MAX_HAIRS

The defaults keep an input of any size under about a minute and a few GB. A limit is raised for one
command with its flag (``hairpass render --max-hairs 5e7 ...``, every subcommand takes every flag) or
for a shell, a farm or a CI job with its environment variable (``HAIRPASS_MAX_HAIRS=5e7``). A flag
sets the variable in its process, so the processes it starts (farm workers, the EXR writer) keep it.
``0`` means no limit.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from .errors import InputError


@dataclass(frozen=True)
class Limit:
    """One limit: its ``name`` (``hairs``), the ``default``, what is counted (``what``), the usual fix,
    and the flag and environment variable that raise it (made from the name)."""

    name: str
    default: float
    what: str
    fix: str
    unit: str = ""

    @property
    def units(self) -> str:
        return self.unit or self.name

    @property
    def flag(self) -> str:
        return f"--max-{self.name.replace('_', '-')}"

    @property
    def env(self) -> str:
        return f"HAIRPASS_MAX_{self.name.upper()}"

    def value(self) -> float:
        """The limit in force: the environment variable's, else the default (0: none)."""
        raw = os.environ.get(self.env, "").strip()
        if not raw:
            return self.default
        try:
            v = float(raw)
        except ValueError:
            raise InputError(f"{self.env}={raw!r}: not a number; give the most {self.what} allowed "
                             "(e.g. 1e7), or 0 for no limit") from None
        if not v >= 0:
            raise InputError(f"{self.env}={raw!r}: give a number >= 0 (0: no limit)")
        return v


LIMITS: dict[str, Limit] = {l.name: l for l in [
    Limit("hairs", 4_000_000, "hairs one file or groom may grow (interpolated or guard hairs; 120 bytes "
          "each as interpolated hair; 3 M hairs render at 1080p in under 4 GiB)",
          "lower the density (or the rest areas)"),
    Limit("pixels", 4096 * 4096, "pixels of one picture (a camera resolution, an EXR's data window, a "
          "comp node's size); a render holds ~44 floats a pixel", "lower the resolution or the size"),
    Limit("texels", 8192 * 8192, "texels of a scene's shadow maps, all its lights together (about 12 bytes "
          "each while a map is built)", "lower shadow_resolution"),
    Limit("fragments", 1e9, "fragments one frame's hair may draw, as the renderer estimates them before "
          "drawing (the demo's hairs at 1920x1080: 78 a hair, 1.5e7 in all)",
          "check the hair widths and the camera (hair far wider than a pixel), or lower the resolution"),
    Limit("filter", 2e10, "multiply-adds of one blur (pixels × channels × kernel taps; 1080p RGBA at "
          "size 80 is 1.1e10)", "lower the blur's size", "multiply-adds"),
    Limit("unpacked", 2 << 30, "bytes a compressed input (gzip RIB, compact control file, .npy map) may "
          "unpack to", "check the file: a small file that unpacks to this much is damaged or hostile", "bytes"),
]}


def limit(name: str) -> float:
    """The value of limit ``name`` in force (0: none)."""
    return LIMITS[name].value()


def check(name: str, amount: float, what: str, path=None, line: int | None = None, fix: str | None = None,
          key: tuple | None = None):
    """Refuse ``amount`` of limit ``name`` when it is over: an InputError naming the file, the figure,
    the limit and both fixes. ``what`` says what the amount is (``"would grow 3.1e+10 hairs"`` reads
    best with the figure in it: give the text before the figure, e.g. ``"would grow"``)."""
    lim = LIMITS[name]
    most = lim.value()
    if most and not amount <= most:   # NaN is over too
        raise InputError(f"{what} {amount:.3g} {lim.units}, over the limit of {most:.3g}; {fix or lim.fix}, or raise "
                         f"the limit with {lim.flag} or {lim.env}", path, line, key)


def add_arguments(p) -> None:
    """Every limit as a flag of an argparse parser (``--max-hairs N``)."""
    g = p.add_argument_group("limits (0: none; also set by HAIRPASS_MAX_<NAME>)")
    for lim in LIMITS.values():
        g.add_argument(lim.flag, type=_amount(lim), default=None, metavar="N", dest=f"max_{lim.name}",
                       help=f"most {lim.what} (default {lim.default:.3g})")


def _amount(lim: Limit):
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            v = -1.0
        if not v >= 0:
            import argparse
            raise argparse.ArgumentTypeError(f"{text!r}: give the most {lim.name} allowed, a number >= 0 "
                                             "(0: no limit)")
        return v
    return parse


def apply_arguments(args) -> None:
    """Put the limits given as flags into the environment (this process and those it starts)."""
    for lim in LIMITS.values():
        v = getattr(args, f"max_{lim.name}", None)
        if v is not None:
            os.environ[lim.env] = repr(float(v))


def markdown_table() -> str:
    """The limits as the README's table."""
    rows = ["| limit | default | flag | variable | counts |", "|---|---|---|---|---|"]
    for l in LIMITS.values():
        rows.append(f"| {l.name} | {int(l.default):,} | `{l.flag}` | `{l.env}` | {l.what} |")
    return "\n".join(rows) + "\n"
