"""Benchmark of the compositor on a 1920×1080 frame with two lights.

The frame: synthetic passes obeying the renderer's formulas (hair over ~40% of the frame, skin under
it; 34 float channels of per-pixel noise, the hardest case for a lossless codec), or a real render
given with ``--passes out.0001.exr`` (e.g. ``hairpass demo --resolution 1920x1080``).

Prints, for the passes stored ZIP (the renderer's default) and ZSTD (``[render] compression = "zstd"``),
each beside a plain numpy script doing the same arithmetic with the same EXR read and write:
  * the Shake preset's time per frame, EXR read and write included (aim ≤ 0.5 s), computed in strips on
    every core and, as the baseline, every node on the whole frame on one thread;
  * the re-evaluation after one Brightness change, everything upstream cached (aim ≤ 0.1 s);
  * ``hairpass comp`` over --frames frames (copies of the one frame): per frame in this process, and
    on a local farm of one process per core (``--workers``; the farm's start is printed apart).
Times are medians of --repeat frames after a first one (which also pays for fresh memory pages); the
process keeps freed memory for the next frame, as ``hairpass comp`` does (hairpass.memory).
Run: .venv/bin/python bench/bench_comp.py [--passes FILE] [--repeat 5]  (numbers depend on the load).
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from comp import batch, presets
from comp.nodes.io import _STANDARD, write
from comp.synthetic import passes
from hairpass import exr
from hairpass.memory import reuse_freed_memory

W, H = 1920, 1080


def median_time(fn, n):
    fn()  # the first also pays for fresh memory pages
    times = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def numpy_arithmetic(L, lights):
    """The preset's formula as a plain numpy script: premultiplied passes, colour and shadow over A."""
    A = L[""][..., 3:4]
    inv = np.where(A > 0, 1.0 / np.where(A > 0, A, 1.0), 0.0).astype(np.float32)
    c = L["colour"] * inv
    hair = np.zeros(A.shape[:2] + (3,), np.float32)
    skin = np.zeros(A.shape[:2] + (3,), np.float32)
    for l in lights:
        hair += (L[f"diffuse_{l}"] * c + L[f"specular_{l}"]) * (1.0 - L[f"shadow_{l}"] * inv)
        skin += L[f"skin_{l}"] * (1.0 - L[f"skin_shadow_{l}"])
    rgba = np.concatenate([hair, A], axis=-1)
    skin_rgba = np.concatenate([skin, L["skin"][..., 3:]], axis=-1)
    return rgba + skin_rgba * (1.0 - A)


def bench(src: Path, tmp: Path, compression: str, lights, repeat: int) -> dict:
    out = tmp / f"comp_{compression}.0001.exr"

    def numpy_frame():
        img = exr.read(src)
        exr.write(tmp / "np.exr", {"": numpy_arithmetic(img.layers, lights)}, compression=compression)

    r = {"read": median_time(lambda: exr.read(src, planar=True), repeat),
         "numpy": median_time(numpy_frame, repeat)}
    pattern = str(src).replace(".0001.", ".####.")
    for mode, strip_rows, threads in (("strips", None, None), ("whole", 0, 1)):
        g = presets.shake(pattern)
        if strip_rows is not None:
            g.strip_rows, g.threads = strip_rows, threads

        def preset_frame():
            g.cache.clear()
            write(g.evaluate(frame=1), out, {"compression": compression})

        r[mode] = median_time(preset_frame, repeat)
        r[f"threads_{mode}"] = g.threads
    Lr = exr.read(src).layers
    ref = numpy_arithmetic(Lr, lights)
    r["np_math"] = median_time(lambda: numpy_arithmetic(Lr, lights), repeat)
    r["err"] = float(np.abs(exr.read(out).layers[""] - ref).max())

    g = presets.shake(pattern)
    g.evaluate(frame=1)  # warm
    tweaks, again = [], set()
    for v in np.linspace(0.1, 0.9, 2 * repeat):
        g[f"bright_{lights[0]}"].set(value=float(v))
        before = dict(g.computed)
        t = time.perf_counter()
        g.evaluate(frame=1)
        tweaks.append(time.perf_counter() - t)
        again |= {n for n in g.computed if g.computed[n] != before.get(n, 0)}
    r["tweak_first"], r["tweak"] = tweaks[0], statistics.median(tweaks[1:])
    r["recomputed"], r["nodes"] = len(again), len(g.nodes)
    return r


