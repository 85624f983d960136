"""Make the pictures of docs/shading.md (docs/img/shading_*.png) from hairpass.shading's numpy twins.

The twins are the GLSL's maths, checked against it at sample points by tests/test_shading.py.
Run: .venv/bin/python docs/shading_figures.py
"""

from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from hairpass import shading
from hairpass.scene import Light, Shading

OUT = Path(__file__).resolve().parent / "img"
F = np.float32


def to_png(rgb):
    """Linear RGB → 8-bit sRGB (clipped for display only)."""
    x = np.clip(np.asarray(rgb, float), 0, 1)
    x = np.where(x <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055)
    return Image.fromarray((x * 255 + 0.5).astype(np.uint8))


def label(img, text, xy=(6, 4)):
    d = ImageDraw.Draw(img)
    d.text(xy, text, fill=(255, 255, 255), font=ImageFont.load_default(size=13),
           stroke_width=2, stroke_fill=(0, 0, 0))
    return img


def row(images, gap=4):
    w = sum(i.width for i in images) + gap * (len(images) - 1)
    out = Image.new("RGB", (w, max(i.height for i in images)), (30, 30, 30))
    x = 0
    for i in images:
        out.paste(i, (x, 0))
        x += i.width + gap
    return out


def distant(direction, intensity=1.0, colour=(1, 1, 1)):
    d = np.array(direction, float)
    return Light("key", "distant", d / np.linalg.norm(d), np.zeros(3), 30.0, 5.0, intensity, np.array(colour, float))


def hair_sheet(sh, size=256):
    """A sheet of hair combed over a cylinder (axis x), roots at the top, seen from +z: one column per hair."""
    ys, xs = np.mgrid[0:size, 0:size]
    x = (xs + 0.5) / size * 2 - 1
    y = 1 - (ys + 0.5) / size * 2                 # +1 top .. -1 bottom
    a = np.arcsin(np.clip(y, -1, 1))
    P = np.stack([x, np.sin(a), np.cos(a)], -1).astype(F)
    T = np.stack([np.zeros_like(a), -np.cos(a), np.sin(a)], -1).astype(F)   # root (top) → tip (bottom)
    n = size * size
    E = np.broadcast_to(np.array([0, 0, 1], F), (size, size, 3))
    col = (xs + 0.5) / size
    s = shading.HairSample(
        P=P.reshape(n, 3), T=T.reshape(n, 3), E=np.ascontiguousarray(E.reshape(n, 3)),
        S=np.stack([np.zeros_like(a), np.sin(a), np.cos(a)], -1).astype(F).reshape(n, 3),
        v=((1 - y) / 2).astype(F).reshape(n), uv=np.stack([col, np.full_like(col, 0.5)], -1).astype(F).reshape(n, 2),
        rand=shading.hash01(shading.hash_u32(xs.reshape(n).astype(np.uint32))),
        root_colour=np.broadcast_to(np.array([0.25, 0.16, 0.10], F), (n, 3)),
        tip_colour=np.broadcast_to(np.array([0.60, 0.48, 0.33], F), (n, 3)))
    light = distant([0.0, -0.35, -1.0])
    colour = shading.hair_colour(s, sh)
    diffuse, spec = shading.shade_hair(s, light, sh, colour=colour)
    shp = (size, size, 3)
    return colour.reshape(shp), diffuse.reshape(shp), spec.reshape(shp)


def fig_lobes():
    sh = Shading.from_table({"random_shift": 0.0, "noise_high_weight": 0.15, "secondary_tint": [1.0, 0.85, 0.7]})
    prim = Shading.from_table({"random_shift": 0.0, "secondary_ks": 0.0})
    sec = Shading.from_table({"random_shift": 0.0, "ks": 0.0})
    flat = Shading.from_table({"random_shift": 0.0, "primary_shift": 0.0, "secondary_ks": 0.0})
    c, d, s = hair_sheet(sh)
    _, _, s_prim = hair_sheet(prim)
    _, _, s_sec = hair_sheet(sec)
    _, _, s_flat = hair_sheet(flat)
    panels = [label(to_png(s_flat * 2), "unshifted (roots at top)"), label(to_png(s_prim * 2), "primary, s > 0"),
              label(to_png(s_sec * 4), "secondary x4, s < 0"), label(to_png(c), "colour"),
              label(to_png(d * c + s), "diffuse x colour + spec")]
    row(panels).save(OUT / "shading_lobes.png")


