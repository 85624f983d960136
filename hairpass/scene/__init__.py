"""The scene file (TOML) as one typed boundary: a frozen, checked value per section.

``load(path)`` (or ``from_dict(raw)``) returns a :class:`Scene` of

==============  ======================  =============================================================
``camera``      :class:`Camera`          ``[camera]``
``lights``      tuple of :class:`Light`  ``[[light]]``, in order, each with its shadow map's keys
``skin``        :class:`Skin` or None    ``[skin]`` (None: the hair is rendered alone)
``hair``        :class:`Hair`            ``[hair]`` (with named groups: the first ``[[hair]]``)
``groups``      tuple of :class:`Hair`   ``[[hair]]``, in order: every named group of hair (also
                                         :attr:`Scene.hair_groups`, which is ``(hair,)`` for a ``[hair]``)
``render``      :class:`RenderSettings`  ``[render]``, the renderer's own settings
``shading``     :class:`Shading`         ``[shading]``
==============  ======================  =============================================================

Each section is declared once, in its module of this package, key by key (:func:`hairpass.param.param`:
kind, default, range, meaning); the docs' tables are made from those declarations. The keys of
``shared/DESIGN.md`` are a contract. An unknown section or key, a bad type or a value out of range is
an error naming the key and the file; relative paths are resolved against the scene file's folder.

The stages import these sections; nothing here imports a stage.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import limits, tomltext
from ..errors import InputError
from .camera import Camera
from .hair import Hair
from .light import MAX_LIGHTS, Light
from .render import RenderSettings
from .shading import LOBES, Shading
from .skin import Skin

__all__ = ["Scene", "load", "from_dict", "Camera", "Light", "Skin", "Hair", "RenderSettings", "Shading",
           "SECTIONS"]

# section name -> its declaration; "light" is an array of tables
SECTIONS = {"camera": Camera, "light": Light, "skin": Skin, "hair": Hair, "render": RenderSettings,
            "shading": Shading}
ALWAYS = ("camera", "render", "shading")   # sections a scene has (and its digest holds) even when not written


@dataclass(frozen=True)
class Scene:
    """A loaded scene: one frozen value per section (see the module's table).

    ``hair`` is the one ``[hair]`` table; a scene of named groups (``[[hair]]`` tables) has them all in
    ``groups`` (and its first as ``hair``): read :attr:`hair_groups`, which is both. ``path``: the scene file ("<scene>" for a dict); ``source_hash``: see :meth:`digest`.
    """

    camera: Camera = Camera()
    lights: tuple[Light, ...] = ()
    skin: Skin | None = None
    hair: Hair = Hair()
    groups: tuple[Hair, ...] = ()
    render: RenderSettings = RenderSettings()
    shading: Shading = Shading()
    path: str = ""
    source_hash: str = ""

    @property
    def hair_groups(self) -> tuple[Hair, ...]:
        """Every group of hair, in order: the ``[[hair]]`` tables, or the one ``[hair]``."""
        return self.groups or (self.hair,)

    def shading_of(self, group: Hair) -> Shading:
        """The shading a group's hair is shaded with: its own, or the scene's ``[shading]``."""
        return group.shading if group.shading is not None else self.shading

    def group_lobes(self) -> dict[str, dict]:
        """Each named group → the lobe keys (:data:`~hairpass.scene.shading.LOBES`) its shading sets
        apart from ``[shading]``, as JSON values (the EXR's ``hairGroupShading``: Relight shades each
        group with them); empty for a scene without named groups."""
        out = {}
        for g in self.groups:
            sh = self.shading_of(g)
            out[g.name] = {k: [float(x) for x in v] if isinstance(v, tuple) else float(v)
                           for k in LOBES if (v := getattr(sh, k)) != getattr(self.shading, k)}
        return out

    def digest(self) -> str:
        """A hash of the scene's content (EXR metadata): of the file's tables as validated, defaults
        filled in and paths as written, so it names the scene wherever its folder is. A scene changed in
        Python (``dataclasses.replace``) keeps the hash of the file it came from; one made without a
        file gets a hash of its sections."""
        if self.source_hash:
            return self.source_hash
        own = {"camera": self.camera, "lights": self.lights, "skin": self.skin, "render": self.render,
               "shading": self.shading}
        tables = {k: [dataclasses.asdict(x) for x in v] if k == "lights" else
                  _table(type(v), dataclasses.asdict(v)) if v is not None else None for k, v in own.items()}
        groups = [_hair_table({f.name: getattr(g, f.name) for f in dataclasses.fields(g)
                               if not (f.name == "name" and g.name == "hair" and not self.groups)})
                  for g in self.hair_groups]
        tables["hair"] = groups if self.groups else groups[0]
        return _hash(tables)


def _plain(x):
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return _plain(dataclasses.asdict(x))
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return x.tolist()
    return x


def _hash(tables: dict) -> str:
    return hashlib.sha256(json.dumps(_plain(tables), sort_keys=True).encode()).hexdigest()[:16]


def _table(cls, values: dict) -> dict:
    """A section's table as the digest holds it: the keys a section added after scenes were written
    (its ``ADDED``) left out while at their defaults, so that a scene written before them keeps its hash."""
    added = getattr(cls, "ADDED", ())
    return {k: v for k, v in values.items() if not (k in added and v == cls.declaration(k).default)}


def _hair_table(values: dict) -> dict:
    return _table(Hair, values)


def _hair_tables(raw, shading_table: dict, path, base) -> tuple[list[dict], list[Hair]]:
    """The ``[hair]`` table or ``[[hair]]`` tables as the digest holds them, and their groups: named
    (default ``hair``, or ``hair1``, ``hair2``, ... for an array), each ``[hair.shading]`` sub-table
    read over the scene's ``[shading]``."""
    many = isinstance(raw, list)
    tables, groups = [], []
    for i, table in enumerate(raw if many else [raw]):
        if not isinstance(table, dict):
            raise InputError("[hair] must be a table" + (" (each [[hair]])" if many else ""), path)
        where = "[[hair]]" if many else "[hair]"
        values = Hair.read_table({k: v for k, v in table.items() if k != "shading"}, path, where)
        name = values["name"] or (f"hair{i + 1}" if many else "hair")
        sub = table.get("shading")
        if sub is not None:
            if not isinstance(sub, dict):
                raise InputError(f"{where} {name}: shading must be a table ([hair.shading])", path)
            values["shading"] = {k: v for k, v in Shading.read_table(sub, path, f"{where} {name} shading").items()
                                 if k in sub}
        tables.append(_hair_table(values))
        values["name"] = name
        shading = None if sub is None else Shading.from_values({**shading_table, **values["shading"]}, path, base)
        group = Hair.from_values({**values, "shading": shading}, path, base)
        if any(g.name == group.name for g in groups):
            raise InputError(f"two [[hair]] groups named '{group.name}'", path)
        groups.append(group)
    return tables, groups


def _light_name(table, i: int) -> str:
    """A light's name as the file gives it (default: light1, light2, ... in order), for messages."""
    name = table.get("name") if isinstance(table, dict) else None
    return name if isinstance(name, str) and name else f"light{i + 1}"


@contextmanager
def _keys(*table):
    """An InputError raised inside has its key (relative to the table) prefixed with the table's path."""
    try:
        yield
    except InputError as e:
        if e.key is not None and e.key[:len(table)] != table:
            e.key = table + tuple(e.key)
        elif e.key is None:
            e.key = table
        raise


def load(path) -> Scene:
    """Read and validate a scene file."""
    path = Path(path)
    text, raw = tomltext.read(path, "scene file")
    try:
        return from_dict(raw, path)
    except InputError as e:
        raise tomltext.placed(e, path, text) from None


def from_dict(raw: dict, path: Path | str = "<scene>") -> Scene:
    """Validate a scene given as a dict (as TOML would give it); paths relative to ``path``'s folder."""
    path = Path(path)
    base = path.parent
    tables: dict = {}
    for name, table in raw.items():
        if name not in SECTIONS:
            raise InputError(f"unknown section [{name}] (known: {', '.join(SECTIONS)})", path, key=(name,))
        if name == "light":
            lights = table if isinstance(table, list) else [table]
            tables[name] = []
            for i, t in enumerate(lights):
                with _keys("light", i):
                    tables[name].append(Light.read_table(t, path, f"[[light]] {_light_name(t, i)}:"))
        elif name != "hair":   # read below, over the scene's [shading]
            with _keys(name):
                tables[name] = SECTIONS[name].read_table(table, path)
    for name in ALWAYS:
        tables.setdefault(name, SECTIONS[name].read_table({}, path))
    groups: list[Hair] = []
    if "hair" in raw:
        with _keys("hair"):
            hair_tables, groups = _hair_tables(raw["hair"], tables["shading"], path, base)
        tables["hair"] = hair_tables if isinstance(raw["hair"], list) else hair_tables[0]
    sections = {}
    for name, t in tables.items():
        if name not in ("light", "hair"):
            with _keys(name):
                sections[name] = SECTIONS[name].from_values(t, path, base)
    if len(tables.get("light", [])) > MAX_LIGHTS:
        raise InputError(f"{len(tables['light'])} [[light]] tables: a scene has at most {MAX_LIGHTS} (the shaders' "
                         "HP_MAX_LIGHTS); render the lights in several scenes and add the passes in the comp",
                         path, key=("light", MAX_LIGHTS))
    lights = []
    for i, t in enumerate(tables.get("light", [])):
        with _keys("light", i):
            light = Light.from_values({**t, "name": _light_name(t, i)}, path, base)
        if any(x.name == light.name for x in lights):
            raise InputError(f"two lights named '{light.name}': give each [[light]] its own name", path,
                             key=("light", i, "name"))
        lights.append(light)
    limits.check("texels", sum(l.shadow_resolution ** 2 for l in lights if l.shadow != "none"),
                 f"the {len(lights)} lights' shadow maps are", path, fix="lower shadow_resolution or use fewer "
                 "shadowed lights", key=("light",))
    digest = {name: t if name in ("light", "hair") else _table(SECTIONS[name], t) for name, t in tables.items()}
    return Scene(lights=tuple(lights), path=str(path), source_hash=_hash(digest),
                 hair=groups[0] if groups else Hair(),
                 groups=tuple(groups) if isinstance(raw.get("hair"), list) else (),
                 **{k: sections[k] for k in ("camera", "skin", "render", "shading") if k in sections})
