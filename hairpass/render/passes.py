"""The passes: the resolve's channel table, and its split into the EXR's layers (DESIGN's pass table).

Every hair layer is premultiplied: it accumulates, per pixel, sum_i w_i X_i over the hair fragments
sorted near to far, w_i = a_i prod_{j nearer} (1 - a_j); ``A`` = sum_i w_i. ``depth`` is the
exception: the camera distance of the nearest fragment that contributes, 0 where there is no hair.
``shading`` holds, premultiplied, the three per-hair values the shading used (hp_shift_offset, the
diffuse map's and the ks map's factors), so the comp's Relight can re-shade exactly.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError

# the layout of glsl/render_resolve.comp.glsl: name -> (first channel, count)
HAIR = {"": (0, 4), "colour": (4, 3), "depth": (7, 1), "tangent": (8, 3), "position": (11, 3),
        "normal": (14, 3), "v": (17, 1), "shading": (18, 3)}
LIGHT_BASE, PER_LIGHT = 21, 7
# the hair layers written only when [render] layers names them (the rest of HAIR always is)
DATA = ("tangent", "position", "normal", "v", "shading")
PER_LIGHT_LAYERS = {"diffuse": (0, 3), "specular": (3, 3), "shadow": (6, 1)}


def channels(n_lights: int) -> int:
    return LIGHT_BASE + PER_LIGHT * n_lights


def layer_names(scene, extra=("tangent", "position", "normal", "v", "shading")) -> list[str]:
    """Every layer a frame of ``scene`` gets, in the order it is written."""
    names = ["", "colour", "depth"]
    for l in scene.lights:
        names += [f"diffuse_{l.name}", f"specular_{l.name}", f"shadow_{l.name}"]
    names += [x for x in DATA if x in extra]
    if scene.skin is not None:
        names.append("skin")
        for l in scene.lights:
            names += [f"skin_{l.name}", f"skin_shadow_{l.name}"]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise InputError(f"light names make the layer name(s) {dup} twice; rename the lights", scene.path or None)
    return names


def split_layers(scene, hair: np.ndarray, skin: dict, extra) -> dict[str, np.ndarray]:
    """Layers (row 0 at the top) from the resolve's (H, W, C) (row 0 at the top already: the hair
    layers are views of it, not copies) and the skin's arrays (GL orientation: flipped here)."""
    flip = lambda a: np.ascontiguousarray(a[::-1])
    layers = {}
    for name, (c, n) in HAIR.items():
        if name in DATA and name not in extra:
            continue
        layers[name] = hair[..., c:c + n]
    for i, l in enumerate(scene.lights):
        for kind, (c, n) in PER_LIGHT_LAYERS.items():
            c0 = LIGHT_BASE + PER_LIGHT * i + c
            layers[f"{kind}_{l.name}"] = hair[..., c0:c0 + n]
    for name, a in skin.items():
        layers[name] = flip(a)
    order = layer_names(scene, extra)
    return {n: layers[n] for n in order if n in layers}
