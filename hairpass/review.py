"""``hairpass review DIR [--compare OTHER_DIR]``: a self-contained review page and a contact sheet.

The page (one HTML file, no server, every image inside it) shows every pass of every frame, plays
them as a flipbook, wipes between two renders (A/B), sets the exposure and reads the float value under
the pointer. The pixels travel as RGBE (Radiance's shared-exponent encoding, ~1 % precision over 2^±127)
packed into opaque PNGs — RGB mantissas on the left half, the exponent on the right — so the page keeps
the float data and does the display transform itself: ``v · gain · 2^exposure`` then the sRGB curve
(IEC 61966-2-1), the same as :func:`display` here. Opaque PNGs without gamma chunks pass through the
browser's canvas untouched (an alpha channel would be premultiplied, which would ruin the mantissas).

The contact sheet is a PNG grid, a row per frame and a column per pass, labelled, through the same
display transform at exposure 0.

| option | default | meaning |
|---|---|---|
| ``-o``, ``--output`` | ``DIR/review.html`` | the page |
| ``--sheet`` | beside the page, ``*_contact.png`` | the contact sheet (``--no-sheet``: none) |
| ``--compare`` | none | a second folder of EXRs: the B side of the wipe (frames matched by number) |
| ``--max-width`` | 640 | pictures wider than this are reduced (area-averaged, in linear light) |
| ``--fps`` | 24 | flipbook speed |
| ``--passes`` | all | the passes to show, by the names the page uses (``beauty,alpha,diffuse_key``) |
"""

from __future__ import annotations

import argparse
import base64
import io
import json
import re
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InputError
from .files import atomic_path, write_text

TEMPLATE = Path(__file__).with_name("review_template.html")


@dataclass(frozen=True)
class View:
    """One picture of a frame: ``name`` as shown, ``layer`` and channel indices in it, ``gain`` for display."""

    name: str
    layer: str
    channels: tuple[int, ...]
    gain: float = 1.0


