"""One typed parameter, declared once where the code reads it (Mitsuba's parameter tables).

Every parameter a user can set is a :class:`Param`: its name, kind, default, range and meaning. The scene
file's sections (:mod:`hairpass.scene`), the groom (:mod:`hairpass.groom.params`), the interpolation
options (:class:`hairpass.interpolate.InterpolateOptions`) and the compositor's nodes declare theirs this
way; the docs' tables are made from the declarations (``python -m hairpass.doc``) and a test keeps the
two equal.

A frozen dataclass declares its fields with :func:`param` and derives from :class:`Parameters`: each
field is then checked (and made canonical: floats as ``float``, vectors as tuples) when the value is
made, and :meth:`Parameters.from_table` reads it from a TOML table, naming the key and the file in its
errors.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

from .errors import InputError

# kind -> what a value of it is, as an error or a table says it
KINDS = {
    "float": "a finite number",
    "int": "an integer (64-bit)",
    "bool": "true or false",
    "str": "a string",
    "path": "a file path (a string)",
    "paths": "a file path or a list of them",
    "strs": "a list of strings",
    "vec3": "three numbers",
    "colour": "three numbers (linear RGB)",
    "rgb": "a number or three numbers (R, G, B)",
    "size": "two positive integers (width, height)",
    "opacity": "a number, or two (root, tip)",
    "box": "four integers (x0, y0, x1, y1)",
    "interval": "two numbers (from, to)",
    "table": "a table (a TOML sub-table)",
    "object": "a Python object",
}


class ParamError(ValueError):
    """Why a value does not fit its :class:`Param` (``reason``); the caller names where it came from."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


FLOAT_MAX = 3.4028234663852886e38   # float32's largest: every value may end up in a float32 array
# the edge of the world: a position beyond it is refused (skins, hair, cameras, lights). Farther, the
# renderer's float32 depths and the shadow maps' depth ranges lose every digit that tells points apart
COORD_MAX = 1e9
INT_RANGE = (-(2 ** 63), 2 ** 63 - 1)   # int64's


def _real(v) -> bool:
    """A finite number that float32 holds (a huge integer is not one: ``10**400`` has no float)."""
    if not isinstance(v, numbers.Real) or isinstance(v, bool):
        return False
    try:
        return math.isfinite(v) and abs(float(v)) <= FLOAT_MAX
    except OverflowError:
        return False


def _integer(v) -> bool:
    return isinstance(v, numbers.Integral) and not isinstance(v, bool) and INT_RANGE[0] <= v <= INT_RANGE[1]


def _sequence(v, n: int | None = None) -> bool:
    return isinstance(v, (list, tuple)) and (n is None or len(v) == n)


def _number_text(x) -> str:
    return f"{x:g}" if isinstance(x, float) else str(x)


