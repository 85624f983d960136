"""``hairpass groom SKIN.obj -p GROOM.toml -o controlHairs.xml [--frame ANIM.obj]``.

SKIN is the rest pose (t-pose) unless ``--rest`` names another file, in which case SKIN is the pose
to write. ``--frame`` is the animated pose this control file is for; with ``--frames 1-24`` and ``####``
in ``--frame`` and ``-o`` one file per frame is written (rest areas and triangle ids are the same in each).
"""

from __future__ import annotations

import logging
import time

from .. import controlfile, obj
from ..errors import InputError
from ..files import frame_path, has_pattern, parse_frames
from . import GUARD_PARAMS, groom, load_params
from .preview import preview

log = logging.getLogger("hairpass.groom")


def add_arguments(p):
    p.add_argument("skin", metavar="SKIN.obj", help="the skin: the rest (t-)pose, or the pose if --rest is given")
    p.add_argument("-p", "--params", metavar="GROOM.toml", help="groom parameters (every key optional)")
    p.add_argument("-o", "--output", required=True, metavar="controlHairs.xml",
                   help="control-hair file: .xml (the thesis' format) or .hpc (compact); #### for frames")
    p.add_argument("--frame", metavar="ANIM.obj", help="the animated pose of this control file (#### with --frames)")
    p.add_argument("--rest", metavar="REST.obj", help="the rest pose, when SKIN is an animated pose")
    p.add_argument("--frames", metavar="RANGE", help="frames to groom: 1-24, 1-24x2, 7, 1,5,9")
    p.add_argument("--preview", metavar="out.png", help="a quick picture of the groom (#### with --frames: one "
                                                        "per frame; a plain name: the first frame's)")
    p.add_argument("--preview-hairs", type=int, metavar="N",
                   help="hairs in the preview (the OTL's visual speed); default: the groom's preview_hairs")


def run(args) -> int:
    prm = load_params(args.params)
    rest = obj.read(args.rest or args.skin)
    frames = parse_frames(args.frames) if args.frames else [None]
    if args.frames and not (args.frame and has_pattern(args.frame)):
        raise InputError("--frames needs --frame with a #### pattern (one animated OBJ per frame)")
    if args.preview_hairs is not None and args.preview_hairs < 0:
        raise InputError(f"--preview-hairs {args.preview_hairs}: must be >= 0")
    for frame in frames:
        t0 = time.perf_counter()
        if args.frame:
            pose = obj.read(frame_path(args.frame, frame))
        elif args.rest:
            pose = obj.read(args.skin)
        else:
            pose = rest
        ch = groom(rest, prm, pose)
        out = frame_path(args.output, frame)
        controlfile.write(out, ch)
        guards = 0 if ch.guard is None else len(ch.guard)
        guard_note = (f"{guards:,} guard hairs ([guard] density = {prm.guard['density']:g}"
                      f"{', the default' if prm.guard['density'] == GUARD_PARAMS['density'].default else ''}; "
                      "0 for none)") if guards else "no guard hairs"
        print(f"hairpass: wrote {out}: {ch.n_triangles:,} triangles, {ch.n_points:,} control hairs, {guard_note}; "
              f"about {float((ch.density.astype(float) * ch.rest_area).sum()):,.0f} hairs at render time", flush=True)
        log.info("%s: %.2fs", out, time.perf_counter() - t0)
        if args.preview and (frame == frames[0] or has_pattern(args.preview)):
            n = args.preview_hairs if args.preview_hairs is not None else prm.groom["preview_hairs"]
            target = frame_path(args.preview, frame if has_pattern(args.preview) else None)
            preview(target, pose, ch, n)
            print(f"hairpass: wrote {target}: a preview of {n:,} hairs"
                  + ("" if has_pattern(args.preview) or len(frames) == 1 else f" on frame {frame}"), flush=True)
    return 0
