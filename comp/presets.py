"""Presets: ready-made graphs. ``shake`` is the thesis' Shake tree (§6.5, Fig. 6.2), over hairpass passes;
``exact`` rebuilds the beauty from the shadowed lit layers (``[render] layers`` with ``lit``), exactly.

Per light l, on the premultiplied passes, with the colour and the shadow divided by the beauty's A
(where A > 0) — premultiplied diffuse × unpremultiplied colour is premultiplied, so the light needs no
division and the hair no premultiplication at the end:

    lit_l = (diffuse_l·Gd_l × colour/A + specular_l·Gs_l) × (1 + (v_l − 1)·shadow_l/A)
            Grade, Multiply, Grade, Add, Brightness(value v_l, mask shadow_l/A)

    hair  = Σ_l lit_l
    skin  = k · Σ_l skin_l × (1 + (u_l − 1)·skin_shadow_l)            (skin_<light> layers, premultiplied by skin.A)
          | k · skin.RGB × (1 + (u − 1)·mean_l skin_shadow_l)         (when the file has only the lit skin)
    out   = hair Over skin

The look's parameters, each an ordinary node parameter (``--set NODE.PARAM=VALUE``); the review page's
mixer writes them (hairpass/review.py):

| node.param | type | default | meaning |
|---|---|---|---|
| ``diffuse_gain_<l>.gain`` | rgb | [1, 1, 1] | Gd_l: the light's diffuse, gain × colour (a Grade, not premultiplied) |
| ``specular_gain_<l>.gain`` | rgb | [1, 1, 1] | Gs_l: the light's specular, gain × colour |
| ``bright_<l>.value`` | float ≥ 0 | 0 | v_l = 1 − shadow density on the hair (0: the full shadow, 1: none) |
| ``skin_bright_<l>.value`` | float ≥ 0 | 0 | u_l = 1 − density of the hair's shadow on the skin (``skin_bright`` without skin_<l>) |
| ``skin_gain.value`` | float ≥ 0 | 1 | k: the skin's gain |

With every value at its default this is the renderer's own beauty over the shadowed skin, bit for bit
what the preset gave before these parameters (a gain of 1 and an offset of 0 change no float): exactly
where one hair fragment covers a pixel, and within the tolerance measured in tests/test_comp_presets.py
where several blend (the renderer shades each fragment with its own visibility; the comp has only
their weighted means).

``exact`` sums what the renderer summed, per light, per fragment (its lit layers already hold each
fragment's diffuse × colour × visibility and specular × visibility), so where hairs overlap it is the
beauty to float precision:

    hair  = Σ_l (lit_diffuse_l · Gd_l + lit_specular_l · Gs_l)      Grade, Grade, Add; A from the beauty
    out   = hair Over skin                                          the skin as in ``shake``

with the same ``diffuse_gain_<l>``, ``specular_gain_<l>``, ``skin_bright_<l>`` and ``skin_gain`` nodes;
the shadow is in the lit layers, so it has no density knob (use ``shake`` to re-balance shadows).
"""

from __future__ import annotations

import glob
import re
from pathlib import Path

from hairpass.exr import layer_names
from hairpass.files import has_pattern

from .graph import Graph, GraphError
from .nodes.shuffle import layer


def first_file(pattern) -> Path | None:
    """An existing file matching a frame pattern (the lowest frame), or the plain file if it exists."""
    s = str(pattern)
    if not has_pattern(s):
        return Path(s) if Path(s).is_file() else None
    g = re.sub(r"%0?\d*d", "*", re.sub(r"#+", "*", glob.escape(s).replace("[#]", "#")))
    hits = sorted(glob.glob(g))
    return Path(hits[0]) if hits else None


def discover(path) -> tuple[list[str], str]:
    """(lights, skin mode) from an EXR's layer names: lights from ``diffuse_<light>``; skin mode
    ``lights`` (skin_<light> for every light), ``mean`` (only ``skin``) or ``none``."""
    layers = {c.rpartition(".")[0] for c in layer_names(path)}
    lights = sorted(l[len("diffuse_"):] for l in layers if l.startswith("diffuse_"))
    if all(f"skin_{l}" in layers for l in lights) and lights:
        skin = "lights"
    elif "skin" in layers:
        skin = "mean"
    else:
        skin = "none"
    return lights, skin


