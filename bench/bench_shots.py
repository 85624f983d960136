"""Shots benchmark: a 24-frame, 100,000-hair animation at 1280x720, serial and on 2 local Dask workers,
and the hair cache's saving on a still shot. Figures are ratios against the serial run of this process,
the absolute times beside them.

    .venv/bin/python bench/bench_shots.py [--frames 24] [--hairs 100000] [--size 1280x720] [--still 6]
    .venv/bin/python bench/bench_shots.py --range [--frames 24] [--density 5250] [--size 960x540]

``--range``: a frame range against a loop of single-frame runs, whole processes as a user runs them:
``hairpass render --frames 1-24`` (one process: start-up, EGL, the shaders and the Dr.Jit kernels paid
once, each EXR written behind the next frame's render) against 24 ``hairpass render --frames N``
processes, ``--no-cache`` in both (every frame reads its control file, interpolates, builds its deep
shadow map: the work of an animated shot). Spot (bench/spot_scene.py) at ``--density`` (5,250: ~30,000
hairs) and ``--size``, one light with a 1024² deep shadow map, default passes. Prints the throughput
ratio and whether the files are byte-identical.

The inputs are made here: an icosphere skin per frame (sliding and squashing), control hairs on it
(hairpass.interpolate.synthetic) written as compact control-hair files, one per frame, and a scene
that interpolates them at render time — exactly what `hairpass render` does on a groomed shot.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

SCENE = """\
[camera]
position = [0.0, 0.3, 3.4]
look_at = [0.0, 0.0, 0.0]
fov = 35.0
resolution = [{w}, {h}]

[[light]]
name = "key"
direction = [-0.4, -1.0, -0.3]

[skin]
obj = "{obj}"

