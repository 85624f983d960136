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

A shot whose EXRs hold the Shake preset's passes (``colour``, and ``diffuse_<l>``, ``specular_<l>``,
``shadow_<l>`` per light) also gets the **pass mixer**: every layer of each frame as half-float planes
(float16: 11 significant bits, about three decimal digits), byte-shuffled and deflated (the page
inflates them with the browser's own ``DecompressionStream``), recombined live in WebGL2 with the
comp's Shake formula (:func:`comp.presets.shake` and its look parameters), shown 1:1 or zoomed, with a
probe of every pass. Where the formula takes a value from 1 the page gets the difference computed
here in float32 (``~T = 1 − A``, ``~vis_<l> = 1 − shadow_<l>/A``, ``~skinvis_<l> = 1 − skin_shadow_<l>``):
near 1 a float16 holds steps of 1/2048, so 1 − half(s) would be off by up to 2.4e-4 — on synthetic
passes up to two thirds of an 8-bit sRGB step on dark, shadowed pixels; with the derived planes about
a tenth (tests/test_review.py). The page's look is written as the comp graph of :func:`look_graph` —
the preset, its parameters set, and an ``exposure`` Brightness last — which ``hairpass comp`` turns
into the same picture.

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
| ``--mix-width`` | 1920 | the mixer's planes wider than this are reduced (as ``hairpass comp --proxy`` does) |
| ``--no-mix`` | off | no mixer (the page keeps only the pictures) |
"""

from __future__ import annotations

import argparse
import base64
import io
import json
import re
import zlib
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from comp import colour as comp_colour
from comp import fileformat, presets
from comp.image import unpremultiply
from comp.nodes.io import proxy_format, resample

from . import cryptomatte, exr
from .errors import InputError
from .exr import channel_names
from .files import atomic_path, write_text
from .image import linear_to_srgb

TEMPLATE = Path(__file__).with_name("review_template.html")
# the mixer's code, inlined into the page when it is written (one file, nothing fetched)
MIXER_JS = Path(__file__).with_name("review_mixer.js")
MIXER_GLSL = Path(__file__).with_name("review_mixer.frag.glsl")


@dataclass(frozen=True)
class View:
    """One picture of a frame: ``name`` as shown, ``layer`` and channel indices in it, ``gain`` for display,
    ``names`` the EXR names of those channels (``diffuse_key.R``, ``A``, ``depth.Z``)."""

    name: str
    layer: str
    channels: tuple[int, ...]
    gain: float = 1.0
    names: tuple[str, ...] = ()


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


def views_of(layers: dict) -> list[View]:
    """Every pass of a frame as pictures: colour layers as RGB, one-channel layers grey, beauty alpha apart.

    ``layers``: name -> (H, W, C) array, or name -> C (the channel count)."""
    order = sorted(layers, key=lambda n: (n != "", n))
    views = []
    for name in order:
        c = layers[name] if isinstance(layers[name], int) else layers[name].shape[-1]
        label, ch = name or "beauty", channel_names(name, c)
        if c >= 3:
            views.append(View(label, name, (0, 1, 2), names=tuple(ch[:3])))
            if c == 4 and name == "":
                views.append(View("alpha", name, (3,), names=(ch[3],)))
        else:
            views.append(View(label, name, (0,), names=(ch[0],)))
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
    """Linear float → display sRGB in [0, 1]: ``v · gain · 2^exposure``, clamped, then the sRGB curve
    (:func:`hairpass.image.linear_to_srgb`, the project's one)."""
    x = np.clip(img * np.float32(gain * 2.0 ** exposure), 0.0, 1.0)
    return linear_to_srgb(x)


def png(a: np.ndarray) -> bytes:
    """uint8 (H, W, 3) → PNG bytes (no gamma or colour chunks, so browsers leave the values alone)."""
    buf = io.BytesIO()
    Image.fromarray(a, "RGB").save(buf, format="PNG", compress_level=6)
    return buf.getvalue()


def _uri(data: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(data).decode()


@dataclass(frozen=True)
class MixFrame:
    """One frame's planes for the page's mixer and probe: channel names (``A``, ``diffuse_key.R``, the
    derived ``~T``, ``~vis_key``, ...) and, in the same order, each plane as base64 of deflated bytes:
    the float16 values' low bytes (row 0 at the top), then their high bytes."""

    planes: tuple[str, ...]
    data: tuple[str, ...]


@dataclass
class Mix:
    """What the page's mixer needs of a shot: the preset's lights and skin mode, the planes' size
    (width, height), the EXR frame pattern the exported graph reads, and per frame its planes.

    layers: the probe's groups, each ``{"name", "channels", "alpha"}`` (``alpha``: the channel the
    layer is premultiplied by, ``A`` or ``skin.A``, or None)."""

    lights: list[str]
    skin: str
    size: tuple[int, int]
    pattern: str
    frames: list[MixFrame]
    layers: list[dict] = field(default_factory=list)


@dataclass
class Shot:
    """The frames of one shot, ready for the page: labels, views, and per frame per view (H, W, 3) float.

    name: the shot's name (the file names less their frame numbers); size: (width, height) of its EXRs;
    mix: the mixer's planes (None when its EXRs lack the preset's passes, or with ``mix_width=0``);
    groups: the named groups of hair its first frame holds (:func:`groups_of`; empty for one ``[hair]``).
    """

    folder: Path
    frames: list
    views: list[View]
    pixels: list[list[np.ndarray]]
    name: str = ""
    size: tuple[int, int] = (0, 0)
    mix: Mix | None = None
    groups: list[str] = field(default_factory=list)

    @property
    def label(self) -> str:
        return self.name or self.folder.name


def load_shots(folder, max_width: int = 640, passes: list[str] | None = None, mix_width: int = 1920) -> list[Shot]:
    """Every shot of ``folder`` (by name); ``passes`` keeps those of its views that each shot has, and
    a shot with none of them is left out (a pass that no shot has is an error). ``mix_width``: the
    mixer's planes are reduced to at most this wide (0: no mixer)."""
    shots, have = [], []
    for name, files in shot_files(folder).items():
        shot, views = _load(folder, name, files, max_width, passes, strict=False, mix_width=mix_width)
        have += [v for v in views if v not in have]
        if shot is not None:
            shots.append(shot)
    unknown = [p for p in passes or [] if p not in have]
    if unknown:
        raise InputError(f"no pass {', '.join(unknown)} in these frames (they have: {', '.join(have)})", folder)
    return shots


def load_shot(folder, max_width: int = 640, passes: list[str] | None = None, name: str | None = None,
              mix_width: int = 1920) -> Shot:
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
    return _load(folder, name, groups[name], max_width, passes, mix_width=mix_width)[0]


def _text(meta: dict) -> dict:
    return {k: v.decode() if isinstance(v, bytes) else v for k, v in meta.items()}


def groups_of(meta: dict) -> list[str]:
    """The named groups of hair of a frame, from its EXR header: the renderer's ``hairGroups``, else the
    names of its Cryptomatte's manifest (less the skin)."""
    meta = _text(meta)
    if meta.get("hairGroups"):
        return str(meta["hairGroups"]).split()
    found = cryptomatte.find(meta)
    return sorted(n for n in found[1] if n != "skin") if found else []


def with_mattes(layers: dict, meta: dict) -> dict:
    """A frame's layers with its Cryptomatte's rank layers (ids: no picture) replaced by one matte per
    name of the manifest, ``matte_<name>`` (one channel). ``layers``: name -> (H, W, C) array, or name
    -> C (the channel count: the views of a header)."""
    found = cryptomatte.find(_text(meta))
    if found is None:
        return layers
    ranks = [k for k in sorted(layers) if re.fullmatch(re.escape(found[0]) + r"\d\d", k)]
    if not ranks:
        return layers
    out = {k: v for k, v in layers.items() if k not in ranks}
    for n in sorted(found[1]):
        out[f"matte_{n}"] = 1 if isinstance(layers[ranks[0]], int) else \
            cryptomatte.matte([layers[k] for k in ranks], [n])[..., None]
    return out


def _header(path) -> dict:
    import OpenEXR   # the header alone, for the views of a shot before its pixels are read

    return dict(OpenEXR.File(str(path), separate_channels=True, header_only=True).parts[0].header)


def _channel_counts(path) -> dict[str, int]:
    """Layer name -> channel count, from an EXR's header alone."""
    counts: dict[str, int] = {}
    for c in exr.layer_names(path):
        layer = c.rpartition(".")[0]
        counts[layer] = counts.get(layer, 0) + 1
    return counts


def _load(folder, name, files, max_width, passes, strict: bool = True,
          mix_width: int = 1920) -> tuple[Shot | None, list[str]]:
    """One shot's pictures, and the names of all the views it has. ``passes``: the views to keep, in
    that order; one the shot lacks is an error if ``strict``, else left out (no shot if none is left).
    The frames are read one at a time (a 1080p frame of every pass is about 400 MB of float32)."""
    counts = [with_mattes(_channel_counts(p), _header(p)) for _, p in files]
    names: list[View] = []
    for c in counts:  # the union of the frames' passes, in a stable order
        for v in views_of(c):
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
    mixing = mixable(files[0][1], counts) if mix_width else None
    keep = None if not passes else {v.layer for v in names}  # the probe's layers besides the mixer's
    shape, pixels, tops, mix_frames, groups = None, [], [0.0] * len(names), [], []
    for (f, p) in files:
        im = exr.read(p)
        if shape is None:
            shape = im.shape
            groups = groups_of(im.meta)
        elif im.shape != shape:
            raise InputError(f"is {im.shape[1]}x{im.shape[0]}, frame {files[0][0]} of shot {name!r} "
                             f"{shape[1]}x{shape[0]}: the frames of a shot must have one size", p)
        im = exr.Image(with_mattes(im.layers, im.meta), im.meta)
        row = []
        for i, v in enumerate(names):
            a = view_pixels(im.layers, v) if v.layer in im.layers else np.zeros(shape + (3,), np.float32)
            tops[i] = max(tops[i], float(a.max(initial=0)))
            row.append(reduce(a, max_width))
        pixels.append(row)
        if mixing:
            mix_frames.append(mix_frame(im.layers, *mixing, width=mix_width, keep=keep))
        del im
    # depth and other data passes far from [0, 1] get a gain that maps their largest value to 1
    views = [replace(v, gain=1.0 / top if v.name.startswith("depth") and top > 0 else 1.0)
             for v, top in zip(names, tops)]
    mix = None
    if mixing:
        w, h = _mix_size((shape[1], shape[0]), mix_width)
        mix = Mix(mixing[0], mixing[1], (w, h), str(_pattern(files)), mix_frames,
                  _probe_layers([n for fr in mix_frames for n in fr.planes]))
    shot = Shot(Path(folder), [f for f, _ in files], views, pixels, name, (shape[1], shape[0]), mix, groups)
    return shot, [v.name for v in every]


# --- the pass mixer --------------------------------------------------------------------------------
# The planes the page's shader reads, four to an RGBA half-float slice of a texture array
# (review_mixer.frag.glsl): three global slices, then three per light; None pads a slice. A plane a
# frame lacks (no skin) is zero in the page.
MIX_GLOBAL = (("colour.R", "colour.G", "colour.B", "A"), ("skin.R", "skin.G", "skin.B", "skin.A"),
              ("~T", "~skinvis", None, None))
MIX_LIGHT = (("diffuse_{l}.R", "diffuse_{l}.G", "diffuse_{l}.B", "~vis_{l}"),
             ("specular_{l}.R", "specular_{l}.G", "specular_{l}.B", "~skinvis_{l}"),
             ("skin_{l}.R", "skin_{l}.G", "skin_{l}.B", None))


def mix_layout(lights) -> list[list[str | None]]:
    """The mixer's slices for these lights, in the shader's order: four plane names (or None) each."""
    return [list(s) for s in MIX_GLOBAL] + [[n and n.format(l=l) for n in s] for l in lights for s in MIX_LIGHT]


def mixable(path, counts: list[dict[str, int]] | None = None) -> tuple[list[str], str] | None:
    """(lights, skin mode) as ``hairpass comp --preset shake`` finds them in the EXR ``path``
    (:func:`comp.presets.discover`), or None when a frame lacks a layer the preset reads.
    ``counts``: every frame's layer -> channel count (default: ``path``'s)."""
    lights, skin = presets.discover(path)
    need = mix_inputs(lights, skin)
    for c in counts or [_channel_counts(path)]:
        if not lights or any(n not in c for n in need) or c[""] != 4:
            return None
    return lights, skin


def mix_inputs(lights, skin: str) -> set[str]:
    """The layers the preset (and so the mixer) reads for these lights and skin mode."""
    need = {"", "colour"} | {f"{p}_{l}" for l in lights for p in ("diffuse", "specular", "shadow")}
    if skin == "lights":
        need |= {"skin"} | {f"skin_{l}" for l in lights} | {f"skin_shadow_{l}" for l in lights}
    elif skin == "mean":
        need |= {"skin"} | {f"skin_shadow_{l}" for l in lights}
    return need


def _mix_size(size: tuple[int, int], mix_width: int) -> tuple[int, int]:
    """The planes' (width, height): the comp's proxy size for the scale mix_width / width."""
    return size if size[0] <= mix_width else proxy_format(size, mix_width / size[0])


def _pattern(files) -> Path:
    """The absolute EXR frame pattern of a shot's files (``demo.0001.exr`` -> ``/shots/demo.####.exr``);
    a still's own name."""
    f, p = files[0]
    p = Path(p).resolve()
    if f is None:
        return p
    m = _STEM.match(p.stem)
    return p.with_name(p.stem[:m.start("frame")] + "#" * len(m["frame"]) + p.suffix)


def frames_spec(frames) -> str:
    """``--frames`` for a list of frame numbers: ``1-4``, ``1,3,5``, ``1-3,7`` ('' for a still)."""
    frames = sorted(f for f in frames if f is not None)
    parts, i = [], 0
    while i < len(frames):
        j = i
        while j + 1 < len(frames) and frames[j + 1] == frames[j] + 1:
            j += 1
        parts.append(str(frames[i]) if i == j else f"{frames[i]}-{frames[j]}")
        i = j + 1
    return ",".join(parts)


def mix_planes(layers: dict[str, np.ndarray], lights, skin: str) -> dict[str, np.ndarray]:
    """The derived planes, (h, w) float32, as the comp computes them: ``~T`` = 1 − A (Over),
    ``~vis_<l>`` = 1 − shadow_l/A (Unpremultiply's reciprocal; unchanged where A = 0),
    ``~skinvis_<l>`` = 1 − skin_shadow_l, and with skin mode ``mean`` ``~skinvis`` = 1 − the mean
    shadow (``skin_shadow_mean``). ``layers``: planar (C, h, w) float32."""
    one = np.float32(1.0)
    A = layers[""][3]
    out = {"~T": one - A}
    for l in lights:
        sh = layers[f"shadow_{l}"][0]
        out[f"~vis_{l}"] = one - unpremultiply(np.stack([sh, sh, sh, A]))[0]
        if skin == "lights":
            out[f"~skinvis_{l}"] = one - layers[f"skin_shadow_{l}"][0]
    if skin == "mean":
        acc = layers[f"skin_shadow_{lights[0]}"][0]
        for l in lights[1:]:
            acc = layers[f"skin_shadow_{l}"][0] + acc  # the preset's chain of Adds, in its order
        out["~skinvis"] = one - acc * np.float32(1.0 / len(lights))
    return out


def half_plane(a: np.ndarray) -> str:
    """(h, w) float → base64 of the deflated float16 plane, low bytes then high bytes (shuffled
    bytes deflate 15-20 % smaller than interleaved ones on rendered passes)."""
    u = np.ascontiguousarray(a, np.float32).astype(np.float16).view(np.uint16)
    b = np.concatenate([(u & 0xFF).astype(np.uint8).ravel(), (u >> 8).astype(np.uint8).ravel()])
    return base64.b64encode(zlib.compress(b.tobytes(), 6)).decode()


def unhalf_plane(text: str, size: tuple[int, int]) -> np.ndarray:
    """The inverse of :func:`half_plane` (what the page's JavaScript does): (h, w) float32."""
    b = np.frombuffer(zlib.decompress(base64.b64decode(text)), np.uint8)
    n = size[0] * size[1]
    u = b[:n].astype(np.uint16) | (b[n:].astype(np.uint16) << 8)
    return u.view(np.float16).astype(np.float32).reshape(size[1], size[0])


def mix_frame(layers: dict[str, np.ndarray], lights, skin: str, width: int = 1920,
              keep: set[str] | None = None) -> MixFrame:
    """One frame's planes for the page: every layer's channels (``keep``: only these layers besides
    the mixer's), reduced as ``hairpass comp --proxy`` reduces them when wider than ``width``, and the
    derived planes of :func:`mix_planes`. ``layers``: name -> (h, w, C) float32."""
    need = mix_inputs(lights, skin)
    h, w = next(iter(layers.values())).shape[:2]
    size = _mix_size((w, h), width)
    planar = {}
    for name, a in layers.items():
        if keep is not None and name not in keep and name not in need:
            continue
        a = np.ascontiguousarray(np.moveaxis(a if a.ndim == 3 else a[..., None], -1, 0), np.float32)
        planar[name] = resample(a, size)
    planes = {}
    for name, a in planar.items():
        for i, c in enumerate(channel_names(name, a.shape[0])):
            planes[c] = a[i]
    planes.update(mix_planes(planar, lights, skin))
    names = tuple(planes)
    with ThreadPoolExecutor() as pool:  # zlib lets go of Python's lock
        data = tuple(pool.map(half_plane, (planes[n] for n in names)))
    return MixFrame(names, data)


def _probe_layers(channels) -> list[dict]:
    """The probe's groups of the planes ``channels`` (derived ``~`` planes left out), in the views' order,
    each with the channel it is premultiplied by: the skin's by ``skin.A``; depth, the skin's shadows
    and ID mattes by nothing; every other hair layer by ``A``."""
    groups: dict[str, list[str]] = {}
    for c in dict.fromkeys(channels):
        if not c.startswith("~"):
            groups.setdefault(c.rpartition(".")[0], []).append(c)
    out = []
    for layer in sorted(groups, key=lambda n: (n != "", n)):
        if layer == "depth" or layer.startswith(("skin_shadow", "crypto")):
            alpha = None
        elif layer == "skin" or layer.startswith("skin_"):
            alpha = "skin.A"
        else:
            alpha = "A"
        out.append({"name": layer or "beauty", "channels": groups[layer], "alpha": alpha})
    return out


def look_graph(mix: Mix) -> dict:
    """The graph the page's look is written as (the page sets its parameters): the Shake preset over
    the shot's EXRs, then ``exposure``, a Brightness of 2^stops, as the output."""
    g = presets.shake(mix.pattern, mix.lights, mix.skin)
    g.add("Brightness", "exposure", {"in": g.output}, value=1.0)
    return fileformat.to_dict(g)


def aces_shader() -> dict | None:
    """The comp's ACES view (``DisplayTransform display=ACES``, ``hairpass comp --display ACES``) as
    GLSL ES 3.00 from OpenColorIO's GPU path of the same processor, with its lookup tables
    (float32, base64); None without OpenColorIO. The code is made here, by OpenColorIO, from its
    built-in config: nothing the page reads from a file."""
    try:
        import PyOpenColorIO as ocio   # OpenColorIO: only for the ACES view
    except ImportError:
        return None
    config = ocio.Config.CreateFromFile("ocio://default")
    # the processor of comp.colour.display(rgb, "ACES"): Rec.709 linear in, the ACES view for sRGB out
    proc = config.getProcessor(comp_colour._OCIO_NAMES["Rec.709"], "sRGB - Display", comp_colour.ACES_VIEW,
                               ocio.TRANSFORM_DIR_FORWARD)
    desc = ocio.GpuShaderDesc.CreateShaderDesc(language=ocio.GPU_LANGUAGE_GLSL_ES_3_0,
                                               functionName="ocio_display", resourcePrefix="ocio_")
    proc.getDefaultGPUProcessor().extractGpuShaderInfo(desc)
    if list(desc.get3DTextures()) or list(desc.getUniforms()):
        return None  # a config this page does not know how to feed
    textures = []
    for t in desc.getTextures():
        rgb = t.channel == ocio.GpuShaderDesc.TEXTURE_RGB_CHANNEL
        values = np.asarray(t.getValues(), np.float32)
        textures.append({"sampler": t.samplerName, "width": t.width, "height": t.height,
                         "channels": 3 if rgb else 1, "data": base64.b64encode(values.tobytes()).decode()})
    return {"view": comp_colour.ACES_VIEW, "glsl": desc.getShaderText(), "textures": textures}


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

    def mix_side(s: Shot | None, ref: Shot):
        if s is None or s.mix is None:
            return None
        if s.mix.size != ref.mix.size:
            raise InputError(f"shot {s.label!r}'s mixer planes are {s.mix.size[0]}x{s.mix.size[1]}, the A side "
                             f"{ref.mix.size[0]}x{ref.mix.size[1]}: compare renders of the same size", s.folder)
        by_frame = dict(zip(s.frames, s.mix.frames))
        return [{"planes": list(by_frame[f].planes), "data": list(by_frame[f].data)} if f in by_frame else None
                for f in ref.frames]

    shots, mixing = [], False
    for sa, sb in zip(a, match_shots(a, b)):
        h, w = sa.pixels[0][0].shape[:2]
        mix = None
        if sa.mix is not None:
            mixing = True
            m = sa.mix
            mix = {"lights": m.lights, "skin": m.skin, "width": m.size[0], "height": m.size[1],
                   "layout": mix_layout(m.lights), "layers": m.layers, "pattern": m.pattern,
                   "frames_spec": frames_spec(sa.frames), "graph": look_graph(m),
                   "a": mix_side(sa, sa), "b": mix_side(sb, sa)}
        shots.append({
            "name": sa.label, "width": w, "height": h, "size": list(sa.size),
            "frames": ["still" if f is None else f for f in sa.frames],
            "views": [{"name": v.name, "gain": v.gain,
                       "channels": list(v.names)} for v in sa.views],
            "a": side(sa, sa, h, w), "b": side(sb, sa, h, w),
            "a_name": str(sa.folder / sa.name), "b_name": str(sb.folder / sb.name) if sb else None,
            "mix": mix, "groups": list(sa.groups),
        })
    data = {"title": title or a[0].folder.name, "fps": fps, "shots": shots, "compare": b is not None,
            "aces": aces_shader() if mixing else None}
    text = TEMPLATE.read_text()
    text = text.replace("/*REVIEW_MIXER_JS*/", MIXER_JS.read_text())
    text = text.replace("/*REVIEW_MIXER_GLSL*/", MIXER_GLSL.read_text())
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
                 f"{s.size[0]}x{s.size[1]}" + (f", groups {', '.join(s.groups)}" if s.groups else ""))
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
    p.add_argument("--mix-width", type=int, default=1920,
                   help="reduce the mixer's planes to this width, as comp --proxy does (default 1920)")
    p.add_argument("--no-mix", action="store_true", help="no pass mixer: only the pictures (a smaller page)")


def run(args) -> int:
    if args.max_width < 8:
        raise InputError(f"--max-width {args.max_width}: must be at least 8 pixels")
    if args.columns < 1 or args.thumb_width < 8:
        raise InputError(f"--columns {args.columns} --thumb-width {args.thumb_width}: need at least 1 column "
                         "and 8 pixels")
    if args.mix_width < 8:
        raise InputError(f"--mix-width {args.mix_width}: must be at least 8 pixels (--no-mix: no mixer)")
    passes = [p.strip() for p in args.passes.split(",") if p.strip()] if args.passes else None
    mix_width = 0 if args.no_mix else args.mix_width
    a = load_shots(args.dir, args.max_width, passes, mix_width)
    b = load_shots(args.compare, args.max_width, passes, mix_width) if args.compare else None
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