def _sum(g: Graph, names: list[str], prefix: str, last: str | None = None) -> str:
    """Add the RGB of ``names`` (alpha from the first), as a chain of Add nodes; the last one named
    ``last`` if given (for one name: a Brightness of 1 by that name)."""
    acc = names[0]
    for i, n in enumerate(names[1:], 2):
        name = last if last and i == len(names) else f"{prefix}_sum{i}"
        acc = g.add("Add", name, {"fg": n, "bg": acc}, channels="rgb").name
    if last and acc != last:
        acc = g.add("Brightness", last, {"in": acc}, value=1.0).name
    return acc


def _inputs(input_pattern, lights, skin, lit: bool = False) -> tuple[list[str], str]:
    """(lights, skin mode) of a preset: read from the first input file's layer names where not given,
    and checked; ``lit``: the file must hold the lit layers of each light (the exact preset)."""
    if lights is None or skin is None:
        f = first_file(input_pattern)
        if f is None:
            raise GraphError(f"no file matches '{input_pattern}' to find the lights in; "
                             f"render it first or give the lights (--lights key,fill)")
        found, found_skin = discover(f)
        lights = found if lights is None else lights
        skin = found_skin if skin is None else skin
        if lit:
            have = {c.rpartition(".")[0] for c in layer_names(f)}
            missing = [f"lit_{p}_{l}" for l in lights for p in ("diffuse", "specular") if f"lit_{p}_{l}" not in have]
            if missing:
                raise GraphError(f"{f} has no {', '.join(missing)}: render it with \"lit\" in [render] layers "
                                 f"for the exact preset (or use --preset shake)")
    if not lights:
        raise GraphError(f"'{input_pattern}' has no diffuse_<light> layers: is it a hairpass render?")
    if skin not in ("lights", "mean", "none"):
        raise GraphError(f"skin mode '{skin}' must be lights, mean or none")
    return lights, skin


def shake(input_pattern, lights: list[str] | None = None, skin: str | None = None) -> Graph:
    """The Shake tree over the passes in ``input_pattern`` (``out.####.exr``).

    ``lights`` and ``skin`` ("lights", "mean", "none") are read from the first input file's layer
    names when not given. Node names: ``read``, ``colour`` and ``colour_un`` (its Unpremultiply), per
    light ``diffuse_<l>``, ``specular_<l>``, ``shadow_<l>`` (shuffles), ``diffuse_gain_<l>`` and
    ``specular_gain_<l>`` (Grades: the light's colour and gain on each lobe, identity by default),
    ``shadow_<l>_un``, ``diffuse_colour_<l>`` (Multiply), ``light_<l>`` (Add), ``bright_<l>`` (the
    Brightness masked by the shadow), ``hair`` (the lights' sum), ``skin_bright_<l>`` (or
    ``skin_bright``) for the skin, ``skin_gain`` (a Brightness, 1 by default), and ``over`` (the output).
    """
    lights, skin = _inputs(input_pattern, lights, skin)
    g = Graph()
    g.add("Read", "read", file=str(input_pattern))
    g.add("Shuffle", "colour", {"in": "read"}, **layer("read", "colour"))
    g.add("Unpremultiply", "colour_un", {"in": "colour"})
    lit = []
    for l in lights:
        for p, src in (("diffuse", f"diffuse_{l}"), ("specular", f"specular_{l}"), ("shadow", f"shadow_{l}.Y")):
            g.add("Shuffle", f"{p}_{l}", {"in": "read"}, **layer("read", src))
        # the light's colour and gain on each lobe: a Grade of the premultiplied pass (a gain commutes
        # with premultiplication); gain 1 and offset 0 leave every float as it was
        for p in ("diffuse", "specular"):
            g.add("Grade", f"{p}_gain_{l}", {"in": f"{p}_{l}"}, premultiplied=False)
        g.add("Unpremultiply", f"shadow_{l}_un", {"in": f"shadow_{l}"})
        g.add("Multiply", f"diffuse_colour_{l}", {"fg": "colour_un", "bg": f"diffuse_gain_{l}"}, channels="rgb")
        g.add("Add", f"light_{l}", {"fg": f"specular_gain_{l}", "bg": f"diffuse_colour_{l}"}, channels="rgb")
        # the thesis: "the shadow pass is used as a mask for the brightness" (value 0 = full shadow)
        g.add("Brightness", f"bright_{l}", {"in": f"light_{l}", "mask": f"shadow_{l}_un"},
              value=0.0, mask_channel="R")
        lit.append(f"bright_{l}")
    _sum(g, lit, "hair", last="hair")
    return _over_skin(g, lights, skin)


