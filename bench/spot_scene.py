"""The issue-14 benchmark scene, shared by bench_exr.py, bench_shots.py --range and bench_vs_raytracer.py.

Keenan Crane's Spot (``../shared/data/spot/spot_triangulated.obj``) groomed with ``length = 0.05`` and
``density`` hairs per unit of rest area (52,500: ~300,000 hairs), one distant light with a 1024² deep
shadow map, the default passes, the camera at (0, 0.35, 3.4) looking at (0, 0.1, 0), fov 30.
The groom is made once per density in ``work`` (by ``hairpass groom``, as a user would).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SPOT = ROOT.parent / "shared" / "data" / "spot" / "spot_triangulated.obj"
HAIRPASS = Path(sys.executable).parent / "hairpass"

CAMERA = {"position": (0.0, 0.35, 3.4), "look_at": (0.0, 0.1, 0.0), "up": (0.0, 1.0, 0.0), "fov": 30.0}
LIGHT_DIRECTION = (-0.4, -1.0, -0.3)

SCENE = """\
[camera]
position = [{p[0]}, {p[1]}, {p[2]}]
look_at = [{l[0]}, {l[1]}, {l[2]}]
up = [0.0, 1.0, 0.0]
fov = {fov}
resolution = [{w}, {h}]

[[light]]
name = "key"
type = "distant"
direction = [{d[0]}, {d[1]}, {d[2]}]
shadow = "deep"
shadow_resolution = {shadow}

[skin]
obj = "{obj}"

[hair]
control = "{control}"
{render}"""


def groom(work: Path, density: float, length: float = 0.05) -> Path:
    """The control-hair file of Spot at ``density`` (made once, and again where an older version made it)."""
    if not SPOT.is_file():
        sys.exit(f"{SPOT} not found: the benchmark needs ../shared/data beside the checkout")
    work.mkdir(parents=True, exist_ok=True)
    out = work / f"spot_d{density:g}_l{length:g}.xml"
    # groomed again when left by an older hairpass (before control files carried the posed normals)
    stale = out.is_file() and b'normals="posed"' not in out.open("rb").read(2048)
    if stale or not out.is_file():
        toml = work / f"groom_d{density:g}.toml"
        toml.write_text(f"[groom]\nlength = {length}\ndensity = {density}\n")
        subprocess.run([str(HAIRPASS), "groom", str(SPOT), "-p", str(toml), "-o", str(out)], check=True)
    return out


def scene(work: Path, density: float = 52500, size=(1920, 1080), shadow: int = 1024, name: str | None = None,
          render: dict | None = None) -> Path:
    """A scene file for Spot at ``density``; ``render``: extra ``[render]`` keys."""
    control = groom(work, density)
    extra = ""
    if render:
        extra = "\n[render]\n" + "".join(f"{k} = {_toml(v)}\n" for k, v in render.items())
    text = SCENE.format(p=CAMERA["position"], l=CAMERA["look_at"], fov=CAMERA["fov"], w=size[0], h=size[1],
                        d=LIGHT_DIRECTION, shadow=shadow, obj=SPOT, control=control, render=extra)
    path = work / (name or f"spot_d{density:g}_{size[0]}x{size[1]}.toml")
    path.write_text(text)
    return path


def _toml(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    return repr(v)
