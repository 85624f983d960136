"""The groom parameters (thesis §4.2): every one documented once, here, where the code reads it.

A groom file is TOML with a ``[groom]`` table (DESIGN's keys and the rest of §4.2 beside them) and a
``[guard]`` table (guard hairs, §2.2/§3.2). Every key is optional. A *mappable* parameter may be given as

- a constant: ``length = 0.08`` (``root_colour = [0.25, 0.16, 0.1]``);
- a texture looked up by the skin's UV: ``length = { value = 0.08, texture = "length.png" }``;
- painted per vertex, from the OBJ's vertex colours: ``length = { value = 0.08, vertex_colour = true }``;
- painted per vertex, from a value file: ``length = { value = 0.08, file = "length.txt" }`` (one number
  per line, or a ``.npy``, one value or RGB triple per vertex in the OBJ's vertex order).

The map multiplies the value, so black means zero (no hair for density, zero length) and white means
the value itself (thesis: "black areas ... zero length and white areas ... maximum length"). Scalar
parameters read a colour map's luminance (Rec. 709) unless ``channel = "r" | "g" | "b"`` says which.
Textures are sRGB-encoded 8/16-bit images or float images; ``linear = true`` skips the decoding.

``PARAMS`` and ``GUARD_PARAMS`` are the tables (of :class:`hairpass.param.Param`); ``docs/groom.md``'s
tables are made from them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError
from ..param import Param, ParamError, short_repr, markdown_table
from .. import tomltext


P = Param
PARAMS: dict[str, Param] = {p.name: p for p in [
    P("density", "float", 400.0, "hairs per unit of rest-pose area (interpolated hairs per triangle = density x rest area); black = none", lo=0, mappable=True),
    P("length", "float", 0.08, "Lmax: maximum hair length, object-space units", lo=0, mappable=True),
    P("length_random", "float", 0.3, "R_freq: L = Lmax - f_r(p+S) * R_freq * Lmax (0: every hair is Lmax)", lo=0, hi=1, mappable=True),
    P("seed", "int", 1, "S: added to the point id p to seed f_r (a different creature from the same model)"),
    P("root_width", "float", 0.002, "hair width at the root, object space", lo=0, mappable=True),
    P("tip_width", "float", 0.0005, "hair width at the tip, object space", lo=0, mappable=True),
    P("root_colour", "colour", (0.25, 0.16, 0.1), "linear RGB colour at the root", lo=0, mappable=True),
    P("tip_colour", "colour", (0.6, 0.48, 0.33), "linear RGB colour at the tip", lo=0, mappable=True),
    P("root_opacity", "float", 1.0, "opacity at the root", lo=0, hi=1, mappable=True),
    P("tip_opacity", "float", 1.0, "opacity at the tip", lo=0, hi=1, mappable=True),
    P("bend", "float", 0.45, "bend strength: the tip turns by bend x 90 degrees toward the bend direction", lo=-2, hi=2, mappable=True),
    P("bend_rolloff", "float", 1.0, "bend roll-off rho: the turn along the hair is w(s) = 1 - (1-s)^(1+rho); 0 = a circular arc, larger = bent near the root, straight after", lo=0, hi=20, mappable=True),
    P("bend_random", "float", 0.3, "bend = bend * (1 - f_r * bend_random), like length", lo=0, hi=1, mappable=True),
    P("orientation", "float", 0.0, "rotation of the hair about the root normal, degrees (turns the bend direction)", lo=-360, hi=360, mappable=True),
    P("orientation_random", "float", 20.0, "random spread of the orientation, degrees: + (f_r - 0.5) * orientation_random", lo=0, hi=360, mappable=True),
    P("twist", "float", 0.0, "twist strength, turns about the hair's own axis from root to tip (curliness)", lo=-4, hi=4, mappable=True),
    P("twist_rolloff", "float", 0.0, "twist roll-off rho, the same w(s) as the bend's", lo=0, hi=20, mappable=True),
    P("twist_random", "float", 0.0, "twist = twist * (1 - f_r * twist_random)", lo=0, hi=1, mappable=True),
    P("comb_normals", "bool", True, "grow along the animated model's normals (vn of the frame OBJ; the thesis' trick: comb them in another tool); false: along the surface normal"),
    P("comb_direction", "vec3", (0.0, -1.0, 0.0), "comb vector, object space of the rest pose: the hair leans and bends toward its projection on the skin; [0, 0, 0] = none"),
    P("comb_map", "path", "", "comb map: a texture (by UV) whose RGB*2-1 is an object-space comb direction; replaces comb_direction"),
    P("comb_strength", "float", 0.3, "how far the hair leans toward the comb: growth = normalize((1-c) n + c t_comb); 1 = flat on the skin", lo=0, hi=1, mappable=True),
    P("save_params", "bool", False, "write the per-point groom parameters (param-* attributes: length, bend, twist, orientation, directions, frame) for gerrycurl's parameter-space mode; doubles the XML"),
    P("preview_hairs", "int", 3000, "the OTL's 'visual speed': hairs drawn by --preview", lo=1),
]}

GUARD_PARAMS: dict[str, Param] = {p.name: p for p in [
    P("density", "float", 6.0, "guard hairs per unit of rest-pose area (0 = none); bypass interpolation, go straight to the curves", lo=0),
    P("length", "float", 0.15, "Lmax of the guard hairs", lo=0),
    P("length_random", "float", 0.4, "R_freq of the guard hairs", lo=0, hi=1),
    P("seed", "int", 7, "seed of the guard hairs' own streams"),
    P("root_width", "float", 0.004, "guard hair width at the root", lo=0),
    P("tip_width", "float", 0.0008, "guard hair width at the tip", lo=0),
    P("root_colour", "colour", None, "linear RGB at the root; unset: the [groom]'s root colour where the guard "
      "hair grows (its map or paint included) x root_shade", lo=0),
    P("tip_colour", "colour", None, "linear RGB at the tip; unset: the [groom]'s tip colour there x tip_shade", lo=0),
    P("root_shade", "float", 0.5, "unset root_colour: the guard hair's root as this fraction of the fur's colour",
      lo=0),
    P("tip_shade", "float", 0.75, "unset tip_colour: the guard hair's tip as this fraction of the fur's colour",
      lo=0),
    P("opacity", "float", 1.0, "opacity, root and tip", lo=0, hi=1),
    P("bend", "float", 0.35, "bend strength (as [groom])", lo=-2, hi=2),
    P("bend_rolloff", "float", 0.5, "bend roll-off (as [groom])", lo=0, hi=20),
    P("bend_random", "float", 0.5, "bend randomness (as [groom])", lo=0, hi=1),
    P("orientation_random", "float", 40.0, "orientation spread, degrees", lo=0, hi=360),
    P("twist", "float", 0.0, "twist, turns", lo=-4, hi=4),
    P("comb_strength", "float", 0.2, "lean toward [groom]'s comb (direction or map)", lo=0, hi=1),
]}


@dataclass(frozen=True)
class MapSpec:
    """A mappable parameter's value: constant x (texture | vertex colours | value file), or the constant."""
    value: object
    texture: Path | None = None
    vertex_colour: bool = False
    file: Path | None = None
    channel: str = "luma"
    linear: bool = False

    @property
    def constant(self) -> bool:
        return self.texture is None and not self.vertex_colour and self.file is None