def fig_blend(size=200):
    """A skin sphere lit from the upper left, its hair lying flat, at 45 degrees, standing up."""
    ys, xs = np.mgrid[0:size, 0:size]
    x = (xs + 0.5) / size * 2 - 1
    y = 1 - (ys + 0.5) / size * 2
    r2 = x * x + y * y
    inside = r2 < 1
    S = np.stack([x, y, np.sqrt(np.clip(1 - r2, 0, 1))], -1).astype(F)
    L = np.broadcast_to(-distant([0.6, -0.5, -0.6]).direction.astype(F), S.shape)
    # combed "down the sphere": the tangent plane direction toward -y
    down = np.array([0, -1, 0], F)
    G = down - np.sum(down * S, -1, keepdims=True) * S
    G = G / np.maximum(np.linalg.norm(G, axis=-1, keepdims=True), 1e-6)
    panels = []
    for deg, name in ((0, "flat: N = S"), (45, "45 degrees"), (90, "standing: N.L = sin(T,L)")):
        b = np.radians(deg)
        T = (np.cos(b) * G + np.sin(b) * S).astype(F)
        diff = shading.blended_diffuse(T.reshape(-1, 3), S.reshape(-1, 3), L.reshape(-1, 3)).reshape(size, size)
        img = np.where(inside, diff, 0.05)[..., None] * np.array([0.8, 0.7, 0.6])
        panels.append(label(to_png(img), name))
    row(panels).save(OUT / "shading_blend.png")


def fig_noise(size=256):
    sh = Shading()
    ys, xs = np.mgrid[0:size, 0:size]
    uv = np.stack([(xs + 0.5) / size, 1 - (ys + 0.5) / size], -1).astype(F) * F(0.25)   # a quarter of uv space
    freq = (sh.noise_low_frequency * 4, sh.noise_high_frequency / 4)
    lo, hi = shading.colour_noise(uv, freq, 0)
    root, tip = np.array([0.55, 0.42, 0.28], F), np.array([0.25, 0.17, 0.10], F)
    v = np.full(uv.shape[:-1], 0.5, F)    # every pixel the hair's middle: what the noise alone does
    c = shading.hair_colour_at(root, tip, v, uv, np.full_like(v, 0.5), freq,
                               (sh.noise_low_weight, sh.noise_high_weight), 0, 0.0)
    panels = [label(to_png(np.repeat(lo[..., None], 3, -1)), f"low: {freq[0]:g} cells/uv"),
              label(to_png(np.repeat(hi[..., None], 3, -1)), f"high: {freq[1]:g} cells/uv"),
              label(to_png(np.broadcast_to((root + tip) / 2, c.shape).copy()), "root-tip blend at v = 0.5"),
              label(to_png(c), "palette mixed in by the weights")]
    row(panels).save(OUT / "shading_noise.png")


def fig_spot(size=256):
    """A spot light on a ground plane: cone 40 degrees, penumbra 0, 5, 15 degrees."""
    ys, xs = np.mgrid[0:size, 0:size]
    P = np.stack([(xs + 0.5) / size * 2 - 1, np.zeros((size, size)), (ys + 0.5) / size * 2 - 1], -1).astype(F)
    panels = []
    for pen in (0.0, 5.0, 15.0):
        light = Light("spot", "spot", np.array([0.0, -1.0, 0.0]), np.array([0.0, 2.0, 0.0]), 40.0, pen, 1.0,
                      np.ones(3))
        sk = shading.shade_skin(P.reshape(-1, 3), np.tile(np.array([0, 1, 0], F), (size * size, 1)),
                                np.zeros((size * size, 2), F), light, {"colour": [0.8, 0.8, 0.8]})
        panels.append(label(to_png(sk.reshape(size, size, 3)), f"penumbra {pen:g} deg"))
    row(panels).save(OUT / "shading_spot.png")


if __name__ == "__main__":
    OUT.mkdir(parents=True, exist_ok=True)
    fig_lobes()
    fig_blend()
    fig_noise()
    fig_spot()
    print("wrote", ", ".join(sorted(p.name for p in OUT.glob("shading_*.png"))))
