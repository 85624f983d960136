"""Named groups on the demo creature (``hairpass demo --groups``): the figures of docs/render.md's
"Groups, mattes, exact passes and motion".

Prints: the Cryptomatte mattes' sum against A; the exact preset's and the Shake preset's error against
the renderer's beauty on the same frame; the motion layer's error moving each group to where it is on
the next frame; the EXR's size and channels with the default layers and with each layer on request;
the cost of motion blur per time sample, as ratios to one sample in the same run.

    .venv/bin/python bench/bench_groups.py [--resolution 640x360] [--density 20000] [--samples 4]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from comp import presets
from hairpass import cryptomatte, demo, exr, gl
from hairpass import scene as scene_mod
from hairpass.render import render_frame


def centroid(A, mask):
    rows, cols = np.nonzero(mask)
    w = A[rows, cols]
    return np.array([(w * (cols + 0.5)).sum(), (w * (A.shape[0] - rows - 0.5)).sum()]) / w.sum()


def motion_check(scene, ctx):
    """The motion layer against the next frame, on features that stand alone (the coverage of fur
    seen as a surface does not move where its hairs slide within its outline): the whiskers alone,
    and one body hair in 97 alone, without the skin; each one's coverage-weighted centre on frame 1
    moved by its coverage-weighted mean motion, against its centre on frame 2."""
    from hairpass.model import Hairs
    from hairpass.render import load_groups

    s = replace(scene, skin=None, render=replace(scene.render, layers=("motion", "position", "v")))
    frames = {f: load_groups(s, f) for f in (1, 2, 3)}
    for name, pick in (("whiskers", lambda g: [Hairs.empty(), Hairs.empty(), g[2]]),
                       ("body, 1 hair in 97", lambda g: [g[0].take(slice(0, None, 97)), Hairs.empty(),
                                                         Hairs.empty()])):
        load = lambda sc, f: pick(frames[f])
        a, b = render_frame(s, 1, ctx, loader=load), render_frame(s, 2, ctx, loader=load)
        A0, A1, m = a.layers[""][..., 3], b.layers[""][..., 3], a.layers["motion"]
        k0, k1 = A0 > 0.01, A1 > 0.01
        mean = (A0[k0][:, None] * m[k0]).sum(0) / A0[k0].sum()
        err = np.abs(centroid(A0, k0) + mean - centroid(A1, k1)).max()
        print(f"motion, {name}: centre moved by its mean motion {mean.round(2)} px is "
              f"{err:.3f} px from its centre on the next frame (a deforming feature's coverage is not kept)")
        if name.startswith("body"):   # (a whisker is too thin to hold a pixel alone: no per-pixel check)
            per_pixel(s, a, pick(frames[1])[0], pick(frames[2])[0])


def per_pixel(scene, img, now, nxt):
    """The motion layer where one hair covers a pixel alone, against that hair's own point there (its
    ``v``, from the v layer) projected on both frames."""
    from hairpass.render.camera import make_view

    A = img.layers[""][..., 3]
    one = A > 0.05
    P = img.layers["position"][one] / A[one, None] if "position" in img.layers else None
    if P is None:
        return
    v = img.layers["v"][one, 0] / A[one]
    a, b = now.P[:, 0].astype(np.float64), now.P[:, 3].astype(np.float64)
    # the hair whose curve passes nearest the pixel's point (a sample of each curve)
    t = np.linspace(0, 1, 33)
    bez = lambda Q, t: ((1 - t) ** 3)[:, None, None] * Q[None, :, 0] + (3 * (1 - t) ** 2 * t)[:, None, None] * \
        Q[None, :, 1] + (3 * (1 - t) * t * t)[:, None, None] * Q[None, :, 2] + (t ** 3)[:, None, None] * Q[None, :, 3]
    curve = bez(now.P.astype(np.float64), t)                             # (33, H, 3)
    d = np.linalg.norm(curve[None] - P[:, None, None], axis=-1).min(1)   # (n, H)
    hair = d.argmin(1)
    view = make_view(scene.camera)
    # only pixels of one hair: the next nearest more than 3 pixels away there
    px = np.linalg.norm(P - scene.camera.position, axis=1) / view.focal_px
    alone = np.sort(d, axis=1)[:, 1] > 3 * px if d.shape[1] > 1 else np.ones(len(P), bool)
    P, v, hair = P[alone], v[alone], hair[alone]
    one[one] = alone

    def window(X):
        c = np.c_[X, np.ones(len(X))] @ view.view_proj.T
        return (c[:, :2] / c[:, 3:] * 0.5 + 0.5) * np.array(view.resolution)

    pt = lambda Q, v: ((1 - v) ** 3)[:, None] * Q[:, 0] + (3 * (1 - v) ** 2 * v)[:, None] * Q[:, 1] + \
        (3 * (1 - v) * v * v)[:, None] * Q[:, 2] + (v ** 3)[:, None] * Q[:, 3]
    want = window(pt(nxt.P[hair].astype(np.float64), v)) - window(pt(now.P[hair].astype(np.float64), v))
    err = np.linalg.norm(img.layers["motion"][one] - want, axis=1)
    print(f"  per pixel covered by one hair ({one.sum()}): |motion - the hair's own step| median {np.median(err):.3f}, "
          f"95th percentile {np.percentile(err, 95):.3f} px")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--resolution", default="640x360")
    ap.add_argument("--density", type=float, default=20000.0)
    ap.add_argument("--samples", type=int, default=4, help="motion blur samples to time")
    args = ap.parse_args()
    ctx = gl.shared_context()
    print(f"GL_RENDERER: {gl.renderer(ctx)}")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        demo.run(argparse.Namespace(output=str(out), frames="1", resolution=args.resolution,
                                    density=args.density, groups=True))
        sc = scene_mod.load(out / "demo_groups.toml")
        img = exr.read(out / "demo_groups.0001.exr")
        A = img.layers[""][..., 3]
        ranks = [img.layers[k] for k in sorted(img.layers) if k.startswith("CryptoHair")]
        names = [g.name for g in sc.hair_groups]
        mattes = {n: cryptomatte.matte(ranks, [n]) for n in names + ["skin"]}
        err = np.abs(sum(mattes[n] for n in names) - A)
        print(f"groups {names}: {img.meta['hairCount']} hairs; matte pixels > 0.01: "
              + ", ".join(f"{n} {int((m > 0.01).sum())}" for n, m in mattes.items()))
        print(f"Cryptomatte: max |sum of the hair mattes - A| = {err.max():.2e}, mean {err.mean():.2e}")

        rgb = img.layers[""]
        for name, preset in (("exact", presets.exact), ("shake", presets.shake)):
            hair = preset(out / "demo_groups.####.exr").evaluate("hair", frame=1).rgba
            d = np.abs(hair - rgb)[A > 0]
            print(f"{name} preset vs the beauty: max |d| {d.max():.2e}, mean {d.mean():.2e} "
                  f"(beauty max {rgb.max():.3f}, mean over hair {rgb[..., :3][A > 0].mean():.3f})")

        base = replace(sc, render=replace(sc.render, layers=("tangent", "position", "normal", "v", "shading")))
        sizes = {}
        for extra in ((), ("lit",), ("cryptomatte",), ("motion",), ("lit", "cryptomatte", "motion")):
            s = replace(base, render=replace(base.render, layers=base.render.layers + extra))
            t0 = time.perf_counter()
            im = render_frame(s, 1, ctx)
            dt = time.perf_counter() - t0
            path = out / f"size_{'_'.join(extra) or 'default'}.exr"
            exr.write(path, im.layers, im.meta)
            n = sum(a.shape[-1] for a in im.layers.values())
            sizes[extra] = path.stat().st_size
            print(f"layers + {list(extra) or 'nothing'}: {n} channels, {path.stat().st_size / 1e6:.1f} MB "
                  f"(ZIP), {dt:.1f} s")
            if extra == ("motion",):
                motion_check(base, ctx)

        times = {}
        for n in (1, args.samples):
            s = replace(base, render=replace(base.render, motion_samples=n))
            t0 = time.perf_counter()
            render_frame(s, 2, ctx)
            times[n] = time.perf_counter() - t0
        print(f"motion blur: {args.samples} samples {times[args.samples]:.1f} s, 1 sample {times[1]:.1f} s: "
              f"x {times[args.samples] / times[1]:.2f} ({times[args.samples] / times[1] / args.samples:.2f} "
              f"of a frame per sample)")


if __name__ == "__main__":
    main()
