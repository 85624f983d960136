"""Benchmark of the pass renderer: what issue 13's exact antialiasing, filtered shadows and posed
shading cost, and what they buy, against the old path measured in the same run.

**Cost.** Spot (``../shared/data/spot``; the built-in creature where it is absent) groomed to ~300,000
hairs (``density = 52500, length = 0.05, seed = 3``), rendered at 1920×1080 with the skin, one distant
light with a 1024² deep shadow map and the default passes, twice per round in one process: the
renderer as it is, and the old path — ``[render] min_width = 1, segment_px = 6`` (a fixed segment
length, thin hair widened to a pixel), ``flatness = 16`` (so the length rule alone decides), ``masks =
false`` (fragments blended as uncorrelated) and ``shadow_footprint = false`` (lookups at the point).
What helps both alike (the per-hair shading on the host, the skin's depth-first pass and
coverage-only outline, the shadow pool read by shifts) is in both, so the ratio is the price of the
antialiasing and the filtering alone. Prints the best of ``--rounds`` (wall and process CPU seconds:
the machine may be shared; CPU time is the steadier), each stage, the fragments, and new / old.

**Quality.** Against hairref, the independent ray tracer of ``tests/hairref/`` (no code shared with the
renderer), on issue 13's scenes, for both paths: point 1 (dense fur, Spot at density 20000, 480×360,
hair alone) and the sparse groom: the ``A`` channel's per-pixel MAE, the reference's noise floor (two
seeds), MAE / floor, the total coverage ratio; point 2 (a groomed plane's skin shadow, 400×300): MAE
per pixel and the means. ``--scale`` traces a centred window of that fraction of each frame.

    .venv/bin/python bench/bench_render.py [--rounds 3] [--spp 256] [--scale 1.0] [--no-reference]
                                           [--no-cost] [--width 1920 --height 1080]

Runs unchanged on llvmpipe and on an NVIDIA EGL context (it prints GL_RENDERER). Never asserts on time.
"""

from __future__ import annotations

import argparse
import resource
import sys
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from hairpass import creature, gl, obj as obj_mod  # noqa: E402
from hairpass import scene as scene_mod  # noqa: E402
from hairpass.render import frame as frame_mod  # noqa: E402
from hairpass.render import load_hairs, load_skin, oit, render_frame, ribbons  # noqa: E402

from hairref.measure import (DENSE, SPARSE, groom, measure_coverage, measure_skin_shadow,  # noqa: E402
                             write_scene)

SPOT = ROOT.parent / "shared" / "data" / "spot" / "spot_triangulated.obj"
BIG = {"density": 52500.0, "length": 0.05, "seed": 3}        # ~300,000 hairs on Spot (area 5.71)
OLD = {"min_width": 1.0, "segment_px": 6.0, "flatness": 16.0, "masks": False, "shadow_footprint": False}
CAMERA = {"position": [0.0, 0.35, 3.4], "look_at": [0.0, 0.1, 0.0], "up": [0.0, 1.0, 0.0], "fov": 30.0}
LIGHT = {"name": "key", "type": "distant", "direction": [-0.4, -1.0, -0.3], "shadow": "deep",
         "shadow_resolution": 1024}


def skin_obj(work: Path) -> Path:
    """Spot, or the demo's creature written as an OBJ where ../shared/data is absent."""
    if SPOT.is_file():
        return SPOT
    path = work / "creature.obj"
    if not path.is_file():
        obj_mod.write(path, creature.pose(creature.make(), 1))
    return path


class Stages:
    """Wall and CPU seconds of the frame's stages, by wrapping them (each ends on a glFinish)."""

    def __init__(self, ctx):
        self.ctx, self.t = ctx, {}
        self._wrap(frame_mod, "draw_skin", "skin")
        self._wrap(ribbons.RibbonPass, "draw", "raster")
        self._wrap(oit.ResolvePass, "run", "resolve")
        self._wrap(frame_mod.shadow, "build", "shadow")

    def _wrap(self, owner, name, label):
        f = getattr(owner, name)

        def timed(*a, **k):
            self.ctx.finish()
            w, c = time.perf_counter(), time.process_time()
            out = f(*a, **k)
            self.ctx.finish()
            w0, c0 = self.t.get(label, (0.0, 0.0))
            self.t[label] = (w0 + time.perf_counter() - w, c0 + time.process_time() - c)
            return out

        setattr(owner, name, timed)


