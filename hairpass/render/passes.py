"""The passes: the resolve's channel table, and its split into the EXR's layers (DESIGN's pass table).

Every hair layer is premultiplied: it accumulates, per pixel, sum_i w_i X_i over the hair fragments
sorted near to far, w_i = a_i prod_{j nearer} (1 - a_j); ``A`` = sum_i w_i. ``depth`` is the
exception: the camera distance of the nearest fragment that contributes, 0 where there is no hair.
``shading`` holds, premultiplied, the three per-hair values the shading used (hp_shift_offset, the
diffuse map's and the ks map's factors), so the comp's Relight can re-shade exactly.

Beyond that table (:class:`Layout`, on request: ``[render] layers``, ``[hair] lit_layers``), after the
per-light channels: the shadowed lighting per light (``lit``: Σ w·diffuse·colour·V and Σ w·specular·V,
so that the beauty is their sum), each group's coverage Σ w (``cryptomatte``: ranked on the host into
Cryptomatte's layers, :mod:`hairpass.cryptomatte`), the screen motion Σ w·Δ (``motion``, divided by A
here) and each asking group's own lit channels.
"""

from __future__ import annotations

import numpy as np

from dataclasses import dataclass

from .. import cryptomatte
from ..errors import InputError

# the layout of glsl/render_resolve.comp.glsl: name -> (first channel, count)
HAIR = {"": (0, 4), "colour": (4, 3), "depth": (7, 1), "tangent": (8, 3), "position": (11, 3),
        "normal": (14, 3), "v": (17, 1), "shading": (18, 3)}
LIGHT_BASE, PER_LIGHT = 21, 7
# the hair layers written only when [render] layers names them (the rest of HAIR always is)
DATA = ("tangent", "position", "normal", "v", "shading")
PER_LIGHT_LAYERS = {"diffuse": (0, 3), "specular": (3, 3), "shadow": (6, 1)}
LIT = 6   # per light: lit_diffuse rgb, lit_specular rgb
MOTION = "motion"
SKIN_MOTION = "skin.motion"   # the skin pass's motion among its arrays: merged into MOTION, not a layer


def channels(n_lights: int) -> int:
    return LIGHT_BASE + PER_LIGHT * n_lights


@dataclass(frozen=True)
class Layout:
    """Where the resolve writes the optional channels of one frame (after the per-light ones), as the
    defines of ``render_resolve.comp.glsl``: ``lit`` (6 per light), ``crypto`` (one coverage per
    group), ``motion`` (2), ``group_lit`` (6 per light per group in ``lit_groups``); -1: absent.

    groups: the groups' names in the scene's order; lit_groups: the indices of the groups that ask for
    their own lit layers; channels: the resolve's floats per pixel."""

    n_lights: int
    groups: tuple[str, ...] = ("hair",)
    lit: int = -1
    crypto: int = -1
    motion: int = -1
    group_lit: int = -1
    lit_groups: tuple[int, ...] = ()
    channels: int = LIGHT_BASE

    @classmethod
    def of(cls, scene, extra) -> "Layout":
        L = len(scene.lights)
        groups = tuple(g.name for g in scene.hair_groups)
        at = channels(L)
        kw = {}
        if "lit" in extra:
            kw["lit"], at = at, at + LIT * L
        if "cryptomatte" in extra:
            kw["crypto"], at = at, at + len(groups)
        if MOTION in extra:
            kw["motion"], at = at, at + 2
        lit_groups = tuple(i for i, g in enumerate(scene.hair_groups) if g.lit_layers)
        if lit_groups and L:
            kw["group_lit"], at = at, at + LIT * L * len(lit_groups)
        return cls(L, groups, lit_groups=lit_groups, channels=at, **kw)

    def defines(self) -> dict:
        """The resolve's defines for the channels present (none for a frame without any)."""
        d = {}
        for name, at in (("LIT", self.lit), ("CRYPTO", self.crypto), ("MOTION", self.motion),
                         ("GROUP_LIT", self.group_lit)):
            if at >= 0:
                d[f"HP_C_{name}"] = at
        if d:
            d["HP_CHANNELS"] = self.channels
        if self.group_lit >= 0:
            slots = [self.lit_groups.index(g) if g in self.lit_groups else -1 for g in range(len(self.groups))]
            d["HP_LIT_SLOTS"] = f"int[]({', '.join(map(str, slots))})"
        return d