@dataclass(frozen=True)
class Param:
    """One typed parameter, documented once.

    kind: a key of :data:`KINDS`; default: its value when not given (None: optional, no value);
    doc: its meaning, as the docs' tables say it; lo, hi: the range (inclusive unless ``lo_open`` /
    ``hi_open``; None: unbounded), checked per component for vectors; choices: the values allowed
    (of a ``str``, or of each item of a ``strs``); mappable: the groom may give it as a map;
    cli: the command-line flag that sets it, where there is one.
    """

    name: str
    kind: str
    default: Any
    doc: str
    lo: float | None = None
    hi: float | None = None
    choices: tuple | None = None
    lo_open: bool = False
    hi_open: bool = False
    mappable: bool = False
    cli: str = ""

    def __post_init__(self):
        if self.kind not in KINDS:
            raise TypeError(f"parameter {self.name}: unknown kind {self.kind!r}")

    def check(self, v):
        """The canonical value of ``v`` (floats as float, vectors and lists as tuples), or a
        :class:`ParamError` saying why not. None is allowed where the default is None."""
        if v is None and self.default is None:
            return None
        k = self.kind
        if k == "object":
            return v
        if k == "table":   # a sub-table as read (a dict), or what its owner made of it
            if isinstance(v, (list, tuple, str, bool, numbers.Number)):
                raise ParamError(f"expected {KINDS[k]}")
            return v
        if hasattr(v, "tolist"):   # numpy scalars and arrays as Python values
            v = v.tolist()
        if k == "float":
            if not _real(v):
                raise ParamError(f"expected {KINDS[k]}")
            v = float(v)
        elif k == "int":
            if not _integer(v):
                raise ParamError(f"expected {KINDS[k]}")
            v = int(v)
        elif k == "bool":
            if not isinstance(v, bool):
                raise ParamError(f"expected {KINDS[k]}")
        elif k in ("str", "path"):
            if not isinstance(v, str):
                raise ParamError(f"expected {KINDS[k]}")
        elif k in ("paths", "strs"):
            if k == "paths" and isinstance(v, str):
                v = (v,)
            if not _sequence(v) or not all(isinstance(x, str) for x in v):
                raise ParamError(f"expected {KINDS[k]}")
            v = tuple(v)
        elif k in ("vec3", "colour", "rgb", "opacity"):
            n = 2 if k == "opacity" else 3
            if k in ("rgb", "opacity") and _real(v):
                v = (v,) * n
            if not _sequence(v, n) or not all(_real(x) for x in v):
                raise ParamError(f"expected {KINDS[k]}" + ("" if k in ("rgb", "opacity") else ", finite"))
            v = tuple(float(x) for x in v)
        elif k == "size":
            if not _sequence(v, 2) or not all(_integer(x) and x > 0 for x in v):
                raise ParamError(f"expected {KINDS[k]}")
            v = tuple(int(x) for x in v)
        elif k == "box":
            if not _sequence(v, 4) or not all(_integer(x) for x in v):
                raise ParamError(f"expected {KINDS[k]}")
            v = tuple(int(x) for x in v)
        elif k == "interval":
            if not _sequence(v, 2) or not all(_real(x) for x in v) or v[0] > v[1]:
                raise ParamError(f"expected {KINDS[k]}, from <= to")
            v = tuple(float(x) for x in v)
        if self.choices is not None:
            bad = [x for x in (v if k == "strs" else (v,)) if x not in self.choices]
            allowed = ", ".join(repr(c) for c in self.choices)
            if bad:
                raise ParamError(f"unknown {bad}; each must be one of {allowed}" if k == "strs" else
                                 f"expected one of {allowed}")
        if self.lo is not None or self.hi is not None:
            for x in (v if isinstance(v, tuple) else (v,)):
                if not self.within(x):
                    raise ParamError(f"out of range {self.interval()} (default {self._default_text()})")
        return v

    def within(self, x) -> bool:
        lo, hi = self.lo, self.hi
        return not ((lo is not None and (x < lo or (self.lo_open and x == lo)))
                    or (hi is not None and (x > hi or (self.hi_open and x == hi))))

    def interval(self) -> str:
        """The range as an interval: ``[0, 1]``, ``(0, ∞)``, ``[0, 0.5)``."""
        lo = "(-∞" if self.lo is None else ("(" if self.lo_open else "[") + _number_text(self.lo)
        hi = "∞)" if self.hi is None else _number_text(self.hi) + (")" if self.hi_open else "]")
        return f"{lo}, {hi}"

    def range(self) -> str:
        """The range as the docs' tables say it: ``≥ 0``, ``> 0``, ``[0, 1]``, ``a · b`` (choices), or ''."""
        if self.choices is not None:
            return " · ".join(str(c) if c != "" else '""' for c in self.choices)
        if self.lo is None and self.hi is None:
            return ""
        if self.hi is None:
            return f"{'>' if self.lo_open else '≥'} {_number_text(self.lo)}"
        if self.lo is None:
            return f"{'<' if self.hi_open else '≤'} {_number_text(self.hi)}"
        return self.interval()

    def describe(self) -> str:
        """What a value must be, in words (the compositor's messages)."""
        s = KINDS[self.kind]
        if self.choices:
            s += " among " + ", ".join(repr(c) for c in self.choices)
        if self.lo is not None or self.hi is not None:
            s += f" in [{'-inf' if self.lo is None else self.lo}, {'inf' if self.hi is None else self.hi}]"
        return s

    def _default_text(self) -> str:
        return value_text(self.default)


def value_text(v) -> str:
    """A value as the docs' tables and messages write it: ``0.35``, ``[1, 1, 1]``, ``"zip"``, ``true``, ``—``."""
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (tuple, list)):
        return "[" + ", ".join(f'"{x}"' if isinstance(x, str) else value_text(x) for x in v) + "]"
    if isinstance(v, float):
        return f"{v:g}"
    return f'"{v}"' if isinstance(v, str) else str(v)


def param(kind: str, default, doc: str, **kw) -> Any:
    """A dataclass field declared as a :class:`Param` (its name is the field's): ``kw`` as Param's."""
    info = dict(kind=kind, default=default, doc=doc, **kw)
    if isinstance(default, list):
        raise TypeError("give a list default as a tuple (a frozen value)")
    return dataclasses.field(default=default, metadata={"param": info})


def same_as(cls, name: str) -> Any:
    """A dataclass field declared exactly as ``cls``'s field ``name``: one declaration that two tables
    read (the scene's ``[hair]`` interpolation keys are gerrycurl's options)."""
    f = next(f for f in dataclasses.fields(cls) if f.name == name)
    return dataclasses.field(default=f.default, metadata={"param": dict(f.metadata["param"])})


