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

    params_picture()


def _strip(columns=9, depth=0.06):
    """A thin strip of skin along x (normal +y): seen from the front it is the thesis' 1-D line."""
    from hairpass.model import Mesh
    from hairpass.obj import vertex_normals

    x = np.linspace(0, 1, columns)
    P = np.concatenate([np.stack([x, 0 * x, 0 * x], 1), np.stack([x, 0 * x, 0 * x + depth], 1)]).astype(np.float32)
    tris = []
    for i in range(columns - 1):
        a, b, c, d = i, i + 1, columns + i + 1, columns + i
        tris += [(a, d, c), (a, c, b)]
    tri = np.asarray(tris, np.int32)
    return Mesh(P=P, N=vertex_normals(P, tri), triangles=tri, uv=P[:, [0, 2]][tri].astype(np.float32)).validate()


def params_picture():
    """Fig. 5.2: control-point vs parameter-space interpolation, after one control hair's random bend."""
    from dataclasses import replace

    from hairpass.groom import grow
    from hairpass.groom import groom as make_groom

    front = np.array([[1.0, 0, 0], [0, 1.0, 0]])
    g = {"density": 3000.0, "save_params": True, "length": 0.3, "length_random": 0.0, "bend": 1.0,
         "bend_random": 1.0, "bend_rolloff": 0.0, "orientation_random": 0.0, "comb_strength": 0.0,
         "comb_normals": False, "comb_direction": [1.0, 0.0, 0.0]}
    groomed = make_groom(_strip(), {"groom": g, "guard": {"density": 0.0}})
    # Fig. 5.2: the control hairs' own draws gave the middle column its full bend, the others none
    x = groomed.cvs[:, 0, 0]
    bend = np.where(np.abs(x - 0.5) < 1e-6, 1.0, 0.0)
    p = groomed.params
    local = grow(p["length"], bend, p["bend_rolloff"], p["twist"], p["twist_rolloff"], p["orientation"],
                 direction=p["direction"], bend_direction=p["bend_direction"])
    cvs = (groomed.cvs[:, :1] + np.einsum("nkj,nji->nki", local, p["frame"].reshape(-1, 3, 3))).astype(np.float32)
    fig52 = replace(groomed, cvs=cvs, params={**p, "bend": bend.astype(np.float32)})
    rows = []
    for ch, what in ((fig52, "one control hair bent by its draw"), (groomed, "every control hair its own draw")):
        top = ch.cvs[:, 0, 2] < 0.03   # one row of control hairs (the other is behind it)
        imgs = []
        for on, mode in ((False, "control points (thesis)"), (True, "parameter space (each hair its own draw)")):
            h = interpolate(ch, InterpolateOptions(params=on))
            im = panel(h, f"{what}: {mode}", front, size=420, scale=330, centre=np.array([0.55, 0.15]),
                       controls=ch.cvs[top], colour=(0.3, 0.22, 0.15))
            strip = Image.new("RGB", (420, 164), (250, 250, 247))   # crop to the hairs and the title
            strip.paste(im.crop((0, 140, 420, 280)), (0, 0))
            strip.paste(im.crop((0, 420, 420, 444)), (0, 140))
            imgs.append(strip)
        rows.append(row(imgs))
    out = Image.new("RGB", (rows[0].width, sum(r.height for r in rows) + 8), (255, 255, 255))
    out.paste(rows[0], (0, 0))
    out.paste(rows[1], (0, rows[0].height + 8))
    out.save(OUT / "gerrycurl_params.png")


if __name__ == "__main__":
    main()
