"""``hairpass demo``: the whole pipeline on the built-in creature, from files, in one command.

creature OBJs → groom (control-hair files, one per frame) → scene file → render (gerrycurl's hairs,
passes EXR) → the Shake preset → final EXR and PNG preview. Every intermediate file is written to the
output folder, so each stage can be re-run alone from the command line on what the demo left there.

``--groups`` makes the shot of three named groups instead: the body fur, a mane along the neck and the
back of the head, and whiskers on the snout, each groomed from its own painted density, each shaded
its own way, rendered with the lit layers and the Cryptomatte mattes and composited by the exact preset.
"""

from __future__ import annotations

import logging
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from tqdm import tqdm

from comp import batch, presets

from . import controlfile, creature, limits, obj
from . import scene as scene_mod
from .errors import InputError
from .files import frame_path, parse_frames, write_text
from .groom import PARAMS, groom, load_params
from .param import ParamError
from .render import write_frame

log = logging.getLogger("hairpass.demo")

GROOM_TOML = """\
# The demo's groom (hairpass groom -p): short, dense fur, lighter at the tips.
[groom]
density = {density}
length = 0.07
length_random = 0.35
seed = 1
root_width = 0.0035
tip_width = 0.0008
root_colour = [0.20, 0.12, 0.07]
tip_colour = [0.62, 0.47, 0.30]
# combed back toward the tail and down the flanks, lying close to the skin
comb_direction = [-1.0, -0.5, 0.0]
comb_strength = 0.55
bend = 0.4
bend_random = 0.4
orientation_random = 25.0

[guard]
density = 15.0
length = 0.11
comb_strength = 0.45
"""

SCENE_TOML = """\
# The demo's scene (hairpass render): the critter three-quarter on, a warm key and a cool rim.
[camera]
position = [1.55, 1.0, 2.45]
look_at = [0.0, 0.5, 0.0]
up = [0.0, 1.0, 0.0]
fov = 36.0
resolution = [{width}, {height}]

[[light]]
name = "key"
type = "distant"
direction = [-0.55, -0.7, -0.45]
intensity = 1.2
colour = [1.0, 0.95, 0.88]

[[light]]
name = "rim"
type = "distant"
direction = [0.6, -0.35, 0.7]
intensity = 0.7
colour = [0.75, 0.85, 1.0]

[skin]
obj = "creature.####.obj"
rest = "creature_rest.obj"

[hair]
control = "controlHairs.####.xml"
opacity = [0.9, 0.6]
"""


# the groups' shot: two more grooms on the same creature, each grown only where its painted density is
GROUP_GROOMS = {
    "mane": """\
# The mane (hairpass groom -p): long dark hair along the neck and the back of the head.
[groom]
density = {{ value = {density}, file = "mane_density.txt" }}
length = 0.16
length_random = 0.3
seed = 2
root_width = 0.004
tip_width = 0.001
root_colour = [0.06, 0.04, 0.03]
tip_colour = [0.22, 0.15, 0.09]
comb_direction = [-1.0, 0.3, 0.0]
comb_strength = 0.5
bend = 0.6
bend_random = 0.5
orientation_random = 30.0

[guard]
density = 0.0
""",
    "whiskers": """\
# The whiskers (hairpass groom -p): a few long, stiff, pale hairs on the snout.
[groom]
density = {{ value = {density}, file = "whiskers_density.txt" }}
length = 0.24
length_random = 0.25
seed = 3
root_width = 0.003
tip_width = 0.0006
root_colour = [0.85, 0.82, 0.76]
tip_colour = [0.97, 0.96, 0.93]
comb_strength = 0.0
bend = 0.25
bend_random = 0.5
orientation_random = 40.0

[guard]
density = 0.0
""",
}

GROUPS_SCENE = """\
# The demo's shot of three groups (hairpass render): one fragment list, one shadow map per light.
[render]
layers = ["tangent", "position", "normal", "v", "shading", "lit", "cryptomatte"]

[[hair]]
name = "body"
control = "controlHairs.####.xml"
opacity = [0.9, 0.6]

[[hair]]
name = "mane"
control = "mane.####.xml"
opacity = [0.95, 0.7]
clump = 0.6
clump_size = 0.03
[hair.shading]
ks = 0.55
primary_exponent = 60.0
secondary_tint = [0.9, 0.75, 0.6]

[[hair]]
name = "whiskers"
control = "whiskers.####.xml"
smooth_roots = "pn"
lit_layers = true
[hair.shading]
kd = 0.6
ks = 0.9
primary_exponent = 200.0
secondary_ks = 0.4
random_colour = 0.02
noise_low_weight = 0.0
noise_high_weight = 0.0
"""


def group_densities(rest) -> dict[str, np.ndarray]:
    """Per rest vertex, where the mane and the whiskers grow (0 to 1): the mane on a band along the top
    of the neck and the back of the head, the whiskers on the snout's sides."""
    P = rest.P.astype(np.float64)
    x, y, z = P[:, 0], P[:, 1], P[:, 2]
    ridge = np.clip(1 - np.abs(z) / 0.13, 0, 1) * np.clip((y - 0.74) / 0.06, 0, 1) * ((x > 0.05) & (x < 0.62))
    snout = np.clip((x - 0.84) / 0.04, 0, 1) * np.clip(1 - np.abs(y - 0.71) / 0.05, 0, 1) * (np.abs(z) > 0.04)
    return {"mane": ridge, "whiskers": snout}


