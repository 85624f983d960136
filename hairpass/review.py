"""``hairpass review DIR [--compare OTHER_DIR]``: a self-contained review page and a contact sheet.

The page (one HTML file, no server, every image inside it) shows every pass of every frame, plays
them as a flipbook, wipes between two renders (A/B), sets the exposure and reads the float value under
the pointer. The pixels travel as RGBE (Radiance's shared-exponent encoding, ~1 % precision over 2^±127)
packed into opaque PNGs — RGB mantissas on the left half, the exponent on the right — so the page keeps
the float data and does the display transform itself: ``v · gain · 2^exposure`` then the sRGB curve
(IEC 61966-2-1), the same as :func:`display` here. Opaque PNGs without gamma chunks pass through the
browser's canvas untouched (an alpha channel would be premultiplied, which would ruin the mantissas).

A folder may hold several shots: files are grouped by the name before the frame number
(``demo.0001.exr`` and ``demo_comp.0001.exr`` are frame 1 of the shots ``demo`` and ``demo_comp``, never
two renders of one frame); the page has a shot menu, and ``--compare`` matches B's shots to A's by name.

The contact sheet is one PNG for the folder, through the same display transform at exposure 0: per
shot a title bar (name, frames, passes, size), per frame a labelled group of thumbnails in a grid of at
most ``--columns`` columns, each thumbnail with its pass name above it.

| option | default | meaning |
|---|---|---|
| ``-o``, ``--output`` | ``DIR/review.html`` | the page |
| ``--sheet`` | beside the page, ``*_contact.png`` | the contact sheet (``--no-sheet``: none) |
| ``--compare`` | none | a second folder of EXRs: the B side of the wipe (frames matched by number) |
| ``--max-width`` | 640 | pictures wider than this are reduced (area-averaged, in linear light) |
| ``--fps`` | 24 | flipbook speed |
| ``--passes`` | all | the passes to show, by the names the page uses (``beauty,alpha,diffuse_key``) |
| ``--columns`` | 6 | thumbnails per row of the contact sheet |
| ``--thumb-width`` | 200 | width of a contact-sheet thumbnail |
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


# a file's stem is its shot's name, then (after an optional . _ or -) the frame number
_STEM = re.compile(r"^(?P<shot>.*?)[._-]?(?P<frame>\d+)$")


def shot_and_frame(path) -> tuple[str, int | None]:
    """(shot name, frame number) of an EXR's name: ``demo_comp.0001.exr`` -> ("demo_comp", 1),
    ``still.exr`` -> ("still", None); a name that is only digits is frame N of the shot ""."""
    stem = Path(path).stem
    m = _STEM.match(stem)
    return (m["shot"], int(m["frame"])) if m else (stem, None)


def frame_files(folder) -> list[tuple[int | None, Path]]:
    """The EXRs of a folder (hidden and temporary files left out), by frame number (the last digits)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError("no such folder of EXR files", folder)
    out = []
    for p in folder.iterdir():
        if p.suffix.lower() != ".exr" or p.name.startswith(".") or not p.is_file():
            continue
        out.append((shot_and_frame(p)[1], p))
    if not out:
        raise InputError("no .exr files in it; render some with `hairpass render`", folder)
    return sorted(out, key=lambda fp: (fp[0] is None, fp[0] or 0, fp[1].name))


def shot_files(folder) -> dict[str, list[tuple[int | None, Path]]]:
    """The folder's EXRs grouped by shot name (sorted), each shot's frames in order."""
    shots: dict[str, list] = {}
    for f, p in frame_files(folder):
        shots.setdefault(shot_and_frame(p)[0], []).append((f, p))
    return dict(sorted(shots.items()))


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
    """The frames of one shot, ready for the page: labels, views, and per frame per view (H, W, 3) float.

    name: the shot's name (the file names less their frame numbers); size: (width, height) of its EXRs.
    """

    folder: Path
    frames: list
    views: list[View]
    pixels: list[list[np.ndarray]]
    name: str = ""
    size: tuple[int, int] = (0, 0)

    @property
    def label(self) -> str:
        return self.name or self.folder.name


def load_shots(folder, max_width: int = 640, passes: list[str] | None = None) -> list[Shot]:
    """Every shot of ``folder`` (by name); ``passes`` keeps those of its views that each shot has, and
    a shot with none of them is left out (a pass that no shot has is an error)."""
    shots, have = [], []
    for name, files in shot_files(folder).items():
        shot, views = _load(folder, name, files, max_width, passes, strict=False)
        have += [v for v in views if v not in have]
        if shot is not None:
            shots.append(shot)
    unknown = [p for p in passes or [] if p not in have]
    if unknown:
        raise InputError(f"no pass {', '.join(unknown)} in these frames (they have: {', '.join(have)})", folder)
    return shots


