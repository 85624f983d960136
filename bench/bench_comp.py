"""Benchmark of the compositor on a 1920×1080 frame with two lights (synthetic passes obeying the
renderer's formulas, hair over ~40% of the frame, skin under it; 34 float channels, ZIP).

Prints, each beside a plain numpy script doing the same arithmetic in the same process:
  * the Shake preset's time per frame, EXR read and write included (aim ≤ 0.5 s);
  * the re-evaluation after one Brightness change, everything upstream cached (aim ≤ 0.1 s).
The re-evaluation is the median of nine changes after the first (the first also pays for fresh
memory pages). Run: .venv/bin/python bench/bench_comp.py  (the numbers depend on the machine's load).
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from comp import presets
from comp.nodes.io import write
from comp.synthetic import passes
from hairpass import exr

W, H = 1920, 1080
LIGHTS = ("key", "fill")


def best(fn, n=3):
    times = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def numpy_arithmetic(L):
    A = L[""][..., 3:4]
    inv = np.where(A > 0, 1.0 / np.where(A > 0, A, 1.0), 0.0).astype(np.float32)
    c = L["colour"] * inv
    hair = np.zeros((H, W, 3), np.float32)
    skin = np.zeros((H, W, 3), np.float32)
    for l in LIGHTS:
        hair += (L[f"diffuse_{l}"] * inv * c + L[f"specular_{l}"] * inv) * (1.0 - L[f"shadow_{l}"] * inv)
        skin += L[f"skin_{l}"] * (1.0 - L[f"skin_shadow_{l}"])
    rgba = np.concatenate([hair * A, A], axis=-1)
    skin_rgba = np.concatenate([skin, L["skin"][..., 3:]], axis=-1)
    return rgba + skin_rgba * (1.0 - A)


def main() -> int:
    tmp = Path(tempfile.mkdtemp(prefix="bench_comp."))
    L = passes(H, W, LIGHTS, fragments=2, seed=1, hair_fraction=0.3)
    src = tmp / "out.0001.exr"
    exr.write(src, L)
    n_ch = sum(a.shape[2] for a in L.values())
    print(f"bench_comp: {W}x{H}, {len(LIGHTS)} lights, {n_ch} channels, {src.stat().st_size / 2**20:.0f} MiB EXR")

    # numpy script: read, the same arithmetic, write
    def numpy_frame():
        img = exr.read(src)
        exr.write(tmp / "np.exr", {"": numpy_arithmetic(img.layers)})

    t_read = best(lambda: exr.read(src))
    t_np_frame = best(numpy_frame)
    Lr = exr.read(src).layers
    t_np_math = best(lambda: numpy_arithmetic(Lr), 5)

    g = presets.shake(tmp / "out.####.exr")

    def preset_frame():
        g.cache.clear()
        write(g.evaluate(frame=1), tmp / "comp.0001.exr")

    t_preset = best(preset_frame)
    ref = numpy_arithmetic(Lr)
    got = exr.read(tmp / "comp.0001.exr").layers[""]
    err = float(np.abs(got - ref).max())

    g.evaluate(frame=1)  # warm
    tweaks = []
    before = sum(g.computed.values())
    for v in np.linspace(0.1, 0.9, 10):
        g["bright_key"].set(value=float(v))
        t = time.perf_counter()
        g.evaluate(frame=1)
        tweaks.append(time.perf_counter() - t)
    per = (sum(g.computed.values()) - before) / len(tweaks)
    t_first, t_tweak = tweaks[0], statistics.median(tweaks[1:])

    print(f"  EXR read alone                      {t_read:7.3f} s")
    print(f"  preset per frame (read+comp+write)  {t_preset:7.3f} s   numpy script {t_np_frame:7.3f} s   "
          f"ratio {t_preset / t_np_frame:5.2f}x   aim <= 0.5 s: {'met' if t_preset <= 0.5 else 'NOT met'}")
    print(f"  re-evaluation after a Brightness    {t_tweak:7.3f} s   numpy arithmetic {t_np_math:7.3f} s   "
          f"ratio {t_tweak / t_np_math:5.2f}x   aim <= 0.1 s: {'met' if t_tweak <= 0.1 else 'NOT met'}"
          f"   ({per:.0f} of {len(g.nodes)} nodes recomputed; the first change {t_first:.3f} s)")
    print(f"  preset vs numpy script, max |diff|  {err:.2e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