def cost(args, work: Path):
    obj = skin_obj(work)
    rib = groom(work, obj, BIG, "big")
    scene_path = write_scene(work / "big.toml", camera=CAMERA, resolution=(args.width, args.height),
                             lights=[LIGHT], rib=rib, skin=obj)
    scene = scene_mod.load(scene_path)
    ctx = gl.create_context()
    print(f"GL_RENDERER: {gl.renderer(ctx)}  ({'software' if gl.is_software(ctx) else 'GPU'})")
    hairs, skin = load_hairs(scene), load_skin(scene)
    print(f"\nCost: {len(hairs):,} hairs on {obj.name}, {args.width}x{args.height}, skin, 1 distant light "
          f"(1024² deep shadow map), default passes; best of {args.rounds} rounds (wall / CPU s)")
    stages = Stages(ctx)
    paths = {"new": scene.render, "old": replace(scene.render, **OLD)}
    best: dict = {k: {} for k in paths}
    frags = {}
    for r in range(args.rounds + 1):   # round 0 compiles the shaders
        for name, settings in paths.items():
            stages.t.clear()
            st = {}
            w, c = time.perf_counter(), time.process_time()
            render_frame(scene, ctx=ctx, hairs=hairs, skin=skin, settings=settings, stats=st)
            stages.t["frame"] = (time.perf_counter() - w, time.process_time() - c)
            frags[name] = st["fragments"]
            if r == 0:
                continue
            for k, (tw, tc) in stages.t.items():
                b = best[name].get(k, (1e9, 1e9))
                best[name][k] = (min(b[0], tw), min(b[1], tc))
    keys = ["frame", "shadow", "skin", "raster", "resolve"]
    print(f"  {'':6s}" + "".join(f"{k:>17s}" for k in keys) + "    fragments")
    for name in paths:
        print(f"  {name:6s}" + "".join(f"{best[name][k][0]:8.2f} /{best[name][k][1]:6.2f}" for k in keys)
              + f"   {frags[name]:,}")
    print("  new / old (CPU):" + "".join(f"  {k} x{best['new'][k][1] / best['old'][k][1]:.2f}" for k in keys)
          + f"   (wall frame x{best['new']['frame'][0] / best['old']['frame'][0]:.2f}; aim <= 1.3)")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"  peak memory (process RSS, with llvmpipe's 'GPU' memory on a CPU): {peak:.0f} MiB")


def quality(args, work: Path):
    window = None
    obj = skin_obj(work)
    print(f"\nQuality against hairref ({args.spp} rays a pixel, seeds 1 and 2; MAE over the pixels either "
          f"reference seed has hair in, grown by one)")
    for label, params in (("dense fur (point 1)", DENSE), ("sparse hair", SPARSE)):
        for path, settings in (("old", OLD), ("new", None)):
            res = (480, 360)
            if args.scale < 1:
                w, h = int(res[0] * args.scale), int(res[1] * args.scale)
                window = ((res[0] - w) // 2, (res[1] - h) // 2, w, h)
            f = measure_coverage(work / "quality", obj, groom_params=params, render_settings=settings,
                                 spp=args.spp, window=window)
            print(f"  {label:20s} {path}: A MAE {f['mae']:.4f}, floor {f['floor']:.4f}, MAE/floor "
                  f"{f['mae_over_floor']:.2f}, total {f['ratio']:.4f}, mid-coverage bias {f['bias_mid']:+.4f}"
                  f"  ({f['hairs']:,} hairs)")
    for path, settings in (("old", {"shadow_footprint": False}), ("new", None)):
        f = measure_skin_shadow(work / "quality", render_settings=settings, spp=args.spp)
        print(f"  plane skin shadow (point 2) {path}: MAE {f['mae']:.4f} per pixel, mean {f['mean_render']:.4f} "
              f"against {f['mean_ref']:.4f} (floor {f['floor']:.4f}; after a 1-px blur {f['mae_blur']:.4f})")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=3, help="timed rounds (one more compiles the shaders)")
    ap.add_argument("--width", type=int, default=1920)
    ap.add_argument("--height", type=int, default=1080)
    ap.add_argument("--spp", type=int, default=256, help="reference rays a pixel")
    ap.add_argument("--scale", type=float, default=1.0, help="trace a centred window this fraction of a frame")
    ap.add_argument("--work", type=Path, default=ROOT / "bench" / "out" / "render",
                    help="work folder, kept: grooms and references are reused while their inputs are the same")
    ap.add_argument("--no-reference", action="store_true", help="skip the quality half")
    ap.add_argument("--no-cost", action="store_true", help="skip the cost half")
    a = ap.parse_args()
    a.work.mkdir(parents=True, exist_ok=True)
    if not a.no_cost:
        cost(a, a.work)
    if not a.no_reference:
        quality(a, a.work)


if __name__ == "__main__":
    main()
