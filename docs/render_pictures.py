"""Make docs/img/render_*.png: the passes of a small fur ball, and exact coverage beside the plain
baseline, enlarged.   .venv/bin/python docs/render_pictures.py"""

from __future__ import annotations

import sys
from pathlib import Path

import colour
import numpy as np
from skimage import io
from skimage.transform import resize

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))

from bench_render import fur_ball, make_scene, plain_msaa, silhouette_crop  # noqa: E402

from hairpass import gl  # noqa: E402
from hairpass.files import atomic_path  # noqa: E402
from hairpass.render import render_frame  # noqa: E402

OUT = ROOT / "docs" / "img"


def to8(rgb, exposure=1.0):
    x = colour.cctf_encoding(np.clip(rgb * exposure, 0, None), function="sRGB")
    return (np.clip(x, 0, 1) * 255 + 0.5).astype(np.uint8)


def over_grey(rgba):
    return rgba[..., :3] + (1 - rgba[..., 3:4]) * 0.18


def save(path, img):
    with atomic_path(path) as tmp:
        io.imsave(tmp, img, check_contrast=False)
    print("wrote", path)


def label_tiles(tiles):
    return np.concatenate([np.concatenate(row, axis=1) for row in tiles], axis=0)


def main():
    ctx = gl.create_context()
    W, H = 480, 270
    scene = make_scene(W, H)
    hairs = fur_ball(60_000)
    img = render_frame(scene, ctx=ctx, hairs=hairs)
    L = img.layers
    A = L[""][..., 3:4]
    safe = np.maximum(A, 1e-6)
    tiles = [[to8(over_grey(L[""])), to8(L["diffuse_key"] + (1 - A) * 0.18)],
             [to8(L["specular_key"] * 4 + (1 - A) * 0.18), to8(L["colour"] + (1 - A) * 0.18)],
             [to8(np.repeat(A, 3, axis=2)), to8(np.where(A > 0, L["tangent"] / safe * 0.5 + 0.5, 0.18) ** 2.2)]]
    save(OUT / "render_passes.png", label_tiles(tiles))

    crop = silhouette_crop(scene, 48)
    x0, y0, w, h = crop
    base, _, _ = plain_msaa(ctx, scene, hairs)
    ours = L[""][y0:y0 + h, x0:x0 + w]
    plain = base[y0:y0 + h, x0:x0 + w]
    big = lambda a: resize(a, (h * 8, w * 8), order=0, anti_aliasing=False)
    sep = np.full((h * 8, 4, 3), 255, np.uint8)
    save(OUT / "render_coverage.png",
         np.concatenate([to8(big(over_grey(ours))), sep, to8(big(over_grey(plain)))], axis=1))


if __name__ == "__main__":
    main()
