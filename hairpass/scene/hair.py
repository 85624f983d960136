"""The ``[hair]`` section: where the frame's hair comes from, and how it is grown and scaled.

One ``[hair]`` table is one :class:`Hair`. It holds everything about its hair (sources, opacity, the
interpolation's seed and mode), so that named groups of hair (``[[hair]]`` tables, each with its own
shading) can later be a tuple of these.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ..errors import InputError
from ..param import Parameters, param


@dataclass(frozen=True)
class Hair(Parameters):
    """The ``[hair]`` section; paths resolved against the scene file's folder.

    opacity: (root, tip) factors multiplying the hairs' own opacity.
    """

    where: ClassVar[str] = "[hair]"

    control: str | None = param("path", None, "control-hair file (`####` pattern for animation), "
                                              "interpolated at render time: exactly the hairs gerrycurl writes")
    rib: str | None = param("path", None, "pre-interpolated Curves (a RIB archive): the cache path")
    opacity: tuple[float, float] = param("opacity", 1.0, "hair opacity: a number, or [root, tip]", lo=0.0)
    seed: int = param("int", 0, "global seed of the interpolation (0: the control file's own streams)")
    params: bool = param("bool", False, "parameter-space interpolation (gerrycurl --params, §5.4): grow each "
                                        "hair from the groom's parameters and its own randomness; the groom "
                                        "needs save_params = true")
    curves: tuple[str, ...] = param("paths", (), "more hair to render beside it: .hair (Cem Yuksel), "
                                                 ".usd/.usda/.usdc, .rib")

    def validate(self):
        if self.control and self.rib:
            raise InputError("[hair] has both control and rib: give one")

    @property
    def has_hair(self) -> bool:
        return bool(self.control or self.rib or self.curves)

    def options(self) -> dict:
        """Everything but the paths: what, besides the files' contents, makes the hairs (a cache key)."""
        return {p.name: getattr(self, p.name) for p in self.declared() if p.kind not in ("path", "paths")}