def _over_skin(g: Graph, lights: list[str], skin: str) -> Graph:
    """The graph's ``hair`` over the shadowed skin (``skin`` mode as :func:`discover` says), as
    ``over``; or ``hair`` itself without skin."""
    if skin == "none":
        g.output = "hair"
        return g
    if skin == "lights":
        parts = []
        for l in lights:
            g.add("Shuffle", f"skin_{l}", {"in": "read"}, **layer("read", f"skin_{l}", alpha="skin.A"))
            # the skin's shadow is not premultiplied: the mask is the read's channel itself
            g.add("Brightness", f"skin_bright_{l}", {"in": f"skin_{l}", "mask": "read"},
                  value=0.0, mask_channel=f"skin_shadow_{l}.Y")
            parts.append(f"skin_bright_{l}")
        skin_out = _sum(g, parts, "skin")
    else:
        g.add("Shuffle", "skin_lit", {"in": "read"}, red="skin.R", green="skin.G", blue="skin.B", alpha="skin.A")
        shadows = []
        for l in lights:
            g.add("Shuffle", f"skin_shadow_{l}", {"in": "read"}, **layer("read", f"skin_shadow_{l}.Y", "skin.A"))
            shadows.append(f"skin_shadow_{l}")
        g.add("Brightness", "skin_shadow_mean", {"in": _sum(g, shadows, "skin_shadow")}, value=1.0 / len(lights))
        g.add("Brightness", "skin_bright", {"in": "skin_lit", "mask": "skin_shadow_mean"},
              value=0.0, mask_channel="R")
        skin_out = "skin_bright"
    g.add("Brightness", "skin_gain", {"in": skin_out}, value=1.0)
    g.add("Over", "over", {"fg": "hair", "bg": "skin_gain"})
    return g


def exact(input_pattern, lights: list[str] | None = None, skin: str | None = None) -> Graph:
    """The beauty rebuilt from the lit layers of the passes in ``input_pattern``: per light
    ``lit_diffuse_<l>`` and ``lit_specular_<l>`` (shuffled with the beauty's A), each through a Grade
    (``diffuse_gain_<l>``, ``specular_gain_<l>``), added (``light_<l>``), summed into ``hair`` and put
    over the skin as :func:`shake` does (``over``). ``lights``, ``skin``: as :func:`shake`'s."""
    lights, skin = _inputs(input_pattern, lights, skin, lit=True)
    g = Graph()
    g.add("Read", "read", file=str(input_pattern))
    lit = []
    for l in lights:
        for p in ("diffuse", "specular"):
            g.add("Shuffle", f"lit_{p}_{l}", {"in": "read"}, **layer("read", f"lit_{p}_{l}"))
            g.add("Grade", f"{p}_gain_{l}", {"in": f"lit_{p}_{l}"}, premultiplied=False)
        g.add("Add", f"light_{l}", {"fg": f"specular_gain_{l}", "bg": f"diffuse_gain_{l}"}, channels="rgb")
        lit.append(f"light_{l}")
    _sum(g, lit, "hair", last="hair")
    return _over_skin(g, lights, skin)


PRESETS = {"shake": shake, "exact": exact}