def frame_files(folder) -> list[tuple[int | None, Path]]:
    """The EXRs of a folder (hidden and temporary files left out), by frame number (the last digits)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError("no such folder of EXR files", folder)
    out = []
    for p in folder.iterdir():
        if p.suffix.lower() != ".exr" or p.name.startswith(".") or not p.is_file():
            continue
        m = re.findall(r"(\d+)", p.stem)
        out.append((int(m[-1]) if m else None, p))
    if not out:
        raise InputError("no .exr files in it; render some with `hairpass render`", folder)
    return sorted(out, key=lambda fp: (fp[0] is None, fp[0] or 0, fp[1].name))


def views_of(layers: dict[str, np.ndarray]) -> list[View]:
    """Every pass of a frame as pictures: colour layers as RGB, one-channel layers grey, beauty alpha apart."""
    order = sorted(layers, key=lambda n: (n != "", n))
    views = []
    for name in order:
        c = layers[name].shape[-1]
        label = name or "beauty"
        if c >= 3:
            views.append(View(label, name, (0, 1, 2)))
            if c == 4 and name == "":
                views.append(View("alpha", name, (3,)))
        else:
            views.append(View(label, name, (0,)))
    return views


def view_pixels(layers, view: View) -> np.ndarray:
    """(H, W, 3) float32 of a view, grey replicated; non-finite values (an empty depth) become 0."""
    a = layers[view.layer][..., list(view.channels)]
    if a.shape[-1] == 1:
        a = np.repeat(a, 3, axis=-1)
    return np.nan_to_num(a.astype(np.float32), nan=0.0, posinf=0.0, neginf=0.0)


def reduce(img: np.ndarray, max_width: int) -> np.ndarray:
    """Area-average an (H, W, C) picture in linear light down to at most ``max_width`` wide."""
    h, w = img.shape[:2]
    if w <= max_width:
        return img
    from skimage.transform import resize

    nh = max(1, round(h * max_width / w))
    return resize(img, (nh, max_width, img.shape[2]), order=1, anti_aliasing=True,
                  preserve_range=True).astype(np.float32)


def rgbe(img: np.ndarray) -> np.ndarray:
    """(H, W, 3) float → (H, 2W, 3) uint8: Radiance RGBE, mantissas left, exponent (in R) right.

    Negative values are clamped to 0 (the passes are non-negative); decode ``(m + 0.5) · 2^(e − 136)``.
    """
    v = np.maximum(img, 0).astype(np.float32)
    top = v.max(axis=-1)
    live = top > 1e-30  # smaller is stored as 0 (RGBE's exponent byte reaches 2^-128)
    _, exp = np.frexp(np.where(live, top, 1.0))  # top = mant · 2^exp, mant in [0.5, 1)
    scale = np.where(live, np.ldexp(np.float32(256.0), -exp), 0.0)  # = mant · 256 / top
    m = np.clip(np.floor(v * scale[..., None]), 0, 255).astype(np.uint8)
    e = np.where(live, np.clip(exp + 128, 1, 255), 0).astype(np.uint8)
    right = np.zeros_like(m)
    right[..., 0] = e
    return np.concatenate([m, right], axis=1)


def unrgbe(packed: np.ndarray) -> np.ndarray:
    """The inverse of :func:`rgbe` (what the page's JavaScript does)."""
    w = packed.shape[1] // 2
    m, e = packed[:, :w].astype(np.float32), packed[:, w:, 0].astype(np.int32)
    f = np.where(e > 0, np.ldexp(1.0, e - 136), 0.0).astype(np.float32)
    return np.where(e[..., None] > 0, (m + 0.5) * f[..., None], 0.0).astype(np.float32)


def display(img: np.ndarray, exposure: float = 0.0, gain: float = 1.0) -> np.ndarray:
    """Linear float → display sRGB in [0, 1]: ``v · gain · 2^exposure``, clamped, then the sRGB curve."""
    with warnings.catch_warnings():  # colour-science warns that matplotlib is absent
        warnings.simplefilter("ignore")
        import colour
    x = np.clip(img * np.float32(gain * 2.0 ** exposure), 0.0, 1.0)
    return colour.cctf_encoding(x, function="sRGB").astype(np.float32)


def png(a: np.ndarray) -> bytes:
    """uint8 (H, W, 3) → PNG bytes (no gamma or colour chunks, so browsers leave the values alone)."""
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(a, "RGB").save(buf, format="PNG", compress_level=6)
    return buf.getvalue()


def _uri(data: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(data).decode()


@dataclass
class Shot:
    """The frames of one folder, ready for the page: labels, views, and per frame per view (H, W, 3) float."""

    folder: Path
    frames: list
    views: list[View]
    pixels: list[list[np.ndarray]]


def load_shot(folder, max_width: int = 640, passes: list[str] | None = None) -> Shot:
    """The EXRs of ``folder`` as pictures; ``passes`` keeps only those views (by name, in that order)."""
    from . import exr

    files = frame_files(folder)
    images = [exr.read(p) for _, p in files]
    names: list[View] = []
    for im in images:  # the union of the frames' passes, in a stable order
        for v in views_of(im.layers):
            if all(v.name != n.name for n in names):
                names.append(v)
    if passes:
        unknown = [p for p in passes if all(v.name != p for v in names)]
        if unknown:
            raise InputError(f"no pass {', '.join(unknown)} in these frames (they have: "
                             f"{', '.join(v.name for v in names)})", folder)
        names = [next(v for v in names if v.name == p) for p in passes]
    shape = images[0].shape
    for (f, p), im in zip(files, images):
        if im.shape != shape:
            raise InputError(f"is {im.shape[1]}x{im.shape[0]}, the first frame {shape[1]}x{shape[0]}: "
                             "review one shot per folder", p)
    # depth and other data passes far from [0, 1] get a gain that maps their largest value to 1
    views = []
    for v in names:
        top = max(float(view_pixels(im.layers, v).max(initial=0)) for im in images if v.layer in im.layers)
        gain = 1.0 / top if v.name.startswith("depth") and top > 0 else 1.0
        views.append(View(v.name, v.layer, v.channels, gain))
    pixels = []
    for im in images:
        row = []
        for v in views:
            a = view_pixels(im.layers, v) if v.layer in im.layers else np.zeros(shape + (3,), np.float32)
            row.append(reduce(a, max_width))
        pixels.append(row)
    return Shot(Path(folder), [f for f, _ in files], views, pixels)


def page(a: Shot, b: Shot | None = None, fps: float = 24.0, title: str | None = None) -> str:
    """The review page's HTML text."""
    h, w = a.pixels[0][0].shape[:2]

    def side(s: Shot | None):
        if s is None:
            return None
        by_frame = dict(zip(s.frames, s.pixels))
        index = {v.name: i for i, v in enumerate(s.views)}
        out = []
        for f in a.frames:  # B frames matched to A by number; a missing one shows as empty
            row = by_frame.get(f)
            cells = []
            for v in a.views:
                img = row[index[v.name]] if row is not None and v.name in index else None
                if img is not None and img.shape[:2] != (h, w):
                    raise InputError(f"frame {f} is {img.shape[1]}x{img.shape[0]} after reduction, "
                                     f"the A side {w}x{h}: compare renders of the same size", s.folder)
                cells.append(_uri(png(rgbe(img))) if img is not None else None)
            out.append(cells)
        return out

    data = {
        "title": title or a.folder.name, "width": w, "height": h, "fps": fps,
        "frames": ["still" if f is None else f for f in a.frames],
        "views": [{"name": v.name, "gain": v.gain} for v in a.views],
        "a": side(a), "b": side(b), "a_name": str(a.folder), "b_name": str(b.folder) if b else None,
    }
    text = TEMPLATE.read_text()
    blob = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    return text.replace("/*REVIEW_DATA*/null", blob).replace("{{title}}", _html(data["title"]))


def _html(s: str) -> str:
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;")


def contact_sheet(shot: Shot, thumb_width: int = 200) -> np.ndarray:
    """(H, W, 3) uint8 grid: a row per frame, a column per pass, names on top and frame numbers at left."""
    from PIL import Image, ImageDraw, ImageFont

    font = ImageFont.load_default(size=13)
    h, w = shot.pixels[0][0].shape[:2]
    tw = min(thumb_width, w)
    th = max(1, round(h * tw / w))
    pad, head, left = 4, 20, 56
    W = left + len(shot.views) * (tw + pad) + pad
    H = head + len(shot.frames) * (th + pad) + pad
    sheet = Image.new("RGB", (W, H), (32, 32, 32))
    draw = ImageDraw.Draw(sheet)
    for j, v in enumerate(shot.views):
        x = left + pad + j * (tw + pad)
        draw.text((x, 3), _fit(draw, font, v.name, tw), fill=(230, 230, 230), font=font)
    for i, (f, row) in enumerate(zip(shot.frames, shot.pixels)):
        y = head + i * (th + pad)
        draw.text((6, y + th // 2 - 7), "still" if f is None else f"{f:04d}", fill=(230, 230, 230), font=font)
        for j, (v, img) in enumerate(zip(shot.views, row)):
            small = display(reduce(img, tw), 0.0, v.gain)
            cell = Image.fromarray(np.round(small * 255).astype(np.uint8), "RGB").resize((tw, th))
            sheet.paste(cell, (left + pad + j * (tw + pad), y))
    return np.asarray(sheet)


def _fit(draw, font, text, width):
    while text and draw.textlength(text, font=font) > width:
        text = text[:-1]
    return text


def add_arguments(p: argparse.ArgumentParser):
    p.add_argument("dir", metavar="DIR", help="a folder of EXR frames (what hairpass render wrote)")
    p.add_argument("-o", "--output", metavar="review.html", help="the page (default DIR/review.html)")
    p.add_argument("--compare", metavar="OTHER_DIR", help="a second render: the B side of the A/B wipe")
    p.add_argument("--sheet", metavar="sheet.png", help="the contact sheet (default beside the page)")
    p.add_argument("--no-sheet", action="store_true", help="no contact sheet")
    p.add_argument("--max-width", type=int, default=640, help="reduce wider pictures to this (default 640)")
    p.add_argument("--fps", type=float, default=24.0, help="flipbook speed (default 24)")
    p.add_argument("--passes", metavar="beauty,diffuse_key", help="only these passes (default: all)")


def run(args) -> int:
    if args.max_width < 8:
        raise InputError(f"--max-width {args.max_width}: must be at least 8 pixels")
    passes = [p.strip() for p in args.passes.split(",") if p.strip()] if args.passes else None
    a = load_shot(args.dir, args.max_width, passes)
    b = load_shot(args.compare, args.max_width, passes) if args.compare else None
    out = Path(args.output) if args.output else Path(args.dir) / "review.html"
    write_text(out, page(a, b, args.fps))
    print(out)
    if not args.no_sheet:
        sheet = Path(args.sheet) if args.sheet else out.with_name(out.stem + "_contact.png")
        data = png(contact_sheet(a))
        with atomic_path(sheet) as tmp:
            tmp.write_bytes(data)
        print(sheet)
    return 0
