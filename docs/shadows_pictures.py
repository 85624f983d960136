"""Make the pictures of docs/shadows.md: docs/img/shadows_*.png.

    .venv/bin/python docs/shadows_pictures.py

shadows_plane.png   V on a plane under a small hair patch: ray-traced reference, deep, depth (PCF), opacity
shadows_vz.png      one texel's visibility function: exact (lossless map) and compressed (eps = 0.05)
shadows_sphere.png  a furred sphere seen from the side: the skin's visibility (hair shadow + body)
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT / "tests"), str(ROOT / "bench")]

from hairpass import scene as sc  # noqa: E402
from hairpass import shadow  # noqa: E402
from hairpass.gl import create_context  # noqa: E402
from hairpass.shadow import deep  # noqa: E402

OUT = ROOT / "docs" / "img"


def grey(v, size):
    a = (np.clip(v, 0, 1) * 255).astype(np.uint8)
    return Image.fromarray(a).resize((size, size), Image.NEAREST)


def plane_figure(ctx):
    from test_shadow_plane import DIRECTION, patch, plane, reference, shadow_region

    hairs = patch()
    n = 64
    Q = shadow_region(hairs, n)
    panels, labels = [], []
    for mode in ("deep", "depth", "opacity"):
        s = sc.from_dict({"light": [{"name": "key", "type": "distant", "direction": DIRECTION.tolist(),
                                     "shadow": mode, "shadow_resolution": 256}]})
        maps = shadow.build(ctx, s, hairs, plane())
        if not panels:
            ref = reference(hairs, Q, maps.lights[0].frame)
            panels.append(ref)
            labels.append("ray-traced reference")
        v = maps.visibility(0, Q, is_hair=False)
        panels.append(v)
        labels.append(f"{mode}: MAE {np.abs(v - ref).mean():.3f}")
    size = 256
    img = Image.new("L", (len(panels) * (size + 8), size + 22), 255)
    d = ImageDraw.Draw(img)
    for i, (p, lab) in enumerate(zip(panels, labels)):
        img.paste(grey(p.reshape(n, n)[::-1], size), (i * (size + 8), 20))
        d.text((i * (size + 8) + 4, 4), lab, fill=0)
    img.save(OUT / "shadows_plane.png")


def vz_figure(ctx):
    from test_shadow_plane import DIRECTION, patch, plane

    hairs = patch(n=120, seed=8)
    maps = {}
    for eps in (0.0, 0.05):
        s = sc.from_dict({"light": [{"name": "key", "type": "distant", "direction": DIRECTION.tolist(),
                                     "shadow": "deep", "shadow_resolution": 128, "shadow_error": eps}]})
        maps[eps] = shadow.build(ctx, s, hairs, plane()).lights[0]
    m0 = maps[0.0]
    y, x = np.unravel_index(np.argmax(m0.index[..., 1]), m0.index.shape[:2])
    W, H, pad = 640, 300, 40
    img = Image.new("RGB", (W, H), "white")
    d = ImageDraw.Draw(img)
    z0, v0 = deep.decode(m0.nodes(x, y), m0.frame)
    z1, v1 = deep.decode(maps[0.05].nodes(x, y), m0.frame)
    lo, hi = z0.min() - 0.01, z0.max() + 0.01

    def px(z, v):
        return pad + (z - lo) / (hi - lo) * (W - 2 * pad), H - pad - v * (H - 2 * pad)

    d.rectangle([pad, pad, W - pad, H - pad], outline=(160, 160, 160))
    for z, v, colour, w in ((z0, v0, (0, 0, 0), 3), (z1, v1, (220, 40, 40), 2)):
        pts = [px(lo, 1.0)] + [px(a, b) for a, b in zip(z, v)] + [px(hi, v[-1])]
        d.line(pts, fill=colour, width=w)
        for a, b in zip(z, v):
            cx, cy = px(a, b)
            d.ellipse([cx - 3, cy - 3, cx + 3, cy + 3], outline=colour)
    n0, n1 = len(m0.nodes(x, y)), len(maps[0.05].nodes(x, y))
    d.text((pad, 10), f"texel ({x}, {y}): V(z), lossless {n0} nodes (black), eps = 0.05 {n1} nodes (red); "
           "a step is one node", fill=(0, 0, 0))
    d.text((pad, H - pad + 8), f"depth from the light {lo:.3f} .. {hi:.3f}", fill=(0, 0, 0))
    img.save(OUT / "shadows_vz.png")


def sphere_figure(ctx):
    from bench_shadow import fur, sphere

    hairs, skin = fur(60_000, length=0.12), sphere()
    direction = np.array([-0.6, -0.5, -0.4])
    s = sc.from_dict({"light": [{"name": "key", "type": "distant", "direction": direction.tolist(),
                                 "shadow": "deep", "shadow_resolution": 1024}]})
    maps = shadow.build(ctx, s, hairs, skin)
    n = 320
    g = np.linspace(-1.0, 1.0, n)
    X, Y = np.meshgrid(g, -g)
    inside = X ** 2 + Y ** 2 < 1.0
    Z = np.sqrt(np.maximum(0, 1 - X ** 2 - Y ** 2))   # the sphere's front, seen from +z
    P = np.stack([X, Y, Z], -1)[inside]
    L = -direction / np.linalg.norm(direction)
    v = maps.visibility(0, P, is_hair=False)
    lambert = np.clip(P @ L, 0, 1)
    img = np.ones((n, n, 3))
    img[inside] = np.stack([lambert * v, lambert * v, lambert * v], -1) * 0.9 + 0.05
    shade = np.ones((n, n))
    shade[inside] = v
    pic = Image.new("RGB", (2 * n + 8, n + 22), "white")
    pic.paste(Image.fromarray((img * 255).astype(np.uint8)), (0, 20))
    pic.paste(Image.fromarray((shade * 255).astype(np.uint8)).convert("RGB"), (n + 8, 20))
    d = ImageDraw.Draw(pic)
    d.text((4, 4), "skin: N.L x V (hair invisible)", fill=(0, 0, 0))
    d.text((n + 12, 4), "V at the skin (1 - skin_shadow)", fill=(0, 0, 0))
    pic.save(OUT / "shadows_sphere.png")


if __name__ == "__main__":
    OUT.mkdir(parents=True, exist_ok=True)
    ctx = create_context()
    plane_figure(ctx)
    vz_figure(ctx)
    sphere_figure(ctx)
    print("wrote", ", ".join(sorted(p.name for p in OUT.glob("shadows_*.png"))))
