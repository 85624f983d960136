"""Make docs/img/groom_*.png: the deformations of hairpass.groom.grow and a groom preview.

Run: .venv/bin/python docs/groom_figures.py
"""

from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from hairpass.groom import groom, grow
from hairpass.groom.preview import preview

OUT = Path(__file__).resolve().parent / "img"
S = np.linspace(0, 1, 41)[:, None]
B = np.concatenate([(1 - S) ** 3, 3 * (1 - S) ** 2 * S, 3 * (1 - S) * S * S, S ** 3], 1)


def panel(title, cases, view, size=(900, 300)):
    """One row of hairs: cases = [(label, cvs (4, 3))]; view picks the plane: 'side' (x up z) or 'top' (x, y)."""
    W, H = size
    img = Image.new("RGB", size, (30, 32, 36))
    d = ImageDraw.Draw(img)
    font = ImageFont.load_default(size=16)
    d.text((12, 8), title, fill=(230, 230, 230), font=font)
    n = len(cases)
    cell = W / n
    scale = (H - 90) * (1.0 if view == "side" else 0.5)
    for k, (label, cv) in enumerate(cases):
        ox = cell * (k + 0.5) - (0.25 * scale if view == "side" else 0)
        oy = H - 40 if view == "side" else H / 2 + 10
        pts = B @ cv
        a, b = (pts[:, 0], pts[:, 2]) if view == "side" else (pts[:, 0], pts[:, 1])
        xy = [(ox + a[i] * scale, oy - b[i] * scale) for i in range(len(a))]
        if view == "side":
            d.line([(ox - 40, oy), (ox + 0.7 * scale, oy)], fill=(120, 100, 90), width=3)  # the skin
        else:
            d.ellipse([ox - 4, oy - 4, ox + 4, oy + 4], fill=(120, 100, 90))
        for i in range(len(xy) - 1):
            t = i / (len(xy) - 1)
            c = tuple(int(255 * ((1 - t) * r + t * q)) for r, q in zip((0.45, 0.3, 0.2), (0.95, 0.85, 0.6)))
            d.line([xy[i], xy[i + 1]], fill=c, width=4)
        for p in cv:  # the 4 control points
            x, y = (ox + p[0] * scale, oy - (p[2] if view == "side" else p[1]) * scale)
            d.rectangle([x - 3, y - 3, x + 3, y + 3], outline=(110, 170, 255))
        d.text((cell * k + 10, H - 26), label, fill=(200, 200, 200), font=font)
    return img


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    panel("bend (roll-off 0: circular arcs); squares are the 4 CVs",
          [(f"bend {b:g}", grow(1.0, bend=b)[0]) for b in (0, 0.25, 0.5, 0.75, 1.0, 1.5)], "side"
          ).save(OUT / "groom_bend.png")
    panel("bend roll-off at bend 0.9: w(s) = 1 - (1-s)^(1+rho)",
          [(f"roll-off {r:g}", grow(1.0, bend=0.9, bend_rolloff=r)[0]) for r in (0, 0.5, 1, 2, 4, 8)], "side"
          ).save(OUT / "groom_bend_rolloff.png")
    panel("twist at bend 0.6, seen from above the skin (root = dot)",
          [(f"twist {t:g}", grow(1.0, bend=0.6, twist=t)[0]) for t in (0, 0.1, 0.2, 0.3, 0.4, 0.5)], "top"
          ).save(OUT / "groom_twist.png")
    panel("orientation at bend 0.6, seen from above the skin",
          [(f"{o:g} deg", grow(1.0, bend=0.6, orientation=o)[0]) for o in (0, 45, 90, 135, 180, 270)], "top"
          ).save(OUT / "groom_orientation.png")
    spot = Path(__file__).resolve().parents[2] / "shared" / "data" / "spot" / "spot_triangulated.obj"
    if spot.exists():
        from hairpass import obj
        skin = obj.read(spot)
        ch = groom(skin)
        preview(OUT / "groom_preview.png", skin, ch, n=6000)
        ch = groom(skin, {"groom": {"comb_direction": [0.0, 0.0, -1.0], "comb_strength": 0.7, "bend": 0.8,
                                    "length": 0.12}})
        preview(OUT / "groom_comb.png", skin, ch, n=6000)


if __name__ == "__main__":
    main()