class Parameters:
    """A frozen dataclass whose fields are :func:`param` s: each value is checked and made canonical as
    the object is made (:meth:`check`), so a value that exists is valid.

    ``where`` names the table in errors (``"[render]"``). Subclasses add checks that span fields in
    :meth:`validate` and may convert canonical values (tuples to arrays) in :meth:`finish`.
    """

    where: ClassVar[str] = ""

    def __post_init__(self):
        for p in self.declared():
            try:
                value = p.check(getattr(self, p.name))
            except ParamError as e:
                raise InputError(f"{self._where()} {p.name} = {short_repr(getattr(self, p.name))}: {e.reason}".lstrip(),
                                 key=(p.name,)) from None
            object.__setattr__(self, p.name, value)
        self.validate()
        self.finish()

    def _where(self) -> str:
        return self.where

    def validate(self) -> None:
        """Checks that span fields; raise InputError naming the keys and the fix (``key=("name",)``: the
        key whose line a reader of the file should point at)."""

    def finish(self) -> None:
        """Convert canonical values into what the code uses (``object.__setattr__``)."""

    @classmethod
    def declared(cls) -> tuple[Param, ...]:
        """The declarations, in field order."""
        got = cls.__dict__.get("_param_list")
        if got is None:
            got = tuple(Param(f.name, **f.metadata["param"]) for f in dataclasses.fields(cls)
                        if "param" in f.metadata)
            cls._param_list = got
        return got

    @classmethod
    def declaration(cls, name: str) -> Param:
        return next(p for p in cls.declared() if p.name == name)

    @classmethod
    def read_table(cls, table, path=None, where: str | None = None) -> dict:
        """The canonical values of a TOML table, defaults filled in; unknown keys and bad values are
        an InputError naming the key and the file. Paths stay as written."""
        return read_table(table, cls.declared(), where or cls.where, path)

    @classmethod
    def from_table(cls, table=None, path=None, base=None, **given):
        """An instance from a TOML table (``given`` adds or overrides values); paths resolved against
        ``base`` (default: ``path``'s folder, when ``path`` is a file). Errors name the file."""
        values = cls.read_table(table or {}, path)
        values.update(given)
        if base is None and path is not None and Path(path).suffix:
            base = Path(path).parent
        return cls.from_values(values, path, base)

    @classmethod
    def from_values(cls, values: dict, path=None, base=None):
        """An instance from canonical values (:meth:`read_table`'s), paths resolved against ``base``."""
        if base is not None:
            values = resolve_paths(values, cls.declared(), base)
        try:
            return cls(**values)
        except InputError as e:
            if e.path is not None or path is None:
                raise
            raise e.at(path) from None


def read_table(table, params, where: str, path=None) -> dict:
    """``table`` (a dict from TOML) checked against ``params``: canonical values, defaults filled in."""
    if not isinstance(table, dict):
        raise InputError(f"{where} must be a table", path)
    decl = {p.name: p for p in params}
    out = {}
    for key, value in table.items():
        p = decl.get(key)
        if p is None:
            raise InputError(f"unknown key '{key}' in {where} (known: {', '.join(decl)})", path, key=(key,))
        try:
            out[key] = p.check(value)
        except ParamError as e:
            raise InputError(f"{where} {key} = {short_repr(value)}: {e.reason}", path, key=(key,)) from None
    for p in params:
        out.setdefault(p.name, p.default)
    return out


def short_repr(value, most: int = 80) -> str:
    """``repr(value)`` cut to ``most`` characters (a message stays one readable line)."""
    text = repr(value)
    text = text.replace("\n", "\\n")
    return text if len(text) <= most else text[:most - 3] + "..."


def resolve_paths(values: dict, params, base) -> dict:
    """``values`` with each ``path`` / ``paths`` value made relative to ``base`` (empty ones kept)."""
    out = dict(values)
    for p in params:
        v = out.get(p.name)
        if p.kind == "path" and v:
            out[p.name] = str(Path(base) / v)
        elif p.kind == "paths" and v:
            out[p.name] = tuple(str(Path(base) / x) for x in v)
    return out


COLUMNS = {
    "key": lambda p: f"`{p.name}`",
    "type": lambda p: p.kind,
    "default": lambda p: f"`{value_text(p.default)}`" if p.default is not None else "—",
    "range": lambda p: p.range(),
    "map": lambda p: "yes" if p.mappable else "",
    "CLI": lambda p: f"`{p.cli}`" if p.cli else "",
    "meaning": lambda p: p.doc.replace("|", "/"),
}


def markdown_table(params, columns=("key", "type", "default", "range", "meaning")) -> str:
    """The parameters as a Markdown table (the docs hold these; ``python -m hairpass.doc`` makes them)."""
    rows = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for p in params:
        rows.append("| " + " | ".join(COLUMNS[c](p) for c in columns) + " |")
    return "\n".join(rows) + "\n"
