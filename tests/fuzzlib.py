"""hairpass's own fuzz harness (issue 18): every reader fed mutations of real files, each case judged.

A *reader* (:data:`READERS`) is what a user's command does with one input: ``obj`` reads a skin and
grooms it, ``control`` reads a control-hair file and interpolates it, ``comp`` loads a graph and runs
it, and so on. Its *seeds* are files the project writes itself in a scratch folder (a groomed control
file, RIB, HAIR, USD, EXR, scenes, graphs; so a clone without ``../shared`` fuzzes too) and, where
they exist, the real files of ``../shared/data`` (Keenan Crane's Spot, Cem Yuksel's HAIR strands).

A *case* is a seed's folder with one of its files mutated (:func:`mutate`: truncation, bit flips,
inserted, deleted and duplicated bytes and lines, numbers replaced by NaN, inf, huge, negative and
odd ones — ``2_00.0``, Arabic digits —, TOML/JSON values of the wrong type, deep nesting, bad UTF-8,
XML entity attacks and bogus encodings). Cases run in worker processes (:func:`worker_main`) whose
address space is limited (``RLIMIT_AS``), one at a time with a time limit, and a case **passes** when
the reader either returns valid data (finite geometry, widths and densities >= 0, as the reader's
``valid`` check says) or raises a :class:`~hairpass.errors.HairpassError` whose message is one line
naming a file. It **fails** on any other exception (a traceback), on a message of several lines or
naming no file, on data accepted that is not valid (NaN or negative geometry), on a hang (past the
case's time), on a crash (the worker died: a native library), and on an allocation over the bound
(MemoryError under the limit).

The workers run with the limits lowered (:data:`FUZZ_LIMITS`) so that a case that hits one costs
a second, not a minute: what is tested is that every stage checks its limit before allocating.

``python tests/fuzzlib.py --cases 10000 --seed 18`` is ``make fuzz``; ``tests/test_fuzz.py`` runs a
few hundred cases per reader in ``make test``.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import random
import re
import resource
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

HERE = Path(__file__).resolve().parent
SHARED_DATA = HERE.parent.parent / "shared" / "data"   # ../shared/data beside the checkout
MAX_INPUT = 1 << 20          # every case's files stay under 1 MB (the issue's bound is for such inputs)
CASE_SECONDS = 20.0          # a case taking longer is a hang
ADDRESS_SPACE = 4 << 30      # a worker's RLIMIT_AS: its imports (~1 GiB with Dr.Jit's LLVM) and ~3 GiB for a case
# the limits the workers run with (hairpass.limits): low, so that a case at a limit stays quick
FUZZ_LIMITS = {"HAIRPASS_MAX_HAIRS": "1e6", "HAIRPASS_MAX_PIXELS": "4e6", "HAIRPASS_MAX_TEXELS": "4.2e6",
               "HAIRPASS_MAX_FILTER": "2e9", "HAIRPASS_MAX_UNPACKED": "2.7e8", "HAIRPASS_MAX_FRAGMENTS": "2e8"}


# ---------------------------------------------------------------------------------------------- seeds

@dataclass
class Seed:
    """A folder of files one case starts from: ``files`` name -> bytes, ``main`` the file the reader
    is given, ``mutable`` the files a mutation may change (``main`` most often)."""

    reader: str
    name: str
    files: dict
    main: str
    mutable: tuple = ()

    def targets(self) -> tuple:
        return self.mutable or (self.main,)


def _sphere(subdiv=1, radius=0.6):
    import numpy as np

    from hairpass import obj
    from hairpass.interpolate import synthetic
    from hairpass.model import Mesh

    P, tri = synthetic.icosphere(subdiv, radius)
    P = P.astype(np.float32)
    uv = np.stack([P[tri][..., 0] * 0.5 + 0.5, P[tri][..., 1] * 0.5 + 0.5], -1).astype(np.float32)
    return Mesh(P=P, N=obj.vertex_normals(P, tri), triangles=tri, uv=uv,
                vertex_colour=np.clip(P * 0.5 + 0.5, 0, 1).astype(np.float32), path="").validate()


def _read(p: Path) -> bytes:
    return p.read_bytes()


GROOM_TOML = """\
[groom]
density = 300.0
length = { value = 0.08, file = "length.npy" }
length_random = 0.3
seed = 1
root_width = { value = 0.002, vertex_colour = true, channel = "r" }
tip_width = 0.0005
root_colour = { value = [0.25, 0.16, 0.10], texture = "colour.png" }
tip_colour = [0.60, 0.48, 0.33]
bend = { value = 0.45, file = "bend.txt" }
comb_direction = [0.0, -1.0, 0.0]
comb_strength = 0.3
save_params = true

[guard]
density = 20.0
length = 0.15
"""

SCENE_TOML = """\
[camera]
position = [0.0, 0.5, 4.0]
look_at = [0.0, 0.3, 0.0]
up = [0.0, 1.0, 0.0]
fov = 35.0
resolution = [320, 240]
near = 0.01
far = 100.0

[[light]]
name = "key"
type = "distant"
direction = [-0.4, -1.0, -0.3]
intensity = 1.0
colour = [1.0, 1.0, 1.0]
shadow_resolution = 512

[[light]]
name = "rim"
type = "spot"
position = [0.0, 5.0, 0.0]
direction = [0.0, -1.0, 0.0]
cone_angle = 40.0
penumbra = 5.0
intensity = 0.5
shadow = "depth"

[skin]
obj = "skin.obj"
colour = [0.55, 0.42, 0.36]

[hair]
control = "control.xml"
opacity = [1.0, 0.6]

[render]
min_width = 1.0
max_segments = 16
layers = ["tangent", "v"]
compression = "zip"

[shading]
ks = 0.35
primary_exponent = 120.0
"""

RENDER_TOML = """\
[camera]
position = [0.0, 0.3, 2.5]
look_at = [0.0, 0.0, 0.0]
fov = 40.0
resolution = [32, 24]

[[light]]
name = "key"
direction = [-0.4, -1.0, -0.3]
shadow_resolution = 64

[[light]]
name = "spot"
type = "spot"
position = [0.0, 3.0, 1.0]
direction = [0.0, -1.0, -0.3]
shadow = "opacity"
shadow_resolution = 32

[skin]
obj = "skin.obj"

[hair]
control = "control.xml"
curves = ["curves.hair"]
opacity = [1.0, 0.5]

[render]
layers = ["tangent", "v"]
pool_mb = 2.0
"""

GROUPS_TOML = RENDER_TOML.replace("""[hair]
control = "control.xml"
curves = ["curves.hair"]
opacity = [1.0, 0.5]
""", """[[hair]]
name = "fur"
control = "control.xml"
opacity = [1.0, 0.5]
clump = 0.4

