"""Make the pictures of docs/gerrycurl.md: ``.venv/bin/python docs/img/gerrycurl_pictures.py``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from hairpass.interpolate import InterpolateOptions, interpolate, synthetic

OUT = Path(__file__).parent
S = np.linspace(0, 1, 9)
B = np.stack([(1 - S) ** 3, 3 * S * (1 - S) ** 2, 3 * S ** 2 * (1 - S), S ** 3], axis=1)


def panel(hairs, title, view, size=360, scale=None, centre=None, controls=None, colour=None, width_px=None):
    img = Image.new("RGB", (size, size + 24), (250, 250, 247))
    d = ImageDraw.Draw(img)
    pts = np.einsum("sk,hkd->hsd", B, hairs.P) @ view.T
    every = pts.reshape(-1, 2)
    if controls is not None:
        every = np.concatenate([every, (np.einsum("sk,hkd->hsd", B, controls) @ view.T).reshape(-1, 2)])
    lo, hi = every.min(0), every.max(0)
    c = (lo + hi) / 2 if centre is None else centre
    sc = scale or 0.85 * size / max((hi - lo).max(), 1e-9)
    xy = (pts - c) * sc * np.array([1, -1]) + size / 2
    order = np.argsort(hairs.P[:, 0] @ np.cross(view[0], view[1]))
    for i in order:
        col = tuple(int(255 * v) for v in (hairs.colour[i, 1] if colour is None else colour))
        w = 1 if width_px is None else max(1, int(round(width_px * hairs.width[i, 0] / 0.002)))
        d.line([tuple(p) for p in xy[i]], fill=col, width=w)
    if controls is not None:
        cp = (np.einsum("sk,hkd->hsd", B, controls) @ view.T - c) * sc * np.array([1, -1]) + size / 2
        for line in cp:
            d.line([tuple(p) for p in line], fill=(200, 30, 30), width=3)
    d.text((8, size + 4), title, fill=(20, 20, 20))
    return img


def row(images):
    w = sum(i.width for i in images) + 8 * (len(images) - 1)
    out = Image.new("RGB", (w, images[0].height), (255, 255, 255))
    x = 0
    for i in images:
        out.paste(i, (x, 0))
        x += i.width + 8
    return out


def main():
    front = np.array([[1.0, 0, 0], [0, 1.0, 0]])
    oblique = np.array([[1.0, 0, -0.35], [0.0, 0.55, 0.83]])
    oblique /= np.linalg.norm(oblique, axis=1, keepdims=True)

    # 1. one triangle: control hairs (red) and the hairs between them
    P = np.array([[0, 0, 0], [1, 0, 0], [0.3, 0, 0.9]])
    ch = synthetic.from_mesh(P, [[0, 1, 2]], density=600.0, length=0.5, bend=0.6, seed=4)
    h = interpolate(ch)
    row([panel(h, f"{len(h)} hairs on one triangle from 3 control hairs (red)", oblique, controls=ch.cvs)]).save(
        OUT / "gerrycurl_interpolation.png")

    # 2. smooth roots on a coarse icosphere: the roots of a thin band around the silhouette
    V, F = synthetic.icosphere(1)
    ch = synthetic.from_mesh(V, F, density=3000.0, length=0.02)
    imgs = []
    for mode, title in (("", "flat triangles (thesis)"), ("pn", "smooth roots: PN triangles")):
        h = interpolate(ch, InterpolateOptions(smooth_roots=mode))
        band = np.abs(h.P[:, 0, 2]) < 0.05
        h = h.take(np.flatnonzero(band))
        err = np.abs(np.linalg.norm(h.P[:, 0], axis=1) - 1).mean()
        imgs.append(panel(h, f"{title}: mean |r - 1| = {err:.4f}", front, scale=170, centre=np.zeros(2),
                          colour=(0.2, 0.2, 0.25)))
    row(imgs).save(OUT / "gerrycurl_smooth_roots.png")

    # 3. clumping on a patch
    g = np.linspace(0, 1, 5)
    X, Z = np.meshgrid(g, g)
    P = np.stack([X.ravel(), np.zeros(X.size), Z.ravel()], axis=1)
    tris = [[i * 5 + j, i * 5 + j + 1, (i + 1) * 5 + j] for i in range(4) for j in range(4)] + \
           [[i * 5 + j + 1, (i + 1) * 5 + j + 1, (i + 1) * 5 + j] for i in range(4) for j in range(4)]
    tris = np.array(tris)[:, ::-1]
    ch = synthetic.from_mesh(P, tris, density=1500.0, length=0.35, bend=0.3, seed=2)
    imgs = [panel(interpolate(ch), "no clumping", oblique)]
    for s, rate in ((0.7, 1.0), (0.9, 2.5)):
        h = interpolate(ch, InterpolateOptions(clump=s, clump_size=0.15, clump_rate=rate, clump_noise=0.3))
        imgs.append(panel(h, f"clump {s}, size 0.15, rate {rate}", oblique))
    row(imgs).save(OUT / "gerrycurl_clumping.png")

    # 4. level of detail: keep f of the hairs, widen them by 1/f
    ch = synthetic.from_mesh(P, tris, density=500.0, length=0.3, bend=0.2, seed=3)
    imgs = []
    for f in (1.0, 0.5, 0.15):
        h = interpolate(ch, InterpolateOptions(lod_fraction=f))
        imgs.append(panel(h, f"f = {f}: {len(h)} hairs, width x {1 / f:.1f}", oblique, width_px=1.0,
                          colour=(0.35, 0.22, 0.12)))
    row(imgs).save(OUT / "gerrycurl_lod.png")


if __name__ == "__main__":
    main()