[hair]
control = "{control}"
"""


def make_inputs(folder: Path, frames, hairs: int, size, still=False) -> Path:
    from hairpass import controlfile, obj
    from hairpass.interpolate import expected_count, synthetic
    from hairpass.model import Mesh

    P0, tri = synthetic.icosphere(3, 0.7)
    probe = synthetic.from_mesh(P0, tri, density=1.0)
    density = hairs / expected_count(probe)
    for f in ([None] if still else frames):
        t = 0 if f is None else f
        P = (P0 * [1.0, 1.0 - 0.01 * t, 1.0] + [0.02 * t, 0.0, 0.0]).astype(np.float32)
        name = "" if f is None else f".{f:04d}"
        obj.write(folder / f"skin{name}.obj", Mesh(P=P, N=obj.vertex_normals(P, tri), triangles=tri,
                                                     uv=np.zeros((len(tri), 3, 2), np.float32)))
        ch = synthetic.from_mesh(P, tri, density=density, length=0.12, bend=0.4, root_width=0.004,
                                 tip_width=0.001, rest_P=P0)
        controlfile.write(folder / f"hair{name}.hpc", ch)
    pat = "" if still else ".####"
    scene = folder / ("still.toml" if still else "shot.toml")
    scene.write_text(SCENE.format(w=size[0], h=size[1], obj=f"skin{pat}.obj", control=f"hair{pat}.hpc"))
    return scene


def range_vs_singles(frames: int, density: float, size, work: Path, repeat: int):
    import os
    import subprocess
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import spot_scene

    scene = spot_scene.scene(work, density, size, name=f"range_d{density:g}_{size[0]}x{size[1]}.toml")
    hp = spot_scene.HAIRPASS

    def run(args):
        t = time.perf_counter()
        subprocess.run([str(hp), "render", str(scene), *map(str, args), "--no-cache", "--no-progress"], check=True)
        return time.perf_counter() - t

    run(["-o", work / "warm.exr"])   # the shader and kernel caches on disk warm, as on a user's second day
    singles, ranged = [], []
    for i in range(repeat):
        t = 0.0
        for f in range(1, frames + 1):
            t += run(["-o", work / "single" / "f.####.exr", "--frames", f])
        singles.append(t)
        ranged.append(run(["-o", work / "range" / "f.####.exr", "--frames", f"1-{frames}"]))
    same = all((work / "single" / f"f.{f:04d}.exr").read_bytes() == (work / "range" / f"f.{f:04d}.exr").read_bytes()
               for f in range(1, frames + 1))
    s, r = min(singles) / frames, min(ranged) / frames
    print(f"Spot, density {density:g}, {size[0]}x{size[1]}, {frames} frames, --no-cache, best of {repeat}; "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"   {frames} single-frame processes: {s:6.2f} s/frame ({min(singles):.1f} s)   1.00x")
    print(f"   one --frames 1-{frames} process:  {r:6.2f} s/frame ({min(ranged):.1f} s)   {s / r:.2f}x throughput; "
          f"files byte-identical to the single runs: {same}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--range", action="store_true", help="a --frames range against single-frame processes")
    ap.add_argument("--density", type=float, default=5250, help="--range: Spot's groom density")
    ap.add_argument("--repeat", type=int, default=1, help="--range: runs of each (best taken)")
    ap.add_argument("--frames", type=int, default=24)
    ap.add_argument("--hairs", type=int, default=100_000)
    ap.add_argument("--size", default="1280x720")
    ap.add_argument("--still", type=int, default=6, help="frames of the still shot for the cache figure")
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    if a.range:
        import os

        size = (960, 540) if a.size == "1280x720" else tuple(int(x) for x in a.size.split("x"))
        work = Path(tempfile.gettempdir()) / "hairpass-bench"
        range_vs_singles(a.frames, a.density, size, work, a.repeat)
        return
    size = tuple(int(x) for x in a.size.split("x"))
    frames = list(range(1, a.frames + 1))

    from hairpass import gl, render, shots
    from hairpass.scene import load
    from hairpass.shots import cache as cache_mod
    from hairpass.shots import farm

    with tempfile.TemporaryDirectory(prefix="bench_shots.") as tmp:
        tmp = Path(tmp)
        t0 = time.perf_counter()
        scene = make_inputs(tmp, frames, a.hairs, size)
        still = make_inputs(tmp, frames, a.hairs, size, still=True)
        print(f"inputs: {a.frames} frames, {a.hairs} hairs, {size[0]}x{size[1]}, made in {time.perf_counter() - t0:.1f} s")
        start_code = shots.code_files()
        ctx = gl.shared_context()
        print(f"GL_RENDERER: {gl.renderer(ctx)}{' (software)' if gl.is_software(ctx) else ''}")
        # warm-up: shader compiles and the Dr.Jit kernel are not part of the figures
        warm = shots.render_shot(scene, tmp / "warm.####.exr", frames[:1], cache=False, progress=False)
        warm.raise_for_failures()

        serial = shots.render_shot(scene, tmp / "serial" / "f.####.exr", frames, cache=False, progress=False)
        serial.raise_for_failures()
        per_serial = serial.seconds / len(frames)
        print(f"serial:          {per_serial:6.2f} s/frame  ({serial.seconds:.1f} s for {len(frames)})   1.00x")

        t0 = time.perf_counter()
        with farm.client(a.workers) as c:
            start = time.perf_counter() - t0
            # every worker opens its EGL context and renders one frame, as the serial run was warmed
            # (as a task pinned to each worker: tasks run in the worker's executor thread, where its context lives)
            c.gather([c.submit(shots.render_task, str(scene.resolve()), frames[0], str(tmp / f"warm{i}.exr"), None,
                               workers=[w], pure=False) for i, w in enumerate(c.scheduler_info()["workers"])])
            warm = time.perf_counter() - t0 - start
            done = {}
            jobs = [(str(scene.resolve()), f, str(tmp / "farm" / f"f.{f:04d}.exr"), None) for f in frames]
            fail = lambda j, msg: shots.FrameResult(j[1], j[2], False, message=msg)
            t2 = time.perf_counter()
            farm.run(c, shots.render_task, jobs, lambda j, r: done.__setitem__(j[1], r), fail)
            wall = time.perf_counter() - t2
        assert all(r.ok for r in done.values()), [r.message for r in done.values() if not r.ok][:1]
        differ = [f for f in frames
                  if (tmp / "serial" / f"f.{f:04d}.exr").read_bytes() != (tmp / "farm" / f"f.{f:04d}.exr").read_bytes()]
        same = not differ
        per_farm = wall / len(frames)
        print(f"{a.workers} Dask workers:  {per_farm:6.2f} s/frame  ({wall:.1f} s for {len(frames)})   "
              f"{per_serial / per_farm:.2f}x serial's throughput; byte-identical to serial: {same}")
        # the checkout may be edited while this runs: frames made by other code are not comparable
        other = sorted(f for f, r in done.items() if r.code != serial.code)
        other += [r.frame for r in serial.other_code]
        changed = sorted(set(serial.changed) | {k for k, v in shots.code_files().items() if start_code.get(k) != v}
                         | (start_code.keys() ^ shots.code_files().keys()))
        if other or changed:
            print(f"   sources changed during the run ({', '.join(changed[:5]) or 'a worker of another version'}): "
                  f"frames {sorted(set(other))} were rendered by other code, the comparison is void for them")
        for f in differ[:3]:  # say where and how much, for the renderer's determinism
            from hairpass import exr

            A, B = exr.read(tmp / "serial" / f"f.{f:04d}.exr"), exr.read(tmp / "farm" / f"f.{f:04d}.exr")
            worst = {k: (float(np.nanmax(np.abs(A.layers[k] - B.layers[k]))),
                         int((np.abs(A.layers[k] - B.layers[k]).max(-1) > 0).sum())) for k in A.layers}
            worst = {k: v for k, v in worst.items() if v[0] > 0}
            print(f"   frame {f} differs: " + ", ".join(f"{k or 'beauty'} max {d:.3g} on {n} px" for k, (d, n) in
                                                    sorted(worst.items(), key=lambda kv: -kv[1][1])[:4])
                  + ("" if worst else "only in metadata/bytes"))
        print(f"   (not counted: cluster start {start:.1f} s, a warm-up frame on every worker {warm:.1f} s)")

        # the cache on a still shot: the same control file every frame
        n = max(2, a.still)
        sf = frames[:n]
        cold = shots.render_shot(still, tmp / "s0" / "s.####.exr", sf, cache=False, progress=False)
        cached = shots.render_shot(still, tmp / "s1" / "s.####.exr", sf, cache=tmp / "cache", progress=False)
        sc = load(still)
        t0 = time.perf_counter()
        render.load_hairs(sc, 1)
        interp = time.perf_counter() - t0
        fresh = cache_mod.HairCache(tmp / "cache")
        t0 = time.perf_counter()
        fresh.get(cache_mod.key(sc, 1))
        disk = time.perf_counter() - t0
        pc, pw = cold.seconds / n, cached.seconds / n
        print(f"still shot, {n} frames: no cache {pc:.2f} s/frame, cache {pw:.2f} s/frame   "
              f"{pc / pw:.2f}x ({100 * (1 - pw / pc):.0f} % saved; hits {sum(r.cached for r in cached.results)}/{n})")
        print(f"   hair of one frame: interpolated {interp * 1000:.0f} ms, from a cache file {disk * 1000:.0f} ms "
              f"({interp / max(disk, 1e-9):.0f}x), from memory 0 ms")


if __name__ == "__main__":
    main()
