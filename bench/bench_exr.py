"""EXR output of the default 300k-hair 1080p frame: write time and size, float and half, 1 and N threads,
and what the write-behind process leaves to the render loop.

The frame is rendered once here (Spot, ``length = 0.05``, ``density = 52500``, one distant light with a
1024² deep shadow map, default passes, 1920×1080: bench/spot_scene.py), or read from ``--frame FILE``.
Every variant writes the same layers with ``hairpass.exr.write``, the variants interleaved, best of
``--repeat``; the baseline is the old write (float, ZIP, every pixel, OpenEXR's global pool at 0 threads, as the
bindings leave it). Also: read-back time, and half's largest relative error on the half channels.

    .venv/bin/python bench/bench_exr.py [--frame out.exr] [--repeat 3] [--work /tmp/hairpass-bench]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--frame", help="an EXR of the frame (default: render it)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--work", default=os.path.join(tempfile.gettempdir(), "hairpass-bench"))
    a = ap.parse_args()

    import OpenEXR

    from hairpass import exr
    from hairpass.scene.render import half_channels
    from hairpass.shots.writer import WriteBehind, available

    if a.frame:
        img = exr.read(a.frame)
        layers, meta = img.layers, {k: v for k, v in img.meta.items() if k in ("glRenderer", "hairCount")}
        whole, place = layers, {}
        print(f"frame: {a.frame}")
    else:
        import spot_scene
        from hairpass import gl, render
        from hairpass.scene import load

        sc = load(spot_scene.scene(Path(a.work)))
        t = time.perf_counter()
        # what write_frame writes: the layers of the frame's window (the part with hair or skin), placed
        img = render.render_frame(sc, None, gl.shared_context(), windowed=True)
        layers, meta = img.layers, img.meta
        whole, place = img.whole().layers, dict(offset=img.offset, size=img.size)
        print(f"frame: Spot, {meta['hairCount']} hairs, 1920x1080, rendered in {time.perf_counter() - t:.1f} s "
              f"({meta['glRenderer']})")
    n_ch = sum(v.shape[2] for v in layers.values())
    halves = half_channels(layers)
    print(f"{n_ch} channels; half = true stores {sum(len(exr.channel_names(k, v.shape[2])) for k, v in layers.items() if k in halves) + 3 * ('' in layers)} "
          f"of them as half (beauty RGB, diffuse, specular, shadow, colour, skin*); {os.cpu_count()} cores")

    out = Path(tempfile.mkdtemp(prefix="bench_exr.", dir=a.work if os.path.isdir(a.work) else None))
    H, W = next(iter(layers.values())).shape[:2]
    FH, FW = next(iter(whole.values())).shape[:2]
    t = time.perf_counter()
    box = exr.content_box(layers.values(), H, W)
    t_box = time.perf_counter() - t
    y0, y1, x0, x1 = box
    print(f"content box (the data window of crop = true): {x1 - x0}x{y1 - y0} of {FW}x{FH} = "
          f"{(x1 - x0) * (y1 - y0) / (FW * FH):.0%} of the pixels, found in {t_box:.3f} s (in the renderer's "
          f"{W}x{H} window)")
    D = -1   # OpenEXR's own ZIP level (4)
    variants = [  # name, compression, half, OpenEXR global threads, crop, ZIP level
        ("float ZIP, 1 thread (before)", "zip", False, 0, False, D),
        ("float ZIP, threads, whole", "zip", False, exr.THREADS, False, D),
        ("float ZIP 4, threads, crop", "zip", False, exr.THREADS, box, D),
        (f"float ZIP {exr.ZIP_LEVEL}, threads, crop (default)", "zip", False, exr.THREADS, box, exr.ZIP_LEVEL),
        (f"half ZIP {exr.ZIP_LEVEL}, threads, crop", "zip", halves, exr.THREADS, box, exr.ZIP_LEVEL),
        ("float ZSTD, threads, crop", "zstd", False, exr.THREADS, box, D),
        ("float RLE, threads, crop", "rle", False, exr.THREADS, box, D),
        ("half RLE, threads, crop", "rle", halves, exr.THREADS, box, D),
        ("float none, threads, crop", "none", False, exr.THREADS, box, D),
    ]
    DEFAULT = variants[3][0]
    best = {v[0]: (1e9, 0, 0.0) for v in variants}
    exr.write(out / "warm.exr", layers, meta)   # the pool started, pages touched
    for _ in range(a.repeat):
        for name, comp, half, threads, crop, level in variants:
            OpenEXR.set_global_thread_count(threads)
            exr.set_zip_level(level)
            path = out / _file(name)
            t, c = time.perf_counter(), time.process_time()
            if crop is False:   # every pixel: the whole frame's layers
                exr.write(path, whole, meta, compression=comp, half=half, crop=False)
            else:
                exr.write(path, layers, meta, compression=comp, half=half, crop=crop, **place)
            dt, dc = time.perf_counter() - t, time.process_time() - c
            if dt < best[name][0]:
                best[name] = (dt, path.stat().st_size, dc)
    OpenEXR.set_global_thread_count(exr.THREADS)
    exr.set_zip_level(exr.ZIP_LEVEL)
    base = best[variants[0][0]][0]
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"\n{'write (best of %d)' % a.repeat:40s} {'wall s':>7s} {'vs before':>10s} {'CPU s':>7s} {'MB':>7s}")
    for name, *_ in variants:
        dt, size, dc = best[name]
        print(f"{name:40s} {dt:7.3f} {base / dt:9.2f}x {dc:7.3f} {size / 1e6:7.1f}")

    reads = {}
    for _ in range(a.repeat):
        for name in ("float ZIP, threads, whole", DEFAULT, variants[4][0]):
            p = out / _file(name)
            t = time.perf_counter()
            back = exr.read(p)
            reads[name] = min(reads.get(name, 1e9), time.perf_counter() - t)
    print("read back (exr.read, threads): " + ", ".join(f"{k} {v:.3f} s" for k, v in reads.items()))
    worst = 0.0
    for name, arr in back.layers.items():
        if name in halves or name == "":
            ref = whole[name][..., :3] if name == "" else whole[name]
            got = arr[..., :3] if name == "" else arr
            nz = np.abs(ref) > 1e-4
            if nz.any():
                worst = max(worst, float((np.abs(got - ref)[nz] / np.abs(ref)[nz]).max()))
    print(f"half: largest relative error on the half channels (|x| > 1e-4) {worst:.2e} (2^-11 = {2.0 ** -11:.2e})")

    if available():
        hand, wrote = [], []
        with WriteBehind() as w:
            w.submit(out / "wb_warm.exr", layers, meta, crop=box, **place)   # starts the writer, touches the block
            w.drain()
            for i in range(a.repeat):
                t = time.perf_counter()
                w.submit(out / f"wb{i}.exr", layers, meta, crop=box, key=i, **place)
                hand.append(time.perf_counter() - t)
                (o,) = w.drain()
                assert o.ok, o.message
                wrote.append(o.seconds)
        same = (out / "wb0.exr").read_bytes() == (out / _file(DEFAULT)).read_bytes()
        print(f"write-behind (float ZIP, crop): the render loop is held {min(hand):.3f} s (copy into the shared block), "
              f"the writer process writes in {min(wrote):.3f} s; bytes identical to exr.write: {same}")
    for p in out.iterdir():
        p.unlink()
    out.rmdir()


def _file(name: str) -> str:
    return f"{name.replace(', ', '_').replace(' ', '_')}.exr"


if __name__ == "__main__":
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    main()