def bench_batch(src: Path, tmp: Path, compression: str, n_frames: int, workers: int) -> dict:
    """Per-frame wall time of a frame range: serial (strips on every core) and on a local farm."""
    from hairpass.shots import farm

    stem = str(src).replace(".0001.", ".")
    for f in range(2, n_frames + 1):
        os.link(src, stem.replace(".exr", f".{f:04d}.exr"))
    pattern = str(src).replace(".0001.", ".####.")
    g = presets.shake(pattern)
    frames = list(range(1, n_frames + 1))
    out = str(tmp / f"batch_{compression}.####.exr")
    r = {}
    t = time.perf_counter()
    batch.run(g, frames, out, progress=False, compression=compression)
    r["serial"] = (time.perf_counter() - t) / n_frames
    t = time.perf_counter()
    with farm.client(workers) as c:
        r["start"] = time.perf_counter() - t
        batch.run(g, frames[:workers], out, progress=False, compression=compression, client=c)  # warm workers
        t = time.perf_counter()
        batch.run(g, frames, out, progress=False, compression=compression, client=c)
        r["farm"] = (time.perf_counter() - t) / n_frames
    return r


def main() -> int:
    reuse_freed_memory()  # as `hairpass comp` does
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--passes", help="a rendered passes EXR with two or more lights (default: synthetic)")
    ap.add_argument("--repeat", type=int, default=5, help="frames timed per figure (median)")
    ap.add_argument("--frames", type=int, default=8, help="frames of the batch run")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="processes of the local farm")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench_comp."))
    try:
        if args.passes:
            img = exr.read(args.passes)
            L = img.layers
            meta = {k: v for k, v in img.meta.items() if k not in _STANDARD}
            what = f"render {args.passes}"
        else:
            L, meta = passes(H, W, ("key", "fill"), fragments=2, seed=1, hair_fraction=0.3), {}
            what = "synthetic passes"
        lights = sorted(k[len("diffuse_"):] for k in L if k.startswith("diffuse_"))
        h, w = L[""].shape[:2]
        n_ch = sum(a.shape[2] for a in L.values())
        print(f"bench_comp: {what}: {w}x{h}, lights {', '.join(lights)}, {n_ch} channels; "
              f"{os.cpu_count()} cores; load {os.getloadavg()[0]:.1f}")
        for compression in ("zip", "zstd"):
            src = tmp / f"passes_{compression}.0001.exr"
            exr.write(src, L, meta, compression=compression)
            r = bench(src, tmp, compression, lights, args.repeat)
            aim = lambda t, a: "met" if t <= a else "NOT met"
            print(f"\n  passes {compression.upper()} ({src.stat().st_size / 2**20:.0f} MiB), output {compression.upper()}")
            print(f"    EXR read alone                          {r['read']:7.3f} s")
            print(f"    numpy script per frame (read+math+write) {r['numpy']:7.3f} s")
            print(f"    preset per frame, whole frame, 1 thread  {r['whole']:7.3f} s   ratio to numpy {r['whole'] / r['numpy']:5.2f}x")
            print(f"    preset per frame, strips, {r['threads_strips']} threads     {r['strips']:7.3f} s   ratio to numpy "
                  f"{r['strips'] / r['numpy']:5.2f}x   to whole {r['strips'] / r['whole']:5.2f}x   "
                  f"aim <= 0.5 s: {aim(r['strips'], 0.5)}")
            print(f"    re-evaluation after a Brightness         {r['tweak']:7.3f} s   numpy arithmetic {r['np_math']:7.3f} s"
                  f"   ratio {r['tweak'] / r['np_math']:5.2f}x   aim <= 0.1 s: {aim(r['tweak'], 0.1)}"
                  f"   ({r['recomputed']} of {r['nodes']} nodes recomputed; the first change {r['tweak_first']:.3f} s)")
            print(f"    preset vs numpy script, max |diff|       {r['err']:.2e}")
            b = bench_batch(src, tmp, compression, args.frames, args.workers)
            print(f"    {args.frames} frames, per frame, this process   {b['serial']:7.3f} s")
            print(f"    {args.frames} frames, per frame, {args.workers} farm workers  {b['farm']:7.3f} s   ratio to this process "
                  f"{b['farm'] / b['serial']:5.2f}x   aim <= 0.5 s: {aim(b['farm'], 0.5)}   "
                  f"(+ {b['start']:.1f} s once to start the farm)")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
