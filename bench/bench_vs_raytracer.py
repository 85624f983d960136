"""hairpass against the peer a user would pick, Mitsuba 3 (llvm variant), whole process against whole process.

Scene (issue 14; bench/spot_scene.py): Spot groomed with ``length = 0.05``, ``density = 52500``
(~300,000 hairs), one distant light with a 1024² deep shadow map, default passes, 1920×1080, the camera
at (0, 0.35, 3.4) looking at (0, 0.1, 0), fov 30.

* ours: ``hairpass render SCENE -o ours.exr --no-cache --stats`` as a user runs it, start to file
  (best of ``--runs``), and each phase of its frame from ``--stats`` (start-up, load, skin with the
  shadow build, hair, EXR write);
* Mitsuba: ``bench/mitsuba_render.py`` in ``.venv-bench`` (``make bench-setup``): a process that loads
  the same hairs — each Bezier segment as the 4 control points of its exact B-spline, radius half the
  width, linear root to tip as ours — and the same skin, renders direct lighting with a box filter,
  and writes an RGBA EXR, at 4 spp and at increasing sample counts until its coverage error is no
  larger than ours;
* coverage: our EXR's ``A`` and Mitsuba's hair coverage (``cov.R``: albedo 1 on hair, 0 on skin, so the
  skin holds the hair out as ours does), each against a 256-spp Mitsuba reference, as the mean absolute
  error over the pixels the reference covers partly (0.01 < coverage < 0.99): where coverage is hard.

Prints both ratios (Mitsuba's time / ours: > 1 means we are faster), the errors and our phases.
``--sizes`` also runs ours at 30k (``density = 5250``) and 3M hairs (``density = 525000``), best of
``--runs`` with every run shown: whole process and peak RSS (the child's ``ru_maxrss``, llvmpipe's
"GPU" memory included; the most of the runs).

    .venv/bin/python bench/bench_vs_raytracer.py [--density 52500] [--size 1920x1080] [--runs 2] [--sizes]
"""

from __future__ import annotations

import argparse
import compileall
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import spot_scene  # noqa: E402

BENCH_PY = HERE.parent / ".venv-bench" / "bin" / "python"


def run_timed(cmd, env=None):
    """(wall seconds, peak RSS in MiB, stdout+stderr) of a child process, start to exit."""
    t = time.perf_counter()
    p = subprocess.Popen([str(c) for c in cmd], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         env={**os.environ, **(env or {})})
    out = p.stdout.read()
    _, status, ru = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t
    p.returncode = os.waitstatus_to_exitcode(status)
    text = out.decode(errors="replace")
    if p.returncode != 0:
        sys.exit(f"{' '.join(map(str, cmd))} failed ({p.returncode}):\n{text[-3000:]}")
    return wall, ru.ru_maxrss / 1024, text


def export_for_mitsuba(scene_path: Path, work: Path) -> tuple[Path, Path, int]:
    """The scene's hairs as a bsplinecurve file and its skin as a plain OBJ (made once per scene)."""
    from hairpass import render
    from hairpass.scene import load

    sc = load(scene_path)
    curves = work / f"{scene_path.stem}.bspline.txt"
    skin_obj = work / "spot_skin_plain.obj"
    hairs = render.load_hairs(sc)
    if not curves.is_file():
        P = hairs.P.astype(np.float64)                         # (H, 4, 3) Bezier
        r = hairs.width.astype(np.float64) / 2.0               # root, tip radius; linear in v
        R = np.stack([r[:, 0] + (r[:, 1] - r[:, 0]) * t for t in (0, 1 / 3, 2 / 3, 1)], axis=1)
        X = np.concatenate([P, R[..., None]], axis=2)          # (H, 4, 4): x y z radius as Bezier CVs
        # the exact B-spline control points of a cubic Bezier segment (the same curve, any parameter)
        M = np.array([[6, -7, 2, 0], [0, 2, -1, 0], [0, -1, 2, 0], [0, 2, -7, 6]], np.float64)
        B = np.einsum("ij,hjk->hik", M, X)
        tmp = curves.with_suffix(".part")
        with open(tmp, "w") as f:   # 4 lines of x y z r per curve, a blank line between curves
            for curve in B.tolist():
                f.write("\n".join(f"{x:.7g} {y:.7g} {z:.7g} {w:.7g}" for x, y, z, w in curve) + "\n\n")
        tmp.rename(curves)
    if not skin_obj.is_file():
        skin = render.load_skin(sc)
        with open(skin_obj, "w") as f:
            f.write("".join(f"v {x:.9g} {y:.9g} {z:.9g}\n" for x, y, z in skin.P.tolist()))
            f.write("".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in skin.triangles.tolist()))
    return curves, skin_obj, len(hairs)