@dataclass(frozen=True)
class GroomParams:
    """The parsed groom: name -> value (plain values, or MapSpec for mappable ones)."""
    groom: dict
    guard: dict
    path: str = ""

    def __getitem__(self, name):
        return self.groom[name]


def _check_value(p: Param, v, path, where, key):
    try:
        return p.check(v)
    except ParamError as e:
        raise InputError(f"{where}{p.name} = {short_repr(v)}: {e.reason} ({p.doc})", path, key=key) from None


_MAP_KEYS = {"value", "texture", "vertex_colour", "file", "channel", "linear"}


# a map's keys -> (what the value must be, its test)
_MAP_TYPES = {"texture": ("a file path (a string)", lambda x: isinstance(x, str)),
              "file": ("a file path (a string)", lambda x: isinstance(x, str)),
              "vertex_colour": ("true or false", lambda x: isinstance(x, bool)),
              "linear": ("true or false", lambda x: isinstance(x, bool)),
              "channel": ('"luma", "r", "g" or "b"', lambda x: x in ("luma", "r", "g", "b"))}


def _parse_table(table: dict, spec: dict[str, Param], path, section: str, base: Path) -> dict:
    if not isinstance(table, dict):
        raise InputError(f"[{section}] must be a table", path, key=(section,))
    for k in table:
        if k not in spec:
            raise InputError(f"unknown key '{k}' in [{section}] (known: {', '.join(spec)})", path, key=(section, k))
    out = {}
    for name, p in spec.items():
        v = table.get(name, p.default)
        where = f"[{section}] "
        key = (section, name)
        if isinstance(v, dict):
            if not p.mappable:
                raise InputError(f"{where}{name} cannot be mapped: give a constant ({p.doc})", path, key=key)
            extra = set(v) - _MAP_KEYS
            if extra:
                raise InputError(f"{where}{name}: unknown map key(s) {sorted(extra)} (known: {sorted(_MAP_KEYS)})",
                                 path, key=key)
            for k, (what, ok) in _MAP_TYPES.items():
                if k in v and not ok(v[k]):
                    raise InputError(f"{where}{name}: {k} = {short_repr(v[k])}, expected {what}", path, key=key)
            sources = [k for k in ("texture", "vertex_colour", "file") if v.get(k)]
            if len(sources) > 1:
                raise InputError(f"{where}{name}: give one of texture, vertex_colour, file (found {sources})", path,
                                 key=key)
            tex = v.get("texture")
            fil = v.get("file")
            out[name] = MapSpec(value=_check_value(p, v.get("value", p.default), path, where, key),
                                texture=(base / tex) if tex else None,
                                vertex_colour=bool(v.get("vertex_colour", False)),
                                file=(base / fil) if fil else None, channel=v.get("channel", "luma"),
                                linear=bool(v.get("linear", False)))
        else:
            val = _check_value(p, v, path, where, key)
            out[name] = MapSpec(val) if p.mappable else val
    if spec is PARAMS and out["comb_map"]:
        out["comb_map"] = str(base / out["comb_map"])
    return out