[[hair]]
name = "strands"
curves = ["curves.hair"]
lit_layers = true
[hair.shading]
ks = 0.8
primary_exponent = 60.0
""").replace('layers = ["tangent", "v"]', 'layers = ["tangent", "v", "lit", "cryptomatte"]')


def _render_seed(folder: Path, files: dict) -> bytes | None:
    """The groups scene rendered (a real frame's EXR, as the comp reads them), or None without GL."""
    from hairpass import render, scene

    folder.mkdir(parents=True, exist_ok=True)
    for n, b in files.items():
        (folder / n).write_bytes(b)
    try:
        render.write_frame(scene.load(folder / "scene.toml"), None, folder / "rendered.exr")
    except Exception as e:   # no EGL here: the comp's seeds are the synthetic passes alone
        print(f"fuzz: no rendered EXR seed ({type(e).__name__}: {e})", file=sys.stderr)
        return None
    return (folder / "rendered.exr").read_bytes()


RIB_EXTRA = b"""##RenderMan RIB
version 3.04
Exposure 1.0 2.2
ErrorHandler "print"
Option "searchpath" "shader" ["@"]
FrameBegin 1
WorldBegin
AttributeBegin
Declare "hair_rand" "uniform float"
Basis "bezier" 3 "bezier" 3
Curves "cubic" [4 4] "nonperiodic" "P" [0 0 0 0 0.1 0 0 0.2 0 0 0.3 0  1 0 0 1 0.1 0 1 0.2 0 1 0.3 0]
 "constantwidth" [0.01] "Cs" [1 0 0 1 0 0 0 1 0 0 1 0] "Os" [1 1 1 0.5 0.5 0.5 1 1 1 0.5 0.5 0.5]
 "hair_rand" [0.25 0.75]
AttributeEnd
WorldEnd
FrameEnd
"""


def build_seeds(folder: Path, real: bool = True) -> dict[str, list[Seed]]:
    """Every reader's seeds, written by the project into ``folder`` (and ``../shared/data``'s files
    when ``real`` and present)."""
    import numpy as np

    from comp import fileformat, presets
    from comp.graph import Graph
    from hairpass import controlfile, exr, hairfile, obj, rib, usd
    from hairpass.groom import groom
    from hairpass.interpolate import InterpolateOptions, interpolate

    folder.mkdir(parents=True, exist_ok=True)
    seeds: dict[str, list[Seed]] = {r: [] for r in READERS}
    skin = _sphere(1)
    obj.write(folder / "skin.obj", skin)
    skin_obj = _read(folder / "skin.obj")
    poly = (b"# polygons, negative indices, v/vt/vn corners\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 0.5\n"
            b"vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\nvn 0 0 2\ng quad\ns 1\nf 1/1/1 2/2/1 3/3/2 4/4/2\n"
            b"f -5/-4 -4/-3 -1/-2\nusemtl x\nl 1 2\n")
    seeds["obj"] += [Seed("obj", "sphere", {"skin.obj": skin_obj}, "skin.obj"),
                     Seed("obj", "polygons", {"skin.obj": poly}, "skin.obj")]
    # the groom: its TOML and the maps it names
    n = len(skin.P)
    np.save(folder / "length.npy", np.linspace(0.5, 1.0, n).astype(np.float32))
    from hairpass.image import write_srgb_png
    write_srgb_png(folder / "colour.png", np.linspace(0, 1, 8 * 8 * 3).reshape(8, 8, 3).astype(np.float32))
    groom_files = {"groom.toml": GROOM_TOML.encode(), "skin.obj": skin_obj,
                   "length.npy": _read(folder / "length.npy"), "colour.png": _read(folder / "colour.png"),
                   "bend.txt": "".join(f"{0.5 + 0.5 * (i % 2)}\n" for i in range(n)).encode()}
    seeds["groom"].append(Seed("groom", "maps", groom_files, "groom.toml",
                               ("groom.toml",) * 6 + ("length.npy", "bend.txt", "colour.png")))
    # control files: groomed, XML and compact, with params and guard hairs
    ch = groom(skin, {"groom": {"density": 300.0, "save_params": True}, "guard": {"density": 20.0}})
    controlfile.write(folder / "control.xml", ch)
    controlfile.write(folder / "control.hpc", ch)
    small = groom(skin, {"groom": {"density": 150.0}, "guard": {"density": 0.0}})
    controlfile.write(folder / "small.xml", small)
    for name in ("control.xml", "control.hpc", "small.xml"):
        seeds["control"].append(Seed("control", name, {name: _read(folder / name)}, name))
    # RunProgram: requests on stdin for small control files (a request costs its interpolation and RIB)
    tiny = _sphere(0)
    tch = groom(tiny, {"groom": {"density": 60.0, "save_params": True}, "guard": {"density": 4.0}})
    controlfile.write(folder / "tiny.xml", tch)
    controlfile.write(folder / "tiny.hpc", tch)
    stdin = (b"0.5 tiny.xml\n2000 tiny.hpc --hairs-per-pixel 4\n"
             b"100 'tiny.xml' --clump 0.5 --smooth-roots pn --binary\n80 tiny.hpc --params --lod 0.5\n")
    seeds["runprogram"].append(Seed("runprogram", "requests", {"stdin.txt": stdin, "tiny.xml": _read(folder / "tiny.xml"),
                                    "tiny.hpc": _read(folder / "tiny.hpc")},
                                    "stdin.txt", ("stdin.txt",) * 8 + ("tiny.xml",)))
    # hair as RIB, HAIR and USD, from the interpolation
    hairs = interpolate(small, InterpolateOptions(backend="numpy"))
    hairs = hairs.take(slice(0, 200))
    rib.write(folder / "hair.rib", hairs)
    rib.write(folder / "hairb.rib", hairs, binary=True)
    rib.write(folder / "hair.rib.gz", hairs)
    (folder / "extra.rib").write_bytes(RIB_EXTRA)
    for name in ("hair.rib", "hairb.rib", "hair.rib.gz", "extra.rib"):
        seeds["rib"].append(Seed("rib", name, {name: _read(folder / name)}, name))
    hairfile.write(folder / "hair.hair", hairs.take(slice(0, 60)), segments=3)
    hf = hairfile.from_hairs(hairs.take(slice(0, 40)), segments=2)
    import dataclasses
    hairfile.write_file(folder / "plain.hair", dataclasses.replace(hf, thickness=None, transparency=None,
                                                                      colour=None, segments=None,
                                                                      hair_count=len(hf.segments)))
    for name in ("hair.hair", "plain.hair"):
        seeds["hair"].append(Seed("hair", name, {name: _read(folder / name)}, name))
    usd.write(folder / "hair.usda", hairs.take(slice(0, 40)))
    usd.write(folder / "hair.usdc", hairs.take(slice(0, 40)))
    for name in ("hair.usda", "hair.usdc"):
        seeds["usd"].append(Seed("usd", name, {name: _read(folder / name)}, name))
    # EXRs as the renderer writes them (its layers), compressions of every kind, and half
    from comp.synthetic import passes
    layers = passes(12, 16, ("key", "rim"), seed=3)
    layers["tangent"] = np.random.default_rng(1).random((12, 16, 3), np.float32)
    meta = {"worldToCamera": np.eye(4, dtype=np.float32), "glRenderer": "llvmpipe", "frame": 1}
    for comp_name in ("zip", "piz", "rle", "zstd", "none"):
        exr.write(folder / f"passes_{comp_name}.exr", layers, meta, compression=comp_name)
        seeds["exr"].append(Seed("exr", comp_name, {"passes.exr": _read(folder / f"passes_{comp_name}.exr")},
                                 "passes.exr"))
    exr.write(folder / "half.exr", layers, meta, half=True)
    seeds["exr"].append(Seed("exr", "half", {"passes.exr": _read(folder / "half.exr")}, "passes.exr"))
    # scenes
    seeds["scene"].append(Seed("scene", "full", {"scene.toml": SCENE_TOML.encode()}, "scene.toml"))
    from hairpass.demo import SCENE_TOML as DEMO
    seeds["scene"].append(Seed("scene", "demo", {"scene.toml": DEMO.format(width=1280, height=720).encode()},
                               "scene.toml"))
    # comp graphs: the Shake preset over an EXR, and one with every kind of node
    g = presets.shake(str(folder / "passes_zip.exr"))
    g["read"].set(file="passes.exr")   # beside the graph in each case's folder
    seeds["comp"].append(Seed("comp", "shake", {"graph.json": fileformat.dumps(g).encode(),
                                                "passes.exr": _read(folder / "passes_zip.exr")},
                              "graph.json", ("graph.json",) * 6 + ("passes.exr",)))
    g = Graph()
    g.add("Constant", "c", colour=[0.5, 0.2, 0.1], width=64, height=48)
    g.add("Blur", "b", {"in": "c"}, size=2.0)
    g.add("Crop", "k", {"in": "b"}, box=[4, 4, 60, 40])
    g.add("Resize", "r", {"in": "k"}, width=16, height=12)
    g.add("Grade", "gr", {"in": "r"})
    g.add("Read", "read", file="passes.exr")
    g.add("Over", "o", {"fg": "read", "bg": "gr"})
    g.add("Write", "w", {"in": "o"}, file="out.png")
    seeds["comp"].append(Seed("comp", "nodes", {"graph.json": fileformat.dumps(g).encode(),
                                                "passes.exr": _read(folder / "passes_zip.exr")},
                              "graph.json"))
    # a whole render: a tiny scene, its skin, control hairs and HAIR curves
    tiny_skin = _sphere(1, 0.5)
    obj.write(folder / "rskin.obj", tiny_skin)
    rch = groom(tiny_skin, {"groom": {"density": 400.0, "length": 0.15}, "guard": {"density": 10.0}})
    controlfile.write(folder / "rcontrol.xml", rch)
    hairfile.write(folder / "rcurves.hair", hairs.take(slice(0, 30)), segments=2)
    seeds["render"].append(Seed("render", "tiny", {"scene.toml": RENDER_TOML.encode(),
                                                   "skin.obj": _read(folder / "rskin.obj"),
                                                   "control.xml": _read(folder / "rcontrol.xml"),
                                                   "curves.hair": _read(folder / "rcurves.hair")},
                                "scene.toml", ("scene.toml",) * 6 + ("skin.obj", "control.xml", "curves.hair")))
    # named groups of hair ([[hair]], [hair.shading]), the lit and Cryptomatte layers: a scene, a render,
    # and the frame it renders as an EXR for the comp (the Shake and exact presets, a Cryptomatte matte)
    group_files = {k: v for k, v in seeds["render"][0].files.items() if k != "scene.toml"}
    group_files["scene.toml"] = GROUPS_TOML.encode()
    seeds["render"].append(Seed("render", "groups", group_files, "scene.toml",
                                ("scene.toml",) * 6 + ("control.xml", "curves.hair")))
    seeds["scene"].append(Seed("scene", "groups", {"scene.toml": GROUPS_TOML.encode()}, "scene.toml"))
    rendered = _render_seed(folder / "rendered", group_files)
    if rendered is not None:
        seeds["exr"].append(Seed("exr", "rendered", {"passes.exr": rendered}, "passes.exr"))
        (folder / "rendered.exr").write_bytes(rendered)
        for name, make in (("shake rendered", presets.shake), ("exact", presets.exact)):
            g = make(str(folder / "rendered.exr"))
            g["read"].set(file="passes.exr")
            seeds["comp"].append(Seed("comp", name, {"graph.json": fileformat.dumps(g).encode(),
                                                    "passes.exr": rendered}, "graph.json",
                                      ("graph.json",) * 6 + ("passes.exr",)))
        g = Graph()
        g.add("Read", "read", file="passes.exr")
        g.add("Cryptomatte", "pick", {"in": "read"}, names=["fur"], output="keyed")
        seeds["comp"].append(Seed("comp", "cryptomatte", {"graph.json": fileformat.dumps(g).encode(),
                                                         "passes.exr": rendered}, "graph.json",
                                  ("graph.json",) * 3 + ("passes.exr",) * 2))
    if real and SHARED_DATA.is_dir():
        spot = SHARED_DATA / "spot" / "spot_triangulated.obj"
        if spot.is_file():
            seeds["obj"].append(Seed("obj", "spot", {"skin.obj": _read(spot)}, "skin.obj"))
        bangs = SHARED_DATA / "cyhair" / "Bangs_100.hair"
        if bangs.is_file():
            seeds["hair"].append(Seed("hair", "bangs", {"hair.hair": _read(bangs)}, "hair.hair"))
        tex = SHARED_DATA / "spot" / "spot_texture.png"
        if tex.is_file() and tex.stat().st_size < MAX_INPUT:
            files = dict(groom_files, **{"colour.png": _read(tex)})
            seeds["groom"].append(Seed("groom", "spot texture", files, "groom.toml", ("groom.toml", "colour.png")))
    return seeds


# ------------------------------------------------------------------------------------------ mutations

NUMBERS = ["nan", "NaN", "-nan", "inf", "-inf", "Infinity", "1e300", "-1e300", "1e39", "3.5e38", "-1", "-0.001",
           "0", "-0", "1e5", "1e8", "1e-45", "2_00.0", "\u0663", "\uff11", "1" + "0" * 400, "-" + "9" * 30,
           "99999999999999999999", "4294967296", "2147483648", "0x10", "+1", ".", "-", "1e", "1e-", "1.5.2",
           "1,5", "16384", "65536", "3e38", "1e-300", "1.0000001", ""]
TOKENS = [b"\x00", b"\xff", b"\xc3\x28", b"\xed\xa0\x80", b"\n", b"\r\n", b"\"", b"'", b"[", b"]", b"{", b"}",
          b"<", b">", b"&", b"=", b",", b"#", b"-h", b"--help", b" ", b"\t", b"\\", b"\x7f", b"\xef\xbb\xbf"]
XML_ATTACKS = [
    b'<!DOCTYPE lolz [<!ENTITY lol "lol"><!ENTITY lol2 "&lol;&lol;&lol;&lol;">]>',
    b'<!DOCTYPE x [<!ENTITY xxe SYSTEM "file:///etc/passwd">]>',
    b'<!DOCTYPE x SYSTEM "http://127.0.0.1:1/x.dtd">',
    b'<!DOCTYPE x [<!ENTITY % p SYSTEM "file:///etc/passwd"> %p;]>',
    b'<?xml-stylesheet href="x"?>',
]
ENCODINGS = [b"bogus", b"utf-16", b"UTF-32", b"latin-1", b"ascii", b"", b"utf-8\x00", b"ebcdic-cp-us"]

_NUM_RE = re.compile(rb"[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?")


def _positions(data: bytes, rng: random.Random, k: int = 1) -> list[int]:
    return [rng.randrange(len(data) + 1) for _ in range(k)]


def _line_bounds(data: bytes) -> list[int]:
    return [0] + [m.end() for m in re.finditer(rb"\n", data)]


def m_truncate(data, rng):
    if rng.random() < 0.5:   # at a line boundary, as a half-exported file ends
        b = _line_bounds(data)
        return data[:rng.choice(b)]
    return data[:rng.randrange(len(data) + 1)]


def m_bitflip(data, rng):
    if not data:
        return data
    a = bytearray(data)
    for _ in range(rng.randint(1, 8)):
        i = rng.randrange(len(a))
        a[i] ^= 1 << rng.randrange(8)
    return bytes(a)


def m_insert(data, rng):
    i = _positions(data, rng)[0]
    if rng.random() < 0.5:
        ins = rng.choice(TOKENS) * rng.randint(1, 3)
    else:
        ins = bytes(rng.randrange(256) for _ in range(rng.randint(1, 16)))
    return data[:i] + ins + data[i:]


def m_delete(data, rng):
    if not data:
        return data
    i = rng.randrange(len(data))
    return data[:i] + data[i + rng.randint(1, min(64, len(data) - i)):]


def m_duplicate(data, rng):
    if not data:
        return data
    i = rng.randrange(len(data))
    j = min(len(data), i + rng.randint(1, 256))
    times = rng.choice([1, 2, 10, 100])
    return data[:j] + data[i:j] * times + data[j:]


def m_lines(data, rng):
    lines = data.split(b"\n")
    if len(lines) < 2:
        return data
    i = rng.randrange(len(lines))
    op = rng.randrange(4)
    if op == 0:
        del lines[i]
    elif op == 1:
        lines.insert(i, lines[rng.randrange(len(lines))])
    elif op == 2:
        j = rng.randrange(len(lines))
        lines[i], lines[j] = lines[j], lines[i]
    else:
        lines[i:i + 1] = [lines[i]] * rng.choice([2, 50, 1000])
    return b"\n".join(lines)


def m_number(data, rng, everywhere: bool = False):
    """Numbers replaced by odd ones; ``everywhere``: every copy of the same number text (a control
    file repeats a shared point in each of its triangles)."""
    nums = list(_NUM_RE.finditer(data))
    if not nums:
        return m_insert(data, rng)
    if everywhere:
        tok = rng.choice(nums).group()
        new = rng.choice(NUMBERS).encode()
        return re.sub(rb"(?<![\w.+-])" + re.escape(tok) + rb"(?![\w.])", lambda m: new, data)
    out = data
    for m in sorted(rng.sample(nums, min(len(nums), rng.choice([1, 1, 1, 2, 5]))), key=lambda m: -m.start()):
        if rng.random() < 0.7:
            new = rng.choice(NUMBERS).encode()
        else:
            x = float(m.group()) if m.group() not in (b".", b"-") else 1.0
            new = repr(rng.choice([-x, x * 1e6, x * 1e30, x + 1, 0.0, x * -1e3])).encode()
        out = out[:m.start()] + new + out[m.end():]
    return out


def m_splice(data, rng, other: bytes = b""):
    if not other:
        return m_duplicate(data, rng)
    i, j = rng.randrange(len(data) + 1), rng.randrange(len(other) + 1)
    return data[:i] + other[j:]


def _toml_value(v) -> str:
    import math

    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{json.dumps(k)} = {_toml_value(x)}" for k, x in v.items()) + " }"
    return json.dumps(str(v))