def coverage_error(cov: np.ndarray, ref: np.ndarray) -> tuple[float, float]:
    """(mean |cov - ref| over the reference's partly covered pixels, over every pixel with hair in either)."""
    part = (ref > 0.01) & (ref < 0.99)
    anyhair = (ref > 0) | (cov > 0)
    d = np.abs(cov - ref)
    return float(d[part].mean()), float(d[anyhair].mean())


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--density", type=float, default=52500)
    ap.add_argument("--size", default="1920x1080")
    ap.add_argument("--runs", type=int, default=2, help="runs of each timed process (best taken)")
    ap.add_argument("--ref-spp", type=int, default=256)
    ap.add_argument("--spps", default="4,8,16,32,64,128", help="Mitsuba sample counts tried for equal error")
    ap.add_argument("--sizes", action="store_true", help="also 30k and 3M hairs (ours: whole process, peak RSS)")
    ap.add_argument("--work", default=os.path.join(tempfile.gettempdir(), "hairpass-bench"))
    a = ap.parse_args()
    work = Path(a.work)
    size = tuple(int(x) for x in a.size.split("x"))
    from hairpass import exr, jit

    if not BENCH_PY.is_file():
        sys.exit(f"{BENCH_PY} not found: run `make bench-setup` (Mitsuba in its own environment)")
    llvm = os.environ.get("DRJIT_LIBLLVM_PATH") or jit.find_libllvm()
    menv = {"DRJIT_LIBLLVM_PATH": llvm} if llvm else {}

    scene = spot_scene.scene(work, a.density, size)
    curves, skin_obj, n = export_for_mitsuba(scene, work)
    print(f"scene: Spot, {n} hairs, {size[0]}x{size[1]}, 1 distant light, 1024² deep shadow, default passes; "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")

    def mitsuba(spp, out):
        vec = lambda v: ",".join(map(str, v))   # --x=-0.4,... (a leading minus is not an option)
        cmd = [BENCH_PY, HERE / "mitsuba_render.py", curves, skin_obj, out, "--spp", spp, "--size", a.size,
               f"--camera={vec(spot_scene.CAMERA['position'])}", f"--look-at={vec(spot_scene.CAMERA['look_at'])}",
               "--fov", spot_scene.CAMERA["fov"], f"--light={vec(spot_scene.LIGHT_DIRECTION)}"]
        wall, rss, text = run_timed(cmd, menv)
        return wall, rss, exr.read(out).layers["cov"][..., 0], text.strip().splitlines()[-1]

    ref_path = work / f"mitsuba_ref_{a.ref_spp}spp_{scene.stem}.exr"
    if ref_path.is_file():
        ref = exr.read(ref_path).layers["cov"][..., 0]
        print(f"reference: Mitsuba {a.ref_spp} spp (from {ref_path})")
    else:
        wall, _, ref, line = mitsuba(a.ref_spp, ref_path)
        print(f"reference: Mitsuba {a.ref_spp} spp, {wall:.1f} s ({line})")

    # the package's bytecode, as an installed wheel has it: a checkout run with PYTHONDONTWRITEBYTECODE
    # set (these machines set it) would compile every module changed since in every timed process
    # (0.1-0.2 s of the start-up); Mitsuba's modules come compiled from their wheels
    compileall.compile_dir(str(HERE.parent / "hairpass"), quiet=1)
    # ours and Mitsuba at 4 spp, alternated, best of --runs
    ours_best, m4_best, stats = 1e9, 1e9, None
    for i in range(a.runs):
        out = work / "ours.exr"
        wall, rss, _ = run_timed([spot_scene.HAIRPASS, "render", scene, "-o", out, "--no-cache",
                                  "--stats", work / "ours_stats.json"])
        if wall < ours_best:
            ours_best, ours_rss = wall, rss
            stats = json.loads((work / "ours_stats.json").read_text())
            A = exr.read(out, layers=[""]).layers[""][..., 3]
        w4, _, c4, l4 = mitsuba(4, work / "mitsuba_4spp.exr")
        if w4 < m4_best:
            m4_best, cov4, line4 = w4, c4, l4
    e_ours, e_ours_all = coverage_error(A, ref)
    e4, e4_all = coverage_error(cov4, ref)
    f = stats["frames"][0]
    st = f["stats"]
    phases = [("start-up (imports, argument parsing)", stats["startup_s"])] + \
        [(k[:-2], st[k]) for k in st if k.endswith("_s") and k != "total_s"] + [("EXR write", f["write_seconds"])]
    print(f"\nours, whole process: {ours_best:.2f} s, peak RSS {ours_rss:.0f} MiB "
          f"({st.get('fragments', 0):,} fragments); phases of the best run:")
    for name, s in phases:
        print(f"   {name:40s} {s:6.2f} s")
    print(f"   {'(rest: EGL, scene, process exit)':40s} {ours_best - sum(s for _, s in phases):6.2f} s")
    print(f"Mitsuba 4 spp, whole process: {m4_best:.2f} s ({line4})")
    print(f"\ncoverage error vs Mitsuba {a.ref_spp} spp (partly covered pixels / all hair pixels):")
    print(f"   ours {e_ours:.4f} / {e_ours_all:.4f}     Mitsuba 4 spp {e4:.4f} / {e4_all:.4f}")

    matched = None
    for spp in [int(s) for s in a.spps.split(",")]:
        if spp == 4:
            e, wall = e4, m4_best
        else:
            wall, _, cov, _ = mitsuba(spp, work / f"mitsuba_{spp}spp.exr")
            e, _ = coverage_error(cov, ref)
        print(f"   Mitsuba {spp:4d} spp: error {e:.4f}, whole process {wall:.2f} s")
        if e <= e_ours:
            matched = (spp, wall, e)
            break
    print(f"\nratio at 4 spp (Mitsuba's time / ours): {m4_best / ours_best:.2f}x")
    if matched:
        print(f"ratio at equal coverage error (Mitsuba {matched[0]} spp, {matched[2]:.4f} <= ours {e_ours:.4f}): "
              f"{matched[1] / ours_best:.2f}x")
    else:
        print(f"ratio at equal coverage error: Mitsuba did not reach ours ({e_ours:.4f}) by {a.spps.split(',')[-1]} spp")

    if a.sizes:
        print(f"\nother sizes, ours, whole process (--no-cache), best of {a.runs} (every run in brackets):")
        for d in (5250, 525000):
            sc = spot_scene.scene(work, d, size)
            runs = []
            for i in range(a.runs):
                wall, rss, _ = run_timed([spot_scene.HAIRPASS, "render", sc, "-o", work / f"ours_d{d}.exr",
                                          "--no-cache", "--stats", work / f"ours_d{d}_{i}.json"])
                runs.append((wall, rss, i))
            wall, rss, i = min(runs)
            st = json.loads((work / f"ours_d{d}_{i}.json").read_text())["frames"][0]
            print(f"   density {d:>7g}: {wall:6.2f} s [{', '.join(f'{r[0]:.2f}' for r in runs)}], "
                  f"peak RSS {max(r[1] for r in runs):.0f} MiB, frame {st['seconds']:.2f} s, "
                  f"EXR write {st['write_seconds']:.2f} s")


if __name__ == "__main__":
    main()
