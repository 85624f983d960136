"""Make docs/img/render_*.png:

* ``render_passes.png``: the passes of the built-in creature's fur (beauty, diffuse, specular, colour,
  coverage, tangent);
* ``render_quality_fur.png``: a crop of issue 13's dense fur (Spot, density 20000, 480×360), 4× enlarged:
  the old path (``[render] min_width = 1, segment_px = 6, masks = false``), the renderer as it is, and
  the independent reference (hairref, 256 rays a pixel);
* ``render_quality_shadow.png``: a crop of issue 13's plane of hair, its ``skin_shadow_key``, 4×
  enlarged: the old path (``shadow_footprint = false``), the renderer as it is, the reference.

    .venv/bin/python docs/render_pictures.py        (the reference is cached in bench/out/render)
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "bench"))

from bench_render import OLD, skin_obj  # noqa: E402
from hairref.measure import DENSE, measure_coverage, measure_skin_shadow  # noqa: E402

from hairpass import creature, gl, groom, scene as scene_mod  # noqa: E402
from hairpass.files import atomic_path  # noqa: E402
from hairpass.image import linear_to_srgb  # noqa: E402
from hairpass.interpolate import interpolate  # noqa: E402
from hairpass.render import render_frame  # noqa: E402

OUT = ROOT / "docs" / "img"
WORK = ROOT / "bench" / "out" / "render"
ZOOM = 4


def to8(x):
    return (np.clip(linear_to_srgb(np.clip(x, 0, None)), 0, 1) * 255 + 0.5).astype(np.uint8)


def grey8(x):
    """A [0, 1] value shown as is (coverage, shadow: data, not light)."""
    return (np.clip(x, 0, 1) * 255 + 0.5).astype(np.uint8)


def save(path, img):
    with atomic_path(path) as tmp:
        Image.fromarray(img).save(tmp, format="PNG")
    print("wrote", path)


def panels(images, labels):
    """Greyscale (h, w) images side by side, each ZOOM× enlarged (nearest), a label above each."""
    font = ImageFont.load_default(size=14)
    h, w = images[0].shape
    cell_w, top = w * ZOOM, 22
    sheet = Image.new("RGB", (len(images) * (cell_w + 6) - 6, h * ZOOM + top), (32, 32, 32))
    draw = ImageDraw.Draw(sheet)
    for i, (img, label) in enumerate(zip(images, labels)):
        big = Image.fromarray(grey8(img)).resize((cell_w, h * ZOOM), Image.NEAREST).convert("RGB")
        x = i * (cell_w + 6)
        sheet.paste(big, (x, top))
        draw.text((x + 4, 3), label, fill=(230, 230, 230), font=font)
    return np.asarray(sheet)


def passes_picture(ctx):
    rest = creature.pose(creature.make(resolution=48), 1)
    hairs = interpolate(groom.groom(rest, {"groom": {"density": 12000.0}}))
    sc = scene_mod.from_dict({"camera": {"position": [1.6, 1.2, 2.2], "look_at": [0.1, 0.55, 0.0], "fov": 34.0,
                                         "resolution": [480, 270]},
                              "light": [{"name": "key", "direction": [-0.4, -1.0, -0.5], "shadow": "deep"}]})
    L = render_frame(sc, ctx=ctx, hairs=hairs).layers
    A = L[""][..., 3:4]
    safe = np.maximum(A, 1e-6)
    bg = (1 - A) * 0.18
    tiles = [[to8(L[""][..., :3] + bg), to8(L["diffuse_key"] + bg)],
             [to8(L["specular_key"] * 4 + bg), to8(L["colour"] + bg)],
             [grey8(np.repeat(A, 3, axis=2)), to8(np.where(A > 0, L["tangent"] / safe * 0.5 + 0.5, 0.18) ** 2.2)]]
    save(OUT / "render_passes.png", np.concatenate([np.concatenate(r, axis=1) for r in tiles], axis=0))


def quality_pictures():
    obj = skin_obj(WORK)
    fur = {k: measure_coverage(WORK / "quality", obj, groom_params=DENSE, render_settings=s, spp=256)
           for k, s in (("old", OLD), ("new", None))}
    y0, x0, h, w = 40, 176, 48, 64    # the top of Spot's head: silhouette and mid coverage
    cut = lambda a: a[y0:y0 + h, x0:x0 + w]
    ref = fur["new"]["images"]["ref"]
    save(OUT / "render_quality_fur.png", panels(
        [cut(fur["old"]["images"]["A"]), cut(fur["new"]["images"]["A"]), cut(ref)],
        [f"old path: A, MAE {fur['old']['mae']:.3f}", f"now: A, MAE {fur['new']['mae']:.3f}",
         "reference, 256 rays a pixel"]))
    sh = {k: measure_skin_shadow(WORK / "quality", render_settings=s, spp=256)
          for k, s in (("old", {"shadow_footprint": False}), ("new", None))}
    y0, x0, h, w = 110, 160, 48, 64
    save(OUT / "render_quality_shadow.png", panels(
        [cut(sh["old"]["images"]["skin_shadow"]), cut(sh["new"]["images"]["skin_shadow"]),
         cut(sh["new"]["images"]["ref"])],
        [f"old path: skin_shadow, MAE {sh['old']['mae']:.3f}", f"now, MAE {sh['new']['mae']:.3f}",
         "reference, 256 rays a pixel"]))


def main():
    passes_picture(gl.create_context())
    quality_pictures()


if __name__ == "__main__":
    main()
