"""The ``[hair]`` section: where a group of hair comes from, how it is grown, scaled and shaded.

One ``[hair]`` table is one :class:`Hair`; so is each ``[[hair]]`` table of a scene with several named
groups (body, mane, whiskers), each with its own sources, opacity, interpolation and shading. Every
group is drawn into the same per-pixel fragment lists and the same shadow maps: groups hide and shadow
each other as one head of hair.

The interpolation keys (smooth roots, clumping, level of detail) are declared here and read by
gerrycurl's :class:`hairpass.interpolate.InterpolateOptions` as they are (one declaration, two tables);
a ``[hair.shading]`` sub-table holds the group's own ``[shading]`` keys.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ..errors import InputError
from ..param import Parameters, param

RESERVED = ("skin",)   # names the Cryptomatte layers give to what is not hair


@dataclass(frozen=True)
class Hair(Parameters):
    """The ``[hair]`` section, or one ``[[hair]]`` group; paths resolved against the scene file's folder.

    opacity: (root, tip) factors multiplying the hairs' own opacity; shading: the group's own
    :class:`~hairpass.scene.Shading` (the scene's ``[shading]`` with its ``[hair.shading]`` keys
    replaced), or None for the scene's.
    """

    where: ClassVar[str] = "[hair]"
    # keys that came with named groups: while at their defaults they are left out of the scene's digest
    # and of the hair cache's key, so a scene written before them keeps its hash and its cache entries
    ADDED: ClassVar[tuple[str, ...]] = ("name", "shading", "lit_layers", "smooth_roots", "phong_alpha", "clump",
                                        "clump_size", "clump_rate", "clump_noise", "lod_fraction",
                                        "lod_hairs_per_pixel", "lod_band")
    # what a group is, not how its hairs are made: never in the cache's key
    LOOK: ClassVar[tuple[str, ...]] = ("name", "shading", "lit_layers")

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
    name: str | None = param("str", None, "the group's name: letters, digits and _ (names its Cryptomatte "
                                          "matte and its layers; default: hair, or hair1, hair2, … for "
                                          "[[hair]] in the file's order; `skin` is the skin's)")
    shading: object = param("table", None, "the group's own shading: a [hair.shading] sub-table of [shading] "
                                           "keys, each replacing the scene's [shading] key for this group")
    lit_layers: bool = param("bool", False, "write this group's own lit_diffuse_<light>_<group> and "
                                            "lit_specular_<light>_<group> layers (its share of the lit layers)")
    smooth_roots: str = param("str", "", '"" (flat triangles, the thesis), "pn" (curved PN triangles) or "phong"',
                              choices=("", "pn", "phong"), cli="--smooth-roots")
    phong_alpha: float = param("float", 0.5, "Phong tessellation shape factor", lo=0.0, hi=1.0,
                               cli="--phong-alpha")
    clump: float = param("float", 0.0, "clump strength: 1 pulls tips onto the clump centre hair", lo=0.0, hi=1.0,
                         cli="--clump")
    clump_size: float = param("float", 0.02, "clump spacing on the skin, object space", lo=0.0, lo_open=True,
                              cli="--clump-size")
    clump_rate: float = param("float", 1.0, "pull along the length ∝ (i/3)^rate: larger = only the tips clump",
                              lo=0.0, lo_open=True, cli="--clump-rate")
    clump_noise: float = param("float", 0.3, "per-clump random reduction of the strength", lo=0.0, hi=1.0,
                               cli="--clump-noise")
    lod_fraction: float | None = param("float", None, "keep this fraction f of the hairs (none: all)", lo=0.0,
                                       hi=1.0, lo_open=True, cli="--lod")
    lod_hairs_per_pixel: float | None = param(
        "float", None, "pick f per triangle for this many hairs per pixel² (seen by lod_camera, the scene's "
        "camera in a scene file, or RunProgram's lod_detail)", lo=0.0, lo_open=True, cli="--hairs-per-pixel")
    lod_band: float = param("float", 0.1, "rank width over which hairs near the cut thin out", lo=0.0, hi=1.0,
                            cli="--lod-band")

    def _where(self) -> str:
        return f"[[hair]] {self.name}:" if isinstance(self.name, str) and self.name != "hair" else self.where

    def validate(self):
        if self.control and self.rib:
            raise InputError(f"{self._where()} has both control and rib: give one")
        if self.name is not None:
            if not self.name.replace("_", "").isalnum() or not self.name.isascii():
                raise InputError(f"[hair] name = {self.name!r}: use letters, digits and _ only (it names "
                                 f"mattes and layers)")
            if self.name in RESERVED:
                raise InputError(f"[hair] name = {self.name!r}: '{self.name}' names the skin's matte; "
                                 f"call the group something else")

    def finish(self):
        if self.name is None:
            object.__setattr__(self, "name", "hair")

    @property
    def has_hair(self) -> bool:
        return bool(self.control or self.rib or self.curves)

    def options(self) -> dict:
        """Everything but the paths and the look: what, besides the files' contents, makes the hairs (a
        cache key). Keys of :attr:`ADDED` at their defaults are left out (old keys stay the same)."""
        out = {}
        for p in self.declared():
            v = getattr(self, p.name)
            if p.kind in ("path", "paths") or p.name in self.LOOK or (p.name in self.ADDED and v == p.default):
                continue
            out[p.name] = v
        return out

    def interpolation(self) -> dict:
        """The interpolation's keyword arguments for gerrycurl's options (InterpolateOptions), besides
        the camera that ``lod_hairs_per_pixel`` needs."""
        return {k: getattr(self, k) for k in ("seed", "params", "smooth_roots", "phong_alpha", "clump",
                                               "clump_size", "clump_rate", "clump_noise", "lod_fraction",
                                               "lod_hairs_per_pixel", "lod_band")}