def toml_dumps(d: dict) -> str:
    """A minimal TOML writer (tables of values, arrays of tables) for the structural mutations."""
    out = []
    for k, v in d.items():
        if not isinstance(v, (dict, list)) or (isinstance(v, list) and not all(isinstance(x, dict) for x in v)) \
                or (isinstance(v, list) and not v):
            out.append(f"{json.dumps(k)} = {_toml_value(v)}")
    for k, v in d.items():
        if isinstance(v, dict):
            out.append(f"\n[{json.dumps(k)}]")
            out += [f"{json.dumps(a)} = {_toml_value(b)}" for a, b in v.items()]
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            for t in v:
                out.append(f"\n[[{json.dumps(k)}]]")
                out += [f"{json.dumps(a)} = {_toml_value(b)}" for a, b in t.items()]
    return "\n".join(out) + "\n"


def _odd_value(rng: random.Random, like=None):
    choices = [True, False, "", "x" * rng.choice([1, 300]), -1, 0, 10 ** rng.choice([3, 9, 19, 40, 400]),
               -10 ** 30, 1e300, -1e300, float("nan"), float("inf"), -0.0, 1e-320, [], [1, 2], [1.0, "a", None],
               {"value": 1}, {"texture": True}, {"file": 3}, {"value": float("nan")}, [[1, 2], [3]],
               [float("inf")] * 3, [0.0, 0.0, 0.0], [1e30, 1e30], "../" * 20 + "etc/passwd", "\u0663",
               {"channel": "q"}, {"vertex_colour": "yes"}]
    if isinstance(like, (int, float)) and not isinstance(like, bool) and rng.random() < 0.5:
        return rng.choice([-like, like * 1e9, like * 1e40 if isinstance(like, float) else like * 10 ** 30,
                           -abs(like) - 1, 0, like + 0.5])
    if isinstance(like, list) and like and rng.random() < 0.5:
        v = list(like)
        v[rng.randrange(len(v))] = _odd_value(rng)
        return v if rng.random() < 0.8 else v[:-1]
    return rng.choice(choices)