def add_arguments(p):
    p.add_argument("-o", "--output", default="out", metavar="DIR", help="folder for everything the demo makes (default: out)")
    p.add_argument("--frames", default="1", metavar="RANGE", help="frames to render of the 4-frame loop, e.g. 1-4 (default: 1)")
    p.add_argument("--resolution", default="1280x720", metavar="WxH", help="image size (default: 1280x720)")
    p.add_argument("--density", type=float, default=48000.0, help="hairs per unit rest area (default: 48000, ~190k hairs)")
    p.add_argument("--groups", action="store_true", help="the shot of three named groups (body, mane, whiskers), "
                                                          "composited by the exact preset")


def run(args) -> int:
    out = Path(args.output)
    try:
        width, height = (int(x) for x in args.resolution.lower().split("x"))
    except ValueError:
        raise InputError(f"--resolution {args.resolution!r}: expected WIDTHxHEIGHT, e.g. 960x540") from None
    # the options checked as the files they go into will check them, before anything is made
    for flag, text, p, v in (("--density", f"{args.density:g}", PARAMS["density"], args.density),
                             ("--resolution", args.resolution, scene_mod.Camera.declaration("resolution"),
                              (width, height))):
        try:
            p.check(v)
        except ParamError:
            raise InputError(f"{flag} {text}: each must be in {p.interval()} ({p.doc})") from None
    limits.check("pixels", width * height, f"--resolution {args.resolution} is")
    frames = parse_frames(args.frames)
    if frames[0] < 1 or frames[-1] > 4:
        raise InputError(f"--frames {args.frames}: the demo's loop has frames 1-4")
    out.mkdir(parents=True, exist_ok=True)

    groups = getattr(args, "groups", False)
    steps = tqdm(total=4 + 2 * len(frames) + 2 * groups, desc="demo", unit="step", disable=None,   # a terminal's
                 bar_format="{desc}: {n}/{total} {bar} {elapsed} {postfix}")
    t0 = time.perf_counter()

    steps.set_postfix_str("creature")
    paths = creature.write(out, frames=4)
    rest = obj.read(paths[0])
    steps.update()

    steps.set_postfix_str("groom")
    write_text(out / "groom.toml", GROOM_TOML.format(density=args.density))
    params = load_params(out / "groom.toml")
    for f, p in enumerate(paths[1:], start=1):
        ch = groom(rest, params, pose=obj.read(p))
        controlfile.write(frame_path(out / "controlHairs.####.xml", f), ch)
    steps.update(2)

    name, text, preset = "demo", SCENE_TOML.format(width=width, height=height), presets.shake
    if groups:
        steps.set_postfix_str("groom the mane and the whiskers")
        _groom_groups(out, rest, paths, args.density)
        steps.update(2)
        name, preset = "demo_groups", presets.exact
        text = text[:text.index("[hair]")] + GROUPS_SCENE
    write_text(out / f"{name}.toml", text)
    scene = scene_mod.load(out / f"{name}.toml")
    steps.update()

    for f in frames:
        steps.set_postfix_str(f"render frame {f}")
        write_frame(scene, f, frame_path(out / f"{name}.####.exr", f))
        steps.update()
        steps.set_postfix_str(f"comp frame {f}")
        graph = preset(str(out / f"{name}.####.exr"))
        batch.run(graph, [f], str(out / f"{name}_comp.####.exr"), str(out / f"{name}_comp.####.png"), progress=False)
        steps.update()
    steps.set_postfix_str("done")
    steps.close()
    log.info("demo took %.1f s", time.perf_counter() - t0)
    extra = "groom_mane.toml, groom_whiskers.toml, mane.####.xml, whiskers.####.xml, " if groups else ""
    print(f"wrote {out}/: creature OBJs, groom.toml, controlHairs.####.xml, {extra}{name}.toml, "
          f"{name}.####.exr (passes), {name}_comp.####.exr and .png (composite)")
    return 0


def where_it_grows(ch):
    """The control hairs of the triangles that grow hair (density > 0), their points renumbered: a
    groom painted on a small part of the skin writes a small file (the same hairs: a triangle's hairs
    depend only on its own id, points and density; only smooth roots on the painted region's edge see
    fewer neighbours in their vertex normals)."""
    keep = np.nonzero(ch.density > 0)[0]
    used, tri = np.unique(ch.triangles[keep], return_inverse=True)
    per_point = {k: getattr(ch, k)[used] for k in ("cvs", "normal", "uv", "root_width", "tip_width",
                                                   "root_colour", "tip_colour")}
    for k in ("opacity", "vertex"):
        a = getattr(ch, k)
        per_point[k] = None if a is None else a[used]
    return replace(ch, triangle_id=ch.triangle_id[keep], triangles=tri.reshape(-1, 3).astype(np.int32),
                   density=ch.density[keep], rest_area=ch.rest_area[keep],
                   params={k: v[used] for k, v in ch.params.items()}, **per_point).validate()


def _groom_groups(out: Path, rest, paths, density: float) -> None:
    """The mane's and the whiskers' grooms, density maps and control-hair files, beside the body's."""
    for group, weight in group_densities(rest).items():
        write_text(out / f"{group}_density.txt", "".join(f"{w:.4f}\n" for w in weight))
        # the mane as dense as the body; the whiskers a fixed few (about 60 on the snout's sides)
        value = density if group == "mane" else 4000.0
        write_text(out / f"groom_{group}.toml", GROUP_GROOMS[group].format(density=f"{value:g}"))
        params = load_params(out / f"groom_{group}.toml")
        for f, p in enumerate(paths[1:], start=1):
            ch = groom(rest, params, pose=obj.read(p))
            controlfile.write(frame_path(out / f"{group}.####.xml", f), where_it_grows(ch))
