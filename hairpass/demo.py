"""``hairpass demo``: the whole pipeline on the built-in creature, from files, in one command.

creature OBJs → groom (control-hair files, one per frame) → scene file → render (gerrycurl's hairs,
passes EXR) → the Shake preset → final EXR and PNG preview. Every intermediate file is written to the
output folder, so each stage can be re-run alone from the command line on what the demo left there.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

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


def add_arguments(p):
    p.add_argument("-o", "--output", default="out", metavar="DIR", help="folder for everything the demo makes (default: out)")
    p.add_argument("--frames", default="1", metavar="RANGE", help="frames to render of the 4-frame loop, e.g. 1-4 (default: 1)")
    p.add_argument("--resolution", default="1280x720", metavar="WxH", help="image size (default: 1280x720)")
    p.add_argument("--density", type=float, default=48000.0, help="hairs per unit rest area (default: 48000, ~190k hairs)")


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

    steps = tqdm(total=4 + 2 * len(frames), desc="demo", unit="step", disable=None,   # a bar on a terminal only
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

    write_text(out / "demo.toml", SCENE_TOML.format(width=width, height=height))
    scene = scene_mod.load(out / "demo.toml")
    steps.update()

    for f in frames:
        steps.set_postfix_str(f"render frame {f}")
        write_frame(scene, f, frame_path(out / "demo.####.exr", f))
        steps.update()
        steps.set_postfix_str(f"comp frame {f}")
        graph = presets.shake(str(out / "demo.####.exr"))
        batch.run(graph, [f], str(out / "demo_comp.####.exr"), str(out / "demo_comp.####.png"), progress=False)
        steps.update()
    steps.set_postfix_str("done")
    steps.close()
    log.info("demo took %.1f s", time.perf_counter() - t0)
    print(f"wrote {out}/: creature OBJs, groom.toml, controlHairs.####.xml, demo.toml, "
          f"demo.####.exr (passes), demo_comp.####.exr and .png (composite)")
    return 0