def _walk(obj, path=()):
    """Every (path, value) of nested dicts and lists."""
    yield path, obj
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _walk(v, path + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _walk(v, path + (i,))


def _set(obj, path, value):
    for p in path[:-1]:
        obj = obj[p]
    obj[path[-1]] = value


def m_structure(data, rng, kind: str):
    """Parse (TOML or JSON), change one value (type, range, an unknown key, deep nesting), write back."""
    try:
        if kind == "toml":
            import tomllib
            doc = tomllib.loads(data.decode())
        else:
            doc = json.loads(data)
    except Exception:
        return m_number(data, rng)
    items = [(p, v) for p, v in _walk(doc) if p]
    op = rng.random()
    if items and op < 0.7:
        p, v = rng.choice(items)
        _set(doc, p, _odd_value(rng, v))
    elif items and op < 0.8:
        p, v = rng.choice([(p, v) for p, v in _walk(doc) if isinstance(v, dict)] or [((), doc)])
        if isinstance(v, dict):
            v[rng.choice(["bogus", "name", "self", "inputs", "", "fov ", "Density"])] = _odd_value(rng)
    elif items and op < 0.9:
        p, v = rng.choice(items)
        parent = doc
        for q in p[:-1]:
            parent = parent[q]
        try:
            del parent[p[-1]]
        except (KeyError, IndexError, TypeError):
            pass
    else:   # nesting far deeper than any reader's
        depth = rng.choice([50, 1000, 20000])
        if kind == "json":
            return data.rstrip()[:-1] + b', "deep": ' + b"[" * depth + b"]" * depth + b"}"
        return data + b"\nx = " + b"[" * depth + b"]" * depth + b"\n"
    try:
        return (toml_dumps(doc) if kind == "toml" else json.dumps(doc, allow_nan=True)).encode()
    except (TypeError, ValueError, RecursionError):
        return data


def m_xml(data, rng):
    op = rng.randrange(5)
    if op == 0:   # an attack before the root
        i = data.find(b"<controlHairs")
        i = max(i, 0)
        return data[:i] + rng.choice(XML_ATTACKS) + b"\n" + data[i:]
    if op == 1:
        return re.sub(rb'encoding="[^"]*"', b'encoding="' + rng.choice(ENCODINGS) + b'"', data, count=1)
    if op == 2:   # an attribute's value (in every copy of a point, often: shared points stay one point)
        attrs = list(re.finditer(rb'(\w+)="([^"]*)"', data))
        if attrs:
            m = rng.choice(attrs)
            words = m.group(2).split()
            if words and rng.random() < 0.6:
                words[rng.randrange(len(words))] = rng.choice(NUMBERS).encode()
                v = b" ".join(words)
            else:
                v = rng.choice([rng.choice(NUMBERS).encode(), b"1 2", b"", b"&lol;", b"&#0;", b"\xff\xfe",
                                b" ".join([rng.choice(NUMBERS).encode()] * rng.choice([3, 12])), m.group(2) * 2])
            if rng.random() < 0.7:
                return data.replace(m.group(), m.group(1) + b'="' + v + b'"')
            return data[:m.start(2)] + v + data[m.end(2):]
    if op == 3:   # an element again, or one gone
        els = list(re.finditer(rb"<(triangle|point|hair|guard)\b[^>]*/?>", data))
        if els:
            m = rng.choice(els)
            return data[:m.start()] + (m.group() * 2 if rng.random() < 0.5 else b"") + data[m.end():]
    return m_number(data, rng)


def _odd_array(a, rng: random.Random):
    """``a`` with values, shape or type changed as a damaged or hostile writer would."""
    import numpy as np

    op = rng.randrange(8)
    a = np.array(a)
    if op <= 2 and a.size and a.dtype.kind in "fiu":
        flat = a.reshape(-1).copy()
        k = rng.choice([1, 1, 3, len(flat)])
        idx = [rng.randrange(len(flat)) for _ in range(k)]
        v = rng.choice([np.nan, np.inf, -np.inf, -1.0, 1e30, -1e30, 0.0, 1e5, 2.0 ** 40, -2 ** 40])
        with np.errstate(all="ignore"):
            flat[idx] = np.array(v).astype(flat.dtype) if flat.dtype.kind == "f" else \
                np.array(v if np.isfinite(v) else 2 ** 40).astype(np.float64).astype(flat.dtype)
        return flat.reshape(a.shape)
    if op == 3:
        return a.reshape(-1)[: max(len(a.reshape(-1)) - rng.randint(1, 5), 0)]
    if op == 4:
        return a.astype(rng.choice([np.float64, np.int32, np.int8, np.float16, np.complex64, np.bool_]))
    if op == 5:
        return np.concatenate([a, a]) if a.ndim else a
    if op == 6:
        return a.reshape((1,) + a.shape)
    return np.array(["x"] * max(a.size, 1))


def m_arrays(data: bytes, rng: random.Random, name: str) -> bytes:
    """An .npy / .npz (compact control file) read, one array (or entry) changed, written again: so the
    checks behind the zip's CRC are reached."""
    import numpy as np

    try:
        if name.endswith(".npy"):
            a = np.load(io.BytesIO(data), allow_pickle=False)
            out = io.BytesIO()
            np.save(out, _odd_array(a, rng))
            return out.getvalue()
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            d = {k: z[k] for k in z.files}
    except Exception:
        return m_bitflip(data, rng)
    keys = sorted(d)
    op = rng.random()
    k = rng.choice(keys)
    if op < 0.75:
        d[k] = _odd_array(d[k], rng)
    elif op < 0.85:
        del d[k]
    elif op < 0.95:
        d[rng.choice(["bogus", "param.x", "guard.P", "meta"])] = _odd_array(d[k], rng)
    else:
        d["meta"] = np.frombuffer(rng.choice([b"[1, 2]", b"{\"a\": 1}", b"\xff\xfe", b"{" * 5000]), np.uint8)
    out = io.BytesIO()
    (np.savez_compressed if rng.random() < 0.2 else np.savez)(out, **d)
    return out.getvalue()


MUTATORS = [m_truncate, m_bitflip, m_insert, m_delete, m_duplicate, m_lines, m_number, m_number, m_splice]


def mutate(data: bytes, name: str, rng: random.Random, other: bytes = b"") -> bytes:
    """One to four mutations of ``data`` (the file ``name``: its type picks structure-aware ones)."""
    out = data
    for _ in range(rng.choice([1, 1, 1, 1, 2, 2, 3, 4])):
        try:
            out = _mutate_once(out, name, rng, other)
        except Exception:   # a structural mutation that does not apply to this text: a blind one instead
            out = m_bitflip(out, rng)
    if name == "stdin.txt":   # a request costs its interpolation: a stream of a few dozen is enough
        out = b"\n".join(out.split(b"\n")[:40])
    return out[:MAX_INPUT - 1]


def _mutate_once(out: bytes, name: str, rng: random.Random, other: bytes) -> bytes:
    """One mutation, chosen by the file's type."""
    r = rng.random()
    if name.endswith(".toml") and r < 0.4:
        out = m_structure(out, rng, "toml")
    elif name.endswith(".json") and r < 0.4:
        out = m_structure(out, rng, "json")
    elif name.endswith(".xml") and r < 0.35:
        out = m_xml(out, rng)
    elif name.endswith(".xml") and r < 0.55:
        out = m_number(out, rng, everywhere=True)
    elif name.endswith((".npy", ".hpc", ".npz")) and r < 0.6:
        out = m_arrays(out, rng, name)
    else:
        m = rng.choice(MUTATORS)
        out = m(out, rng, other) if m is m_splice else m(out, rng)
    return out


# -------------------------------------------------------------------------------------------- readers

def _finite_mesh(mesh):
    import numpy as np

    for name in ("P", "N", "uv", "vertex_colour"):
        a = getattr(mesh, name)
        if a is not None and not np.isfinite(a).all():
            return f"the mesh's {name} holds NaN or inf"
    return None


def _control_ok(ch):
    from hairpass.controlfile import _check_values
    from hairpass.errors import InputError

    try:
        _check_values(ch.validate(), "<result>")
    except (InputError, ValueError, TypeError) as e:
        return f"accepted control hairs that are not valid: {e}"
    return None


def _hairs_ok(h):
    from hairpass.errors import InputError
    from hairpass.model import check_hair_values

    try:
        check_hair_values(h.validate(), "<result>")
    except (InputError, ValueError, TypeError) as e:
        return f"accepted hairs that are not valid: {e}"
    return None


def r_obj(d: Path, main: str):
    from hairpass import obj
    from hairpass.groom import groom

    mesh = obj.read(d / main)
    bad = _finite_mesh(mesh)
    if bad:
        return bad
    return _control_ok(groom(mesh))


def r_groom(d: Path, main: str):
    from hairpass import obj
    from hairpass.groom import groom, load_params
    from hairpass.groom import maps

    maps._load_texture.cache_clear()
    prm = load_params(d / main)
    return _control_ok(groom(obj.read(d / "skin.obj"), prm))


def r_control(d: Path, main: str):
    from hairpass import controlfile
    from hairpass.interpolate import InterpolateOptions, interpolate

    ch = controlfile.read(d / main)
    bad = _control_ok(ch)
    if bad:
        return bad
    h = interpolate(ch, InterpolateOptions(params=bool(ch.params)))
    return _hairs_ok(h)


def r_runprogram(d: Path, main: str):
    from hairpass import gerrycurl, rib

    base = gerrycurl._parser().parse_args([])
    stdin = (d / main).read_bytes()
    out = io.BytesIO()
    gerrycurl.run_program(io.BytesIO(stdin), out, base)
    answers, tail = _answers(out.getvalue())
    asked = [ln for ln in stdin.split(b"\n") if ln.decode("utf-8", "replace").strip()]
    if tail or len(answers) != len(asked):
        return f"{len(asked)} requests, {len(answers)} answers ending in \\377 (and {len(tail)} bytes after)"
    for a in answers:
        if b"usage:" in a or b"optional arguments" in a or b"options:" in a:
            return "help text in the RIB stream"
        if not a.startswith(b"AttributeBegin\n") or not a.endswith(b"AttributeEnd\n"):
            return f"an answer is not an attribute block: {a[:40]!r} ... {a[-20:]!r}"
        rib.parse(a, "<answer>")   # well formed: reads back (an error here is a bug, not the input's)
    return None


def _answers(data: bytes):
    """A RunProgram stream cut at each \\377 that stands where a token would start (binary RIB's
    float arrays hold 0xff bytes of their own): (answers, what follows the last one)."""
    from hairpass import rib

    lex = rib._Lexer(data, "<stream>")
    answers, start = [], 0
    while True:
        lex._skip_ws()
        if lex.i >= len(data):
            break
        if data[lex.i] == 0xFF:
            answers.append(data[start:lex.i])
            lex.i += 1
            start = lex.i
            continue
        lex.next()
    return answers, data[start:]


def r_scene(d: Path, main: str):
    import numpy as np

    from hairpass import scene

    s = scene.load(d / main)
    cam = s.camera
    for m in (cam.view(), cam.projection()):
        if not np.isfinite(m).all():
            return "accepted a camera whose view or projection is not finite"
    for light in s.lights:
        if not np.isfinite(light.cones()).all() or not np.isfinite(light.direction).all():
            return f"accepted light {light.name} with a non-finite direction or cone"
    return None


def r_render(d: Path, main: str):
    """``hairpass render`` of a still, its frame rendered in this process (an exception goes up, as a
    bug would): the EXR complete, or an error."""
    from hairpass import gl, render, shots
    from hairpass.errors import HairpassError, InputError
    from hairpass.shots import frames

    def task(scene_path, frame, out_path, cache_folder, cache_max_bytes=None):
        try:
            render.write_frame(frames._scene(scene_path), frame, out_path, ctx=gl.shared_context())
        except HairpassError as e:   # as render_task says it: with the scene's file when it names none
            if getattr(e, "path", None) is None:
                raise InputError(str(e), scene_path) from None
            raise
        return frames.FrameResult(frame, out_path, True)

    out = d / "out.exr"
    res = shots.render_shot(d / main, out, cache=False, progress=False, task=task)
    if not res.ok:
        return f"a frame failed without an error: {res.failed[0].message}"
    why = frames.check_complete(out, frames._scene(str((d / main).resolve())))
    return f"the EXR is not complete: {why}" if why else None


def r_comp(d: Path, main: str):
    from comp import cli as comp_cli
    from hairpass.cli import build_parser

    args = build_parser("comp").parse_args(["comp", str(d / main), "-o", str(d / "result.exr"), "--no-progress",
                                            "--threads", "1"])
    comp_cli.run(args)
    return None


def r_exr(d: Path, main: str):
    import numpy as np

    from comp.graph import Graph

    g = Graph(threads=1)
    g.add("Read", "read", file=str(d / main))
    g.add("Grade", "grade", {"in": "read"})
    p = g.evaluate()
    for k, v in p.layers.items():
        if v.ndim != 3 or v.shape[1:] != (p.box[3] - p.box[1], p.box[2] - p.box[0]):
            return f"layer {k!r} has the shape {v.shape}, the picture {p.format}"
    return None


def r_rib(d: Path, main: str):
    from hairpass import rib

    return _hairs_ok(rib.read_curves(d / main))


def r_hair(d: Path, main: str):
    from hairpass import hairfile

    return _hairs_ok(hairfile.read(d / main))


def r_usd(d: Path, main: str):
    from hairpass import usd

    return _hairs_ok(usd.read(d / main))


READERS = {"obj": r_obj, "groom": r_groom, "control": r_control, "runprogram": r_runprogram, "scene": r_scene,
           "comp": r_comp, "exr": r_exr, "rib": r_rib, "hair": r_hair, "usd": r_usd, "render": r_render}


# --------------------------------------------------------------------------------------------- worker

def _run_case(reader: str, d: Path, main: str) -> dict:
    from hairpass.errors import HairpassError

    t0 = time.perf_counter()
    os.chdir(d)
    try:
        problem = READERS[reader](d, main)
        res = {"status": "bad" if problem else "ok", "msg": problem or ""}
    except HairpassError as e:
        res = {"status": "error", "msg": str(e), "type": type(e).__name__}
    except MemoryError as e:
        res = {"status": "alloc", "msg": f"MemoryError {e}", "type": "MemoryError", "where": _where(e)}
    except BaseException as e:   # noqa: BLE001 (every other exception is a defect)
        res = {"status": "traceback", "msg": f"{type(e).__name__}: {e}"[:500], "type": type(e).__name__,
               "where": _where(e), "trace": traceback.format_exc()[-3000:]}
    res["seconds"] = time.perf_counter() - t0
    res["rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return res


def _where(e) -> str:
    tb = traceback.extract_tb(e.__traceback__)
    mine = [f for f in tb if "hairpass" in f.filename or "/comp/" in f.filename] or tb
    f = mine[-1] if mine else None
    return f"{Path(f.filename).name}:{f.lineno}" if f else ""


def worker_main(fd: int):
    """A worker: cases as JSON lines on stdin, results as JSON lines on file descriptor ``fd``."""
    import warnings

    import hairpass.cli  # noqa: F401  (the imports every case shares, before any case's clock starts)
    warnings.simplefilter("ignore")
    out = os.fdopen(fd, "w", buffering=1)
    for line in sys.stdin:
        job = json.loads(line)
        if job.get("warm"):
            for reader in job["warm"]:   # compile Dr.Jit's kernel, import USD, ... once
                try:
                    _run_case(reader, Path(job["dirs"][reader]), job["mains"][reader])
                except Exception:
                    pass
            out.write(json.dumps({"warm": True}) + "\n")
            continue
        out.write(json.dumps(_run_case(job["reader"], Path(job["dir"]), job["main"])) + "\n")


# --------------------------------------------------------------------------------------------- runner

class Worker:
    """A worker process with its address space limited; restarted after a hang or a crash."""

    def __init__(self, env: dict, warm: dict | None = None):
        self.env, self.warm = env, warm
        self.proc = None
        self.start()

    def start(self):
        r, w = os.pipe()

        def limit():
            resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))
            resource.setrlimit(resource.RLIMIT_CORE, (0, 0))

        self.proc = subprocess.Popen([sys.executable, str(Path(__file__).resolve()), "--worker", str(w)],
                                     stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                     pass_fds=(w,), preexec_fn=limit, env=self.env, text=True)
        os.close(w)
        self.results = os.fdopen(r, "r")
        if self.warm:
            self.ask(json.dumps({"warm": list(self.warm["dirs"]), **self.warm}), 300)

    def ask(self, line: str, timeout: float):
        """('ok', result) | ('hang', None) | ('crash', returncode)."""
        try:
            self.proc.stdin.write(line + "\n")
            self.proc.stdin.flush()
        except BrokenPipeError:
            return self._died()
        ready, _, _ = select.select([self.results], [], [], timeout)
        if not ready:
            self.kill()
            self.start()
            return "hang", None
        got = self.results.readline()
        if not got:
            return self._died()
        return "ok", json.loads(got)

    def _died(self):
        code = self.proc.wait()
        self.results.close()
        self.start()
        return "crash", code

    def kill(self):
        if self.proc and self.proc.poll() is None:
            os.kill(self.proc.pid, signal.SIGKILL)
            self.proc.wait()
        try:
            self.results.close()
        except Exception:
            pass

    def close(self):
        try:
            self.proc.stdin.close()
            self.proc.wait(timeout=10)
        except Exception:
            self.kill()