def load_params(source=None) -> GroomParams:
    """Parse a groom: a TOML path, a dict of ``{"groom": {...}, "guard": {...}}``, or None (defaults).

    Unknown keys and out-of-range values are an InputError naming the key, the range and the file.
    """
    path, base = "", Path.cwd()
    if source is None:
        data = {}
    elif isinstance(source, GroomParams):
        return source
    elif isinstance(source, dict):
        data = source
    else:
        path = str(source)
        base = Path(source).resolve().parent
        text, data = tomltext.read(source, "groom file")
        try:
            return _parse(data, path, base)
        except InputError as e:
            raise tomltext.placed(e, path, text) from None
    return _parse(data, path, base)


def _parse(data: dict, path: str, base: Path) -> GroomParams:
    for k in data:
        if k not in ("groom", "guard"):
            raise InputError(f"unknown table [{k}] (a groom file has [groom] and [guard])", path or None, key=(k,))
    return GroomParams(groom=_parse_table(data.get("groom", {}), PARAMS, path or None, "groom", base),
                       guard=_parse_table(data.get("guard", {}), GUARD_PARAMS, path or None, "guard", base),
                       path=path)


def table_markdown(spec: dict[str, Param]) -> str:
    """The parameter table as Markdown (docs/groom.md holds it; ``python -m hairpass.doc`` writes it)."""
    return markdown_table(spec.values(), ("key", "type", "default", "range", "map", "meaning"))
