"""Determinism stress check for the farm: the same frames rendered under different thread counts, in
parallel processes, and after different histories in one process, compared byte for byte.

    .venv/bin/python bench/determinism_shots.py [--hairs 30000] [--size 480x270] [--frames 4] [--repeat 2]

Each variant is a fresh process (``--child``) that renders the frames in a given order, ``--repeat``
times, and records a sha256 of every EXR and of every stage before it: the interpolated hairs, each
light's deep shadow map (index and pool), every layer's pixels, the metadata. The parent runs the
variants two at a time (so they also compete for the cores, as farm workers do) and prints, per
stage, which variants disagree with the first. The inputs are bench_shots.py's: control files
interpolated at render time, a posed skin per frame, a deep-shadowed key light.

Variants: the default environment; LP_NUM_THREADS=1 / 2 / 8 (llvmpipe's rasteriser threads);
the environment a Dask worker gets (OMP/MKL/OPENBLAS_NUM_THREADS=1, MALLOC_TRIM_THRESHOLD_); Dr.Jit
on one thread; OpenEXR on one thread; the frames in reverse order (another history for the per-process
state: the shadow build's fragment guess, the GL objects kept between frames).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from dataclasses import fields
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

VARIANTS = {
    "default": {},
    "lp1": {"LP_NUM_THREADS": "1"},
    "lp2": {"LP_NUM_THREADS": "2"},
    "lp8": {"LP_NUM_THREADS": "8"},
    "dask-env": {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
                 "MALLOC_TRIM_THRESHOLD_": "65536"},
    "drjit1": {"HP_DETERMINISM_DRJIT_THREADS": "1"},
    "exr1": {"HP_DETERMINISM_EXR_THREADS": "1"},
    "reversed": {"HP_DETERMINISM_REVERSED": "1"},
}


def sha(*arrays) -> str:
    import numpy as np

    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(str((a.dtype, a.shape)).encode())
        h.update(a.tobytes())
    return h.hexdigest()[:16]


def child(scene_path: str, frames: list[int], out: Path, repeat: int) -> dict:
    """Render ``frames`` ``repeat`` times in this process; per frame and stage the digests seen."""
    if os.environ.get("HP_DETERMINISM_DRJIT_THREADS"):
        from hairpass.jit import drjit

        drjit().set_thread_count(int(os.environ["HP_DETERMINISM_DRJIT_THREADS"]))
    from hairpass import exr, gl, render, shadow
    from hairpass.scene import load

    if os.environ.get("HP_DETERMINISM_EXR_THREADS"):
        exr.THREADS = int(os.environ["HP_DETERMINISM_EXR_THREADS"])
    if os.environ.get("HP_DETERMINISM_REVERSED"):
        frames = frames[::-1]
    scene = load(scene_path)
    ctx = gl.shared_context()
    seen: dict = {}
    for r in range(repeat):
        for f in frames:
            d = seen.setdefault(str(f), {})
            hairs = render.load_hairs(scene, f)
            skin = render.load_skin(scene, f)
            d.setdefault("hairs", set()).add(sha(*(getattr(hairs, k.name) for k in fields(hairs))))
            maps = shadow.build(ctx, scene, hairs, skin, f)
            try:
                for m in maps.lights:
                    d.setdefault(f"shadow_{m.name}", set()).add(sha(m.index, m.pool))
            finally:
                maps.release()
            path = out / f"r{r}.{f:04d}.exr"
            img = render.write_frame(scene, f, path, ctx=ctx, hairs=hairs, skin=skin)
            for k, a in img.layers.items():
                d.setdefault(f"layer:{k or 'beauty'}", set()).add(sha(a))
            d.setdefault("meta", set()).add(hashlib.sha256(repr(sorted((k, str(v)) for k, v in img.meta.items()))
                                                           .encode()).hexdigest()[:16])
            d.setdefault("exr-bytes", set()).add(hashlib.sha256(path.read_bytes()).hexdigest()[:16])
    return {f: {k: sorted(v) for k, v in d.items()} for f, d in seen.items()}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--hairs", type=int, default=30_000)
    ap.add_argument("--size", default="480x270")
    ap.add_argument("--frames", type=int, default=4)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--parallel", type=int, default=2, help="variants run at once")
    ap.add_argument("--variants", default=",".join(VARIANTS))
    ap.add_argument("--child", nargs=2, metavar=("SCENE", "OUT"), help=argparse.SUPPRESS)
    a = ap.parse_args()
    frames = list(range(1, a.frames + 1))
    if a.child:
        result = child(a.child[0], frames, Path(a.child[1]), a.repeat)
        (Path(a.child[1]) / "digests.json").write_text(json.dumps(result))
        return

    from bench_shots import make_inputs

    size = tuple(int(x) for x in a.size.split("x"))
    names = a.variants.split(",")
    with tempfile.TemporaryDirectory(prefix="determinism_shots.") as tmp:
        tmp = Path(tmp)
        scene = make_inputs(tmp, frames, a.hairs, size)
        print(f"{a.frames} frames, {a.hairs} hairs, {size[0]}x{size[1]}, {a.repeat} renders of each per process, "
              f"{a.parallel} processes at a time")
        procs, results = [], {}
        todo = list(names)
        while todo or procs:
            while todo and len(procs) < a.parallel:
                name = todo.pop(0)
                out = tmp / name
                out.mkdir()
                env = {**os.environ, **VARIANTS[name]}
                cmd = [sys.executable, __file__, "--child", str(scene), str(out), "--frames", str(a.frames),
                       "--repeat", str(a.repeat)]
                procs.append((name, out, subprocess.Popen(cmd, env=env, stderr=subprocess.PIPE, text=True)))
            name, out, p = procs.pop(0)
            _, err = p.communicate()
            if p.returncode:
                print(f"{name}: failed ({p.returncode}): {err.strip().splitlines()[-1:] }")
                continue
            results[name] = json.loads((out / "digests.json").read_text())
        base = names[0]
        stages = sorted({s for r in results.values() for f in r.values() for s in f})
        bad = False
        for name, r in results.items():
            diffs = []
            for f, d in r.items():
                for s in stages:
                    if len(d.get(s, [])) > 1:
                        diffs.append(f"frame {f} {s}: {len(d[s])} different results within the process")
                    elif name != base and d.get(s) != results[base][f].get(s):
                        diffs.append(f"frame {f} {s} differs from {base}")
            bad |= bool(diffs)
            print(f"{name:10s} {'same' if not diffs else 'DIFFERENT'}")
            for line in diffs[:12]:
                print(f"    {line}")
        print("all byte-identical" if not bad else "NOT deterministic (see above)")


if __name__ == "__main__":
    main()