@dataclass
class Finding:
    reader: str
    case: int
    kind: str       # traceback, message, accepted, hang, crash, alloc
    detail: str
    seed: str
    where: str = ""
    saved: str = ""


@dataclass
class Report:
    cases: dict = field(default_factory=dict)       # reader -> cases run
    outcomes: dict = field(default_factory=dict)    # reader -> {ok, error, ...} counts
    findings: list = field(default_factory=list)
    seconds: float = 0.0
    seed: int = 0
    seconds_by: dict = field(default_factory=dict)   # reader -> seconds its cases took

    def summary(self) -> str:
        lines = [f"fuzz: seed {self.seed}, {sum(self.cases.values())} cases in {self.seconds:.0f} s"]
        for r in self.cases:
            o = self.outcomes.get(r, {})
            bad = [f for f in self.findings if f.reader == r]
            lines.append(f"  {r:11s} {self.cases[r]:6d} cases: {o.get('ok', 0)} valid, {o.get('error', 0)} clean errors, "
                         f"{len(bad)} defects; {1000 * self.seconds_by.get(r, 0) / max(self.cases[r], 1):.0f} ms a case")
        for f in self.findings[:40]:
            lines.append(f"  DEFECT {f.reader} case {f.case} ({f.seed}): {f.kind}: {f.detail[:300]} {f.where} {f.saved}")
        return "\n".join(lines)


