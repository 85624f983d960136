"""Hair from other tools, by file extension: the scene's ``[hair] curves`` list.

| extension | reader |
|---|---|
| ``.hair`` | Cem Yuksel's HAIR format (:mod:`hairpass.hairfile`) |
| ``.usd`` ``.usda`` ``.usdc`` | USD BasisCurves (:func:`hairpass.usd.read`) |
| ``.rib`` | RenderMan Curves (:func:`hairpass.rib.read_curves`) |
"""

from __future__ import annotations

import importlib
from pathlib import Path

from .errors import InputError
from .files import input_file
from .model import Hairs

# extension -> (module, function)
READERS = {
    ".hair": ("hairpass.hairfile", "read"),
    ".usd": ("hairpass.usd", "read"),
    ".usda": ("hairpass.usd", "read"),
    ".usdc": ("hairpass.usd", "read"),
    ".rib": ("hairpass.rib", "read_curves"),
}


def reader(path):
    """The function that reads ``path``, chosen by its extension."""
    ext = Path(path).suffix.lower()
    if ext not in READERS:
        raise InputError(f"hair curves of type '{ext or '(none)'}' cannot be read; "
                         f"use one of {', '.join(READERS)}", path)
    module, name = READERS[ext]
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as e:
        raise InputError(f"no reader for '{ext}' files in this installation ({e})", path) from e


def load(path) -> Hairs:
    """Read hair curves from ``path`` (by extension) as validated :class:`~hairpass.model.Hairs`."""
    path = input_file(path, "hair curves file")
    hairs = reader(path)(path)
    if not isinstance(hairs, Hairs):
        raise TypeError(f"{path}: the reader returned {type(hairs).__name__}, not Hairs")
    return hairs.validate()


def load_all(paths) -> Hairs:
    """Every file of a ``[hair] curves`` list, concatenated in order."""
    return Hairs.concat([load(p) for p in paths])
