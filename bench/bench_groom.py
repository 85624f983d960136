"""Groom and control-file throughput on a 100k-triangle skin (a subdivided sphere-ish grid).

Prints absolute times and the ratios the issue aims at: XML read >= 50k triangles/s, compact read
>= 50x faster than XML. The baseline (XML read) runs in the same process.
Run: .venv/bin/python bench/bench_groom.py [--triangles 100000]
"""

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from hairpass import controlfile, obj
from hairpass.groom import groom
from hairpass.model import Mesh


def sphere_grid(n_tri: int) -> Mesh:
    """A UV sphere of about n_tri triangles, with a UV seam (duplicate UVs along u = 0/1)."""
    k = int(np.sqrt(n_tri / 2))
    u, v = np.meshgrid(np.linspace(0, 1, k + 1), np.linspace(0.02, 0.98, k + 1), indexing="xy")
    th, ph = 2 * np.pi * u[:, :-1], np.pi * v[:, :-1]
    P = np.stack([np.sin(ph) * np.cos(th), np.cos(ph), np.sin(ph) * np.sin(th)], -1).reshape(-1, 3)
    idx = np.arange(k * (k + 1)).reshape(k + 1, k)
    a, b = idx[:-1], np.roll(idx[:-1], -1, axis=1)
    c, d = np.roll(idx[1:], -1, axis=1), idx[1:]
    tri = np.concatenate([np.stack([a, c, b], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)])
    uvv = np.stack([u, v], -1)
    ua, ub = uvv[:-1, :-1], uvv[:-1, 1:]
    uc, ud = uvv[1:, 1:], uvv[1:, :-1]
    uv = np.concatenate([np.stack([ua, uc, ub], -2).reshape(-1, 3, 2), np.stack([ua, ud, uc], -2).reshape(-1, 3, 2)])
    P = P.astype(np.float32)
    tri = tri.astype(np.int32)
    return Mesh(P=P, N=obj.vertex_normals(P, tri), triangles=tri, uv=uv.astype(np.float32)).validate()


def timed(fn, repeat=1):
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--triangles", type=int, default=100_000)
    args = ap.parse_args()
    skin = sphere_grid(args.triangles)
    T = len(skin.triangles)
    print(f"skin: {len(skin.P)} vertices, {T} triangles (machine shared with other jobs: figures are noisy)")
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        t_obj_w, _ = timed(lambda: obj.write(d / "skin.obj", skin))
        t_obj_r, skin = timed(lambda: obj.read(d / "skin.obj"))
        t_groom, ch = timed(lambda: groom(skin, {"groom": {"save_params": True}}), 2)
        print(f"OBJ write {t_obj_w:.2f} s, read {t_obj_r:.2f} s ({T / t_obj_r:,.0f} triangles/s)")
        print(f"groom: {t_groom:.2f} s ({T / t_groom:,.0f} triangles/s), {ch.n_points} control hairs, "
              f"{0 if ch.guard is None else len(ch.guard)} guard hairs")
        for label, c in (("with groom params", ch), ("contract only", _no_params(ch))):
            xml, hpc = d / "c.xml", d / "c.hpc"
            t_xw, _ = timed(lambda: controlfile.write(xml, c))
            t_xr, back = timed(lambda: controlfile.read(xml), 2)
            t_cw, _ = timed(lambda: controlfile.write(hpc, c))
            t_cr, _ = timed(lambda: controlfile.read(hpc), 5)
            sx, sc = xml.stat().st_size, hpc.stat().st_size
            print(f"[{label}]")
            print(f"  XML     write {t_xw:.2f} s  read {t_xr:.3f} s = {T / t_xr:,.0f} triangles/s "
                  f"(aim >= 50,000: {'met' if T / t_xr >= 50_000 else 'MISSED'})  size {sx / 1e6:.1f} MB")
            print(f"  compact write {t_cw:.3f} s  read {t_cr:.4f} s = {t_xr / t_cr:,.0f}x faster than XML "
                  f"(aim >= 50x: {'met' if t_xr / t_cr >= 50 else 'MISSED'})  size {sc / 1e6:.1f} MB "
                  f"({sx / sc:.1f}x smaller)")
            assert back.n_triangles == T


def _no_params(ch):
    from dataclasses import replace
    return replace(ch, params={})


if __name__ == "__main__":
    main()