def _referenced(main: Path) -> list[str]:
    """Files a comp graph's Read and Write nodes name (a mutated graph may point anywhere: an error
    naming that file names the file the user gave)."""
    if main.suffix != ".json":
        return []
    try:
        g = json.loads(main.read_bytes())
        return [str(n["params"]["file"]) for n in g["nodes"]
                if isinstance(n, dict) and isinstance(n.get("params"), dict)
                and isinstance(n["params"].get("file"), str) and n["params"]["file"]]
    except Exception:  # noqa: BLE001 - a graph too broken to name files names none
        return []


def _judge(res: dict, names: list[str], d: Path) -> tuple[str, str] | None:
    """(kind, detail) of a defect, or None for a pass."""
    st = res["status"]
    if st == "ok":
        return None
    if st == "bad":
        return "accepted", res["msg"]
    if st == "error":
        msg = res["msg"]
        if "\n" in msg or "\r" in msg:
            return "message", f"several lines: {msg[:300]!r}"
        if not any(n in msg for n in names) and str(d) not in msg:
            return "message", f"names no file: {msg[:300]!r}"
        return None
    return st, res["msg"] + ("\n" + res.get("trace", "") if res.get("trace") else "")


def run(cases, seed: int, readers=None, jobs: int = 2, real: bool = True, save: Path | None = None,
        log=None, case_seconds: float = CASE_SECONDS) -> Report:
    """``cases`` mutated cases for each reader (a number, or reader -> number), from ``seed``; failing
    cases copied under ``save``."""
    readers = list(readers or READERS)
    counts = cases if isinstance(cases, dict) else {r: cases for r in readers}
    rep = Report(seed=seed)
    t_start = time.perf_counter()
    root = Path(tempfile.mkdtemp(prefix="hairpass-fuzz-"))
    try:
        seeds = build_seeds(root / "seeds", real=real)
        env = dict(os.environ, **FUZZ_LIMITS, PYTHONHASHSEED="0", OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1",
                   DRJIT_NUM_THREADS="1")
        env.pop("HAIRPASS_FUZZ_WORKER", None)
        # warm each worker on the first seed of every reader (imports, Dr.Jit's compile) before timing cases
        warm_dirs, warm_mains = {}, {}
        for r in readers:
            s = seeds[r][0]
            wd = root / "warm" / r
            wd.mkdir(parents=True)
            for n, b in s.files.items():
                (wd / n).write_bytes(b)
            warm_dirs[r], warm_mains[r] = str(wd), s.main
        workers = [Worker(env, {"dirs": warm_dirs, "mains": warm_mains}) for _ in range(max(1, jobs))]
        pending = []   # (reader, i, seed, dir, names) per worker slot
        rng_all = random.Random(seed)
        todo = [(r, i) for r in readers for i in range(counts.get(r, 0))]
        rng_all.shuffle(todo)
        busy: dict[int, tuple] = {}
        results: list = []

        def submit(wi, item):
            r, i = item
            rng = random.Random(f"{seed}:{r}:{i}")
            s = rng.choice(seeds[r])
            d = root / "cases" / f"w{wi}"
            if d.exists():
                shutil.rmtree(d)
            d.mkdir(parents=True)
            for n, b in s.files.items():
                (d / n).write_bytes(b)
            target = rng.choice(s.targets())
            others = [x for x in seeds[r] if x is not s and target in x.files]
            other = rng.choice(others).files[target] if others and rng.random() < 0.3 else b""
            (d / target).write_bytes(mutate(s.files[target], target, rng, other))
            names = [n for n in s.files] + [str(d / n) for n in s.files] + _referenced(d / s.main)
            limit = case_seconds
            if r == "runprogram":   # a stream of requests costs by its requests: a second each is the bound
                limit += (d / s.main).read_bytes().count(b"\n")
            if r == "render":       # a mutated scene may render at its default 1920x1080: the issue's minute
                limit = 3 * case_seconds
            busy[wi] = (r, i, s.name, d, names, time.perf_counter(), limit)
            w = workers[wi]
            w.proc.stdin.write(json.dumps({"reader": r, "dir": str(d), "main": s.main}) + "\n")
            w.proc.stdin.flush()

        queue = list(todo)
        for wi in range(len(workers)):
            if queue:
                submit(wi, queue.pop())
        while busy:
            fds = {workers[wi].results.fileno(): wi for wi in busy}
            ready, _, _ = select.select(list(fds), [], [], 0.5)
            now = time.perf_counter()
            for wi, item in list(busy.items()):
                r, i, sname, d, names, t0, limit = item
                w = workers[wi]
                res = None
                if w.results.fileno() in ready:
                    line = w.results.readline()
                    if line:
                        res = json.loads(line)
                    else:
                        code = w.proc.wait()
                        res = {"status": "crash", "msg": f"the worker died (exit {code}"
                               f"{', signal ' + signal.Signals(-code).name if code < 0 else ''})"}
                        w.results.close()
                        w.start()
                elif now - t0 > limit:
                    res = {"status": "hang", "msg": f"no answer in {limit:.0f} s"}
                    w.kill()
                    w.start()
                if res is None:
                    continue
                rep.cases[r] = rep.cases.get(r, 0) + 1
                rep.seconds_by[r] = rep.seconds_by.get(r, 0.0) + res.get("seconds", now - t0)
                o = rep.outcomes.setdefault(r, {})
                o[res["status"]] = o.get(res["status"], 0) + 1
                verdict = _judge(res, names, d)
                if verdict:
                    kind, detail = verdict
                    f = Finding(r, i, kind, detail, sname, res.get("where", ""))
                    if save is not None:
                        dest = save / f"{r}-{i}-{kind}"
                        shutil.copytree(d, dest, dirs_exist_ok=True)
                        (dest / "finding.txt").write_text(f"{kind}\n{detail}\n{res.get('where', '')}\n")
                        f.saved = str(dest)
                    rep.findings.append(f)
                    if log:
                        log(f"DEFECT {r} case {i}: {kind}: {detail[:200]} {f.where}")
                del busy[wi]
                if queue:
                    submit(wi, queue.pop())
                if log and sum(rep.cases.values()) % 1000 == 0:
                    log(f"{sum(rep.cases.values())} cases, {len(rep.findings)} defects, "
                        f"{time.perf_counter() - t_start:.0f} s")
        for w in workers:
            w.close()
    finally:
        shutil.rmtree(root, ignore_errors=True)
    rep.seconds = time.perf_counter() - t_start
    return rep


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="hairpass's fuzz campaign over every reader")
    ap.add_argument("--cases", type=int, default=10000, help="cases per reader (default 10000)")
    ap.add_argument("--seed", type=int, default=18)
    ap.add_argument("--readers", default="", help="comma-separated subset of: " + ", ".join(READERS))
    ap.add_argument("--jobs", type=int, default=2, help="worker processes")
    ap.add_argument("--save", default="fuzz-findings", help="folder for the failing cases")
    ap.add_argument("--report", default="", help="write the report as JSON here")
    ap.add_argument("--no-real", action="store_true", help="only the project's own files, not ../shared/data")
    ap.add_argument("--worker", type=int, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker is not None:
        worker_main(args.worker)
        return 0
    save = Path(args.save)
    save.mkdir(parents=True, exist_ok=True)
    rep = run(args.cases, args.seed, [r for r in args.readers.split(",") if r] or None, args.jobs,
              real=not args.no_real, save=save, log=lambda s: print(s, file=sys.stderr, flush=True))
    print(rep.summary())
    if args.report:
        Path(args.report).write_text(json.dumps({"seed": rep.seed, "cases": rep.cases, "outcomes": rep.outcomes,
                                                 "seconds": rep.seconds,
                                                 "findings": [f.__dict__ for f in rep.findings]}, indent=1))
    return 1 if rep.findings else 0


if __name__ == "__main__":
    sys.path.insert(0, str(HERE))
    sys.exit(main())
