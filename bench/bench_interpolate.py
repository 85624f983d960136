"""gerrycurl benchmark: interpolation (Dr.Jit kernel vs the numpy reference, same process), RIB writing
(ASCII, binary vs numpy's savetxt-style %g formatting), and peak memory of 3 M hairs to RIB (subprocess).

Aims (issue 4, 2 cores): 300k hairs ≤ 60 ms and ≥ 5 M hairs/s; ASCII RIB ≤ 1 s; binary ≤ 0.2 s;
peak memory flat in the hair count and < 1 GB for 3 M hairs. The parameter-space mode (§5.4, groom.grow
per hair, numpy on both backends) against the control-point mode on the same groomed sphere
(``python bench/bench_interpolate.py params`` runs that figure alone).
"""

from __future__ import annotations

import io
import os
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np

HAIRS = 300_000


def control(n_hairs: int, level: int = 4):
    from hairpass.interpolate import synthetic

    V, F = synthetic.icosphere(level)
    return synthetic.from_mesh(V, F, density=n_hairs / (4 * np.pi * 0.99))


def best(fn, repeat=5):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


def peak_child(n_hairs: int) -> float:
    code = (f"import resource, tempfile, os; from bench.bench_interpolate import control; "
            f"from hairpass import rib; from hairpass.interpolate import iter_interpolate, InterpolateOptions; "
            f"ch = control({n_hairs}); d = tempfile.mkdtemp(); "
            f"n = rib.write(os.path.join(d, 'h.rib'), iter_interpolate(ch, InterpolateOptions(block=100000)), binary=True); "
            f"os.remove(os.path.join(d, 'h.rib')); "
            f"print(n, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                       cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    n, kb = r.stdout.split()
    return int(n), int(kb) / 1024


def groomed(n_hairs: int, level: int = 4):
    """A sphere groomed by hairpass.groom with the parameters saved (the parameter-space mode's input)."""
    from hairpass.groom import groom
    from hairpass.interpolate import synthetic
    from hairpass.model import Mesh
    from hairpass.obj import vertex_normals

    V, F = synthetic.icosphere(level)
    V = V.astype(np.float32)
    skin = Mesh(P=V, N=vertex_normals(V, F), triangles=F, uv=np.zeros((len(F), 3, 2), np.float32)).validate()
    return groom(skin, {"groom": {"density": n_hairs / (4 * np.pi * 0.99), "save_params": True},
                        "guard": {"density": 0.0}})


def bench_params():
    from hairpass.interpolate import InterpolateOptions, interpolate

    ch = groomed(HAIRS)
    cv_opt = InterpolateOptions(block=1 << 30)
    pm_opt = InterpolateOptions(params=True, block=1 << 30)
    ref_opt = InterpolateOptions(params=True, block=1 << 30, backend="numpy")
    interpolate(ch, cv_opt), interpolate(ch, pm_opt)  # compile once
    t_cv, h = best(lambda: interpolate(ch, cv_opt), 5)
    t_pm, _ = best(lambda: interpolate(ch, pm_opt), 3)
    t_ref, _ = best(lambda: interpolate(ch, ref_opt), 1)
    n = len(h)
    print(f"parameter-space mode, {n} hairs grown: Dr.Jit grow {t_pm:.2f} s ({n / t_pm / 1e6:.2f} M hairs/s), "
          f"numpy reference (groom.grow) {t_ref:.2f} s ({t_ref / t_pm:.1f}x); "
          f"{t_pm / t_cv:.0f}x the control-point mode's {t_cv * 1e3:.0f} ms")


def main():
    if sys.argv[1:] == ["params"]:
        bench_params()
        return
    from hairpass import rib
    from hairpass.interpolate import InterpolateOptions, interpolate

    ch = control(HAIRS)
    jit_opt, np_opt = InterpolateOptions(backend="jit", block=1 << 30), InterpolateOptions(backend="numpy", block=1 << 30)
    interpolate(ch, jit_opt)  # compile once
    t_np, h = best(lambda: interpolate(ch, np_opt), 3)
    t_jit, h = best(lambda: interpolate(ch, jit_opt), 7)
    n = len(h)
    print(f"interpolate {n} hairs: numpy {t_np * 1e3:.1f} ms, Dr.Jit {t_jit * 1e3:.1f} ms "
          f"({t_np / t_jit:.1f}x numpy, {n / t_jit / 1e6:.1f} M hairs/s; aims <= 60 ms, >= 5 M hairs/s)")

    def savetxt():
        buf = io.BytesIO()
        for a in (h.P.reshape(-1), h.width.reshape(-1), h.colour.reshape(-1)):
            np.savetxt(buf, a[None, :], fmt="%g")
        return buf
    t_g, _ = best(savetxt, 1)
    t_a, a = best(lambda: rib.to_bytes(h, binary=False), 3)
    t_b, b = best(lambda: rib.to_bytes(h, binary=True), 3)
    print(f"ASCII RIB: {t_a:.3f} s ({len(a) / 1e6:.0f} MB; numpy %g of P, width, Cs alone {t_g:.2f} s: "
          f"{t_g / t_a:.1f}x; aim <= 1 s)")
    print(f"binary RIB: {t_b:.3f} s ({len(b) / 1e6:.0f} MB; {t_a / t_b:.1f}x ASCII; aim <= 0.2 s)")
    for count in (300_000, 3_000_000):
        n_written, mb = peak_child(count)
        print(f"peak RSS, {n_written} hairs interpolated and streamed to binary RIB: {mb:.0f} MB")
    bench_params()
    print("(machine shared with other engineers' jobs: timings are noisy)")


if __name__ == "__main__":
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    main()