def load_shot(folder, max_width: int = 640, passes: list[str] | None = None, name: str | None = None) -> Shot:
    """The EXRs of one shot of ``folder`` as pictures (``name``: which; None: the folder's only shot);
    ``passes`` keeps only those views (by name, in that order)."""
    groups = shot_files(folder)
    if name is None:
        if len(groups) > 1:
            raise InputError(f"holds {len(groups)} shots ({', '.join(repr(n) for n in groups)}): name one, "
                             "or load them all with load_shots", folder)
        name = next(iter(groups))
    if name not in groups:
        raise InputError(f"no shot {name!r} (it has: {', '.join(repr(n) for n in groups)})", folder)
    return _load(folder, name, groups[name], max_width, passes)[0]


def _load(folder, name, files, max_width, passes, strict: bool = True) -> tuple[Shot | None, list[str]]:
    """One shot's pictures, and the names of all the views it has. ``passes``: the views to keep, in
    that order; one the shot lacks is an error if ``strict``, else left out (no shot if none is left)."""
    from . import exr

    images = [exr.read(p) for _, p in files]
    names: list[View] = []
    for im in images:  # the union of the frames' passes, in a stable order
        for v in views_of(im.layers):
            if all(v.name != n.name for n in names):
                names.append(v)
    every = list(names)
    if passes:
        unknown = [p for p in passes if all(v.name != p for v in names)]
        if unknown and strict:
            raise InputError(f"no pass {', '.join(unknown)} in these frames (they have: "
                             f"{', '.join(v.name for v in names)})", folder)
        names = [next(v for v in names if v.name == p) for p in passes if p not in unknown]
        if not names:
            return None, [v.name for v in every]
    shape = images[0].shape
    for (f, p), im in zip(files, images):
        if im.shape != shape:
            raise InputError(f"is {im.shape[1]}x{im.shape[0]}, frame {files[0][0]} of shot {name!r} "
                             f"{shape[1]}x{shape[0]}: the frames of a shot must have one size", p)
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
    shot = Shot(Path(folder), [f for f, _ in files], views, pixels, name, (shape[1], shape[0]))
    return shot, [v.name for v in every]


def match_shots(a: list[Shot], b: list[Shot] | None) -> list[Shot | None]:
    """B's shot for each of A's: the one of the same name; when each side holds one shot, those two."""
    if not b:
        return [None] * len(a)
    if len(a) == 1 and len(b) == 1:
        return [b[0]]
    by_name = {s.name: s for s in b}
    return [by_name.get(s.name) for s in a]


def page(a, b=None, fps: float = 24.0, title: str | None = None) -> str:
    """The review page's HTML text. ``a``: a :class:`Shot` or a list of them (the page's shot menu);
    ``b``: the same for the B side of the wipe, matched by :func:`match_shots`."""
    a = [a] if isinstance(a, Shot) else list(a)
    b = [b] if isinstance(b, Shot) else (list(b) if b else None)
    if not a:
        raise InputError("nothing to review: no shot has the passes asked for")

    def side(s: Shot | None, ref: Shot, h: int, w: int):
        if s is None:
            return None
        by_frame = dict(zip(s.frames, s.pixels))
        index = {v.name: i for i, v in enumerate(s.views)}
        out = []
        for f in ref.frames:  # B frames matched to A by number; a missing one shows as empty
            row = by_frame.get(f)
            cells = []
            for v in ref.views:
                img = row[index[v.name]] if row is not None and v.name in index else None
                if img is not None and img.shape[:2] != (h, w):
                    raise InputError(f"shot {s.label!r} frame {f} is {img.shape[1]}x{img.shape[0]} after "
                                     f"reduction, the A side {w}x{h}: compare renders of the same size", s.folder)
                cells.append(_uri(png(rgbe(img))) if img is not None else None)
            out.append(cells)
        return out

    shots = []
    for sa, sb in zip(a, match_shots(a, b)):
        h, w = sa.pixels[0][0].shape[:2]
        shots.append({
            "name": sa.label, "width": w, "height": h, "size": list(sa.size),
            "frames": ["still" if f is None else f for f in sa.frames],
            "views": [{"name": v.name, "gain": v.gain} for v in sa.views],
            "a": side(sa, sa, h, w), "b": side(sb, sa, h, w),
            "a_name": str(sa.folder / sa.name), "b_name": str(sb.folder / sb.name) if sb else None,
        })
    data = {"title": title or a[0].folder.name, "fps": fps, "shots": shots, "compare": b is not None}
    text = TEMPLATE.read_text()
    blob = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    return text.replace("/*REVIEW_DATA*/null", blob).replace("{{title}}", _html(data["title"]))


def _html(s: str) -> str:
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;")


@dataclass(frozen=True)
class Cell:
    """Where the contact sheet puts one thumbnail: shot, frame and view indices, its top-left corner and size."""

    shot: int
    frame: int
    view: int
    x: int
    y: int
    w: int
    h: int


