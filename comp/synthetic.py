"""Synthetic pass files that obey the renderer's formulas, for tests, the benchmark and the docs.

Per pixel, ``fragments`` hair fragments front to back with opacities a_i blend with the renderer's
weights w_i = a_i Π_{j<i} (1 − a_j); A = Σ w_i; every pass is Σ w_i X_i; the beauty is
RGB = Σ_i w_i Σ_l (diffuse_il · colour_i + specular_il) · V_il and shadow_l = Σ w_i (1 − V_il)
(DESIGN's pass table, glsl/render_resolve.comp.glsl). The skin: ``skin_<l>`` premultiplied by its
coverage, ``skin_shadow_<l>`` in [0, 1], ``skin`` = Σ_l skin_<l> (lit, unshadowed).
"""

from __future__ import annotations

import numpy as np


def passes(h: int = 32, w: int = 48, lights=("key", "fill"), fragments: int = 1, seed: int = 0,
           hair_fraction: float = 0.5) -> dict[str, np.ndarray]:
    """Layers name -> (h, w, C) float32 of one frame; hair inside an ellipse, skin in a larger one."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:h, 0:w].astype(np.float32)
    r2 = ((x - w / 2) / (0.5 * w)) ** 2 + ((y - h / 2) / (0.5 * h)) ** 2
    hair_in = r2 < hair_fraction * 1.6
    skin_a = np.clip((1.0 - r2) * 4.0, 0.0, 1.0)[..., None].astype(np.float32)
    L: dict[str, np.ndarray] = {}
    A = np.zeros((h, w, 1), np.float32)
    trans = np.ones((h, w, 1), np.float32)
    beauty = np.zeros((h, w, 3), np.float32)
    colour = np.zeros((h, w, 3), np.float32)
    sums = {l: [np.zeros((h, w, 3), np.float32), np.zeros((h, w, 3), np.float32), np.zeros((h, w, 1), np.float32)]
            for l in lights}
    for _ in range(fragments):
        a = np.where(hair_in[..., None], rng.uniform(0.3, 1.0, (h, w, 1)), 0.0).astype(np.float32)
        wi = a * trans
        trans = trans * (1.0 - a)
        c = rng.uniform(0.1, 0.8, (h, w, 3)).astype(np.float32)
        A += wi
        colour += wi * c
        for l in lights:
            d = rng.uniform(0.0, 1.0, (h, w, 3)).astype(np.float32)
            s = rng.uniform(0.0, 0.5, (h, w, 3)).astype(np.float32)
            V = rng.uniform(0.0, 1.0, (h, w, 1)).astype(np.float32)
            beauty += wi * (d * c + s) * V
            sums[l][0] += wi * d
            sums[l][1] += wi * s
            sums[l][2] += wi * (1.0 - V)
    L[""] = np.concatenate([beauty, A], axis=-1)
    L["colour"] = colour
    skin_rgb = np.zeros((h, w, 3), np.float32)
    for i, l in enumerate(lights):
        L[f"diffuse_{l}"], L[f"specular_{l}"], L[f"shadow_{l}"] = sums[l]
        lit = (skin_a * np.array([0.55, 0.42, 0.36], np.float32) * (0.8 - 0.3 * i)
               * (0.5 + 0.5 * np.cos(x / w * 3.0 + i))[..., None]).astype(np.float32)
        L[f"skin_{l}"] = lit
        L[f"skin_shadow_{l}"] = np.where(skin_a > 0, rng.uniform(0, 1, (h, w, 1)), 0).astype(np.float32)
        skin_rgb += lit
    L["skin"] = np.concatenate([skin_rgb, skin_a], axis=-1)
    L["depth"] = np.where(hair_in, 3.0 + 0.1 * r2, 0.0)[..., None].astype(np.float32)
    return L


def expected(L: dict[str, np.ndarray], lights=("key", "fill"), skin: str = "lights") -> np.ndarray:
    """What the Shake preset must give: the renderer's beauty over the shadowed skin, (h, w, 4)."""
    if skin == "lights":
        s = sum(L[f"skin_{l}"] * (1.0 - L[f"skin_shadow_{l}"]) for l in lights)
    else:
        s = L["skin"][..., :3] * (1.0 - sum(L[f"skin_shadow_{l}"] for l in lights) / len(lights))
    skin_rgba = np.concatenate([s, L["skin"][..., 3:]], axis=-1)
    b = L[""]
    return (b + skin_rgba * (1.0 - b[..., 3:4])).astype(np.float32)