def layer_names(scene, extra=("tangent", "position", "normal", "v", "shading")) -> list[str]:
    """Every layer a frame of ``scene`` gets, in the order it is written."""
    names = ["", "colour", "depth"]
    for l in scene.lights:
        names += [f"diffuse_{l.name}", f"specular_{l.name}", f"shadow_{l.name}"]
    if "lit" in extra:
        for l in scene.lights:
            names += [f"lit_diffuse_{l.name}", f"lit_specular_{l.name}"]
    names += [x for x in DATA if x in extra]
    if MOTION in extra:
        names.append(MOTION)
    for g in scene.hair_groups:
        if g.lit_layers:
            for l in scene.lights:
                names += [f"lit_diffuse_{l.name}_{g.name}", f"lit_specular_{l.name}_{g.name}"]
    if "cryptomatte" in extra:
        names += cryptomatte.layer_names(cryptomatte.HAIR, _crypto_ranks(scene))
    if scene.skin is not None:
        names.append("skin")
        for l in scene.lights:
            names += [f"skin_{l.name}", f"skin_shadow_{l.name}"]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise InputError(f"light and group names make the layer name(s) {dup} twice; rename the lights or "
                         f"the groups", scene.path or None)
    return names


def _crypto_ranks(scene) -> int:
    """Cryptomatte ranks written: every id a pixel can hold (the groups, and the skin), at most
    ``[render] cryptomatte_ranks``."""
    ids = len(scene.hair_groups) + (scene.skin is not None)
    return min(scene.render.cryptomatte_ranks, ids)


def crypto_names(scene) -> list[str]:
    """The names the Cryptomatte layers give ids to, in id order: the groups, then ``skin``."""
    return [g.name for g in scene.hair_groups] + (["skin"] if scene.skin is not None else [])


def _motion(hair: np.ndarray, at: int, skin_motion: np.ndarray | None, skin: np.ndarray | None) -> np.ndarray:
    """The motion layer, a vector per pixel (not premultiplied): the mean of what the pixel shows,
    weighted as the comp sees it — the hair's Σ w·Δ (its weights sum to A) and the skin's Δ with the
    skin's coverage under the hair, (1 − A)·skin.A — divided by their total weight; 0 where nothing is."""
    A = hair[..., 3:4]
    m = hair[..., at:at + 2]
    total = A
    if skin_motion is not None and skin is not None:
        w = np.clip(1.0 - A, 0.0, None) * skin[..., 3:4]
        m = m + w * skin_motion
        total = A + w
    return np.divide(m, total, out=np.zeros(m.shape, np.float32), where=total > 0).astype(np.float32)


def split_layers(scene, hair: np.ndarray, skin: dict, extra, layout: Layout | None = None) -> dict[str, np.ndarray]:
    """Layers (row 0 at the top) from the resolve's (H, W, C) (row 0 at the top already: the hair
    layers are views of it, not copies) and the skin's arrays (GL orientation: flipped here)."""
    flip = lambda a: np.ascontiguousarray(a[::-1])
    layout = layout or Layout(len(scene.lights))
    layers = {}
    for name, (c, n) in HAIR.items():
        if name in DATA and name not in extra:
            continue
        layers[name] = hair[..., c:c + n]
    for i, l in enumerate(scene.lights):
        for kind, (c, n) in PER_LIGHT_LAYERS.items():
            c0 = LIGHT_BASE + PER_LIGHT * i + c
            layers[f"{kind}_{l.name}"] = hair[..., c0:c0 + n]
        if layout.lit >= 0:
            c0 = layout.lit + LIT * i
            layers[f"lit_diffuse_{l.name}"] = hair[..., c0:c0 + 3]
            layers[f"lit_specular_{l.name}"] = hair[..., c0 + 3:c0 + 6]
        for k, g in enumerate(layout.lit_groups):
            c0 = layout.group_lit + LIT * (k * len(scene.lights) + i)
            name = layout.groups[g]
            layers[f"lit_diffuse_{l.name}_{name}"] = hair[..., c0:c0 + 3]
            layers[f"lit_specular_{l.name}_{name}"] = hair[..., c0 + 3:c0 + 6]
    for name, a in skin.items():
        layers[name] = flip(a)
    if layout.motion >= 0:
        layers[MOTION] = _motion(hair, layout.motion, layers.pop(SKIN_MOTION, None), layers.get("skin"))
    if layout.crypto >= 0:
        cover = [hair[..., layout.crypto + g] for g in range(len(layout.groups))]
        if "skin" in layers:   # what the comp sees of the skin: its coverage under the hair's (A may pass
            cover.append(np.clip(1.0 - hair[..., 3], 0.0, None) * layers["skin"][..., 3])   # 1 a little)
        layers.update(cryptomatte.rank_layers(cryptomatte.HAIR, crypto_names(scene), np.stack(cover, -1),
                                              _crypto_ranks(scene)))
    order = layer_names(scene, extra)
    return {n: layers[n] for n in order if n in layers}