# contact-sheet layout, pixels
PAD, SHOT_BAR, FRAME_BAR, LABEL = 6, 26, 20, 16


def sheet_cells(shots: list[Shot], thumb_width: int = 200, columns: int = 6) -> tuple[tuple[int, int], list[Cell]]:
    """The contact sheet's (width, height) and its thumbnails' places: per shot a title bar, per frame a
    bar naming it and then its views in rows of at most ``columns``, each under a line for its name."""
    cells, y, width = [], 0, 0
    for si, s in enumerate(shots):
        h, w = s.pixels[0][0].shape[:2]
        tw = min(thumb_width, w)
        th = max(1, round(h * tw / w))
        cols = max(1, min(columns, len(s.views)))
        width = max(width, PAD + cols * (tw + PAD))
        y += SHOT_BAR
        for fi in range(len(s.frames)):
            y += FRAME_BAR
            for vi in range(len(s.views)):
                r, c = divmod(vi, cols)
                cells.append(Cell(si, fi, vi, PAD + c * (tw + PAD), y + r * (LABEL + th + PAD) + LABEL, tw, th))
            y += -(-len(s.views) // cols) * (LABEL + th + PAD)
        y += PAD
    return (max(width, 320), y), cells


def contact_sheet(shots, thumb_width: int = 200, columns: int = 6) -> np.ndarray:
    """(H, W, 3) uint8: the passes of every frame of every shot as labelled thumbnails
    (:func:`sheet_cells` places them), through :func:`display` at exposure 0."""
    from PIL import Image, ImageDraw, ImageFont

    shots = [shots] if isinstance(shots, Shot) else list(shots)
    font = ImageFont.load_default(size=13)
    bold = ImageFont.load_default(size=15)
    (W, H), cells = sheet_cells(shots, thumb_width, columns)
    sheet = Image.new("RGB", (W, H), (32, 32, 32))
    draw = ImageDraw.Draw(sheet)
    for si, s in enumerate(shots):
        mine = [c for c in cells if c.shot == si]
        y = min(c.y for c in mine) - LABEL - FRAME_BAR - SHOT_BAR
        n = len(s.frames)
        title = (f"shot {s.label}   {n} frame{'s' if n != 1 else ''}, {len(s.views)} passes, "
                 f"{s.size[0]}x{s.size[1]}")
        draw.rectangle((0, y, W, y + SHOT_BAR - 3), fill=(70, 58, 36))
        draw.text((PAD, y + 4), _fit(draw, bold, title, W - 2 * PAD), fill=(245, 225, 190), font=bold)
        for fi, f in enumerate(s.frames):
            top = min(c.y for c in mine if c.frame == fi) - LABEL - FRAME_BAR
            draw.text((PAD, top + 3), f"{s.label}  " + ("still" if f is None else f"frame {f:04d}"),
                      fill=(232, 163, 61), font=font)
        for c in mine:
            v = s.views[c.view]
            draw.text((c.x, c.y - LABEL + 1), _fit(draw, font, v.name, c.w), fill=(225, 225, 225), font=font)
            small = display(reduce(s.pixels[c.frame][c.view], c.w), 0.0, v.gain)
            cell = Image.fromarray(np.round(small * 255).astype(np.uint8), "RGB").resize((c.w, c.h))
            sheet.paste(cell, (c.x, c.y))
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
    p.add_argument("--columns", type=int, default=6, help="thumbnails per row of the contact sheet (default 6)")
    p.add_argument("--thumb-width", type=int, default=200, help="contact-sheet thumbnail width (default 200)")


def run(args) -> int:
    if args.max_width < 8:
        raise InputError(f"--max-width {args.max_width}: must be at least 8 pixels")
    if args.columns < 1 or args.thumb_width < 8:
        raise InputError(f"--columns {args.columns} --thumb-width {args.thumb_width}: need at least 1 column "
                         "and 8 pixels")
    passes = [p.strip() for p in args.passes.split(",") if p.strip()] if args.passes else None
    a = load_shots(args.dir, args.max_width, passes)
    b = load_shots(args.compare, args.max_width, passes) if args.compare else None
    if b is not None and not any(match_shots(a, b)):
        raise InputError(f"no shot of it has a name in {args.dir} ({', '.join(s.label for s in a)}): "
                         "compare renders of the same shots", args.compare)
    out = Path(args.output) if args.output else Path(args.dir) / "review.html"
    write_text(out, page(a, b, args.fps))
    print(out)
    if not args.no_sheet:
        sheet = Path(args.sheet) if args.sheet else out.with_name(out.stem + "_contact.png")
        data = png(contact_sheet(a, args.thumb_width, args.columns))
        with atomic_path(sheet) as tmp:
            tmp.write_bytes(data)
        print(sheet)
    return 0
