"""TOML files read with errors that name their line: tomllib gives line numbers for syntax errors only.

:func:`read` reads a TOML file (UTF-8, syntax, nesting: InputErrors naming the file); :func:`placed`
gives an error about a key (``InputError.key``) its line in the text; :func:`key_line` finds the line of a key path — ``("camera", "fov")``, ``("light", 1, "intensity")``
for the second ``[[light]]`` table, ``("groom", "length")`` — by following the table headers and the
``key = value`` lines (dotted and quoted keys too), so an error about a value can name its line.
"""

from __future__ import annotations

import re
import tomllib

from .errors import InputError
from .files import read_input

_HEADER = re.compile(r"^\s*(\[\[?)\s*([^\]]+?)\s*\]\]?\s*(?:#.*)?$")
_KEY = re.compile(r"^\s*((?:[A-Za-z0-9_-]+|\"[^\"]*\"|'[^']*')(?:\s*\.\s*(?:[A-Za-z0-9_-]+|\"[^\"]*\"|'[^']*'))*)\s*=")


def _parts(dotted: str) -> tuple[str, ...]:
    out = []
    for m in re.finditer(r"\"([^\"]*)\"|'([^']*)'|([A-Za-z0-9_-]+)", dotted):
        out.append(next(g for g in m.groups() if g is not None))
    return tuple(out)


def key_line(text: str, key: tuple) -> int | None:
    """The 1-based line where ``key`` (table names, array-of-tables indices, the key) is set, or its
    table's header line when the key itself is not written; None when neither is found."""
    want = tuple(str(k) for k in key)
    table: tuple[str, ...] = ()
    arrays: dict[tuple, int] = {}
    best, best_len = None, 0
    for lineno, line in enumerate(text.splitlines(), 1):
        m = _HEADER.match(line)
        if m:
            name = _parts(m.group(2))
            if m.group(1) == "[[":
                i = arrays.get(name, -1) + 1
                arrays[name] = i
                table = name + (str(i),)
            else:
                table = name
            here = table
        else:
            m = _KEY.match(line)
            if not m:
                continue
            here = table + _parts(m.group(1))
        n = len(here)
        if n > best_len and want[:n] == here:
            best, best_len = lineno, n
            if n == len(want):
                break
    return best


def read(path, what: str) -> tuple[str, dict]:
    """(the text, the tables) of the TOML file ``path`` (``what`` names it in errors: "scene file")."""
    try:
        text = read_input(path, what).decode("utf-8")
    except UnicodeDecodeError as e:
        raise InputError(f"not UTF-8 text (byte {e.start}): a {what} is TOML, UTF-8", path) from None
    try:
        return text, tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise InputError(f"not valid TOML: {e}", path) from None
    except RecursionError:
        raise InputError("not valid TOML: nested too deeply", path) from None
    except ValueError as e:   # an integer of more digits than Python converts (4300)
        raise InputError(f"not valid TOML: {' '.join(str(e).split())[:120]}", path) from None


def placed(e: InputError, path, text: str) -> InputError:
    """``e`` with the line of its key in ``text`` (and ``path``), when it names no line yet."""
    if e.line is None and e.key:
        return e.at(path, key_line(text, e.key))
    return e
