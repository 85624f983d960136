"""Relight: Kajiya-Kay diffuse and specular recomputed in the composite from the data layers.

The renderer writes ``tangent``, ``position``, ``normal`` (the skin normal at the hair's root) and
``v``, premultiplied with the same weights as every pass. Relight divides them by A, shades each pixel
with the numpy twins of the GLSL (:func:`hairpass.shading.shade_hair`, the same maths the renderer
runs) for the light (a scene :class:`hairpass.scene.Light`) and lobe settings given, and writes the
result back, premultiplied, as ``diffuse_<light>`` and ``specular_<light>``: the rest of the tree (the
Shake preset) then composites the moved light as if it had been rendered.

With the renderer's ``shading`` layer (the per-hair shift offset — `random_shift` jitter plus the
shift map — and the diffuse map's and ks map's factors, premultiplied), divided by A, each pixel is
shaded with the values the renderer used: exact where one fragment covers a pixel, whatever the
jitter and the maps. Without it, Relight behaves as before: no jitter, no maps (offset 0, factors 1),
exact only for a render with `random_shift = 0` and no ks/shift/diffuse map. Approximate where several
hairs mix (their averaged tangent and shading values are shaded once).

Named groups (`[[hair]]`) shade with their own lobes: the file's ``hairGroupShading`` says which lobe
keys each group's ``[hair.shading]`` sets apart from ``[shading]``, and its Cryptomatte (``[render]
layers`` with ``cryptomatte``) how much of each pixel's hair is each group's. With both (and `groups` on),
the node's lobe parameters play ``[shading]``: a pixel's lobes are each group's — the node's with the
group's own keys over them — weighted by the group's share of the pixel's A. Without a Cryptomatte the
groups are shaded with the node's lobes alone (logged).
"""

from __future__ import annotations

import json
import logging

import numpy as np

from hairpass import cryptomatte, shading
from hairpass.scene import LOBES, Camera, Light, Shading

from ..graph import GraphError, Node, Param, register
from .cryptomatte import rank_layers

_NEEDED = ("tangent", "position", "normal")
# the light's keys and the lobes' parameters are the scene's own declarations (same defaults, ranges, meaning)
_LIGHT_KEYS = ("type", "direction", "position", "cone_angle", "penumbra", "intensity", "colour")
_LOBES = tuple(k for k in LOBES if k != "secondary_tint")   # the node's lobe parameters (the tint: [shading]'s)
GROUPS_ATTR = "hairGroupShading"   # written by the renderer (hairpass.scene.Scene.group_lobes)
log = logging.getLogger("comp")


def _kind(p: Param) -> Param:
    """A scene parameter as a node parameter: a colour may be given as one number, like Grade's."""
    return Param(p.name, "rgb", p.default, p.doc, p.lo, p.hi) if p.kind == "colour" else p


@register
class Relight(Node):
    """The light `light` re-shaded from the tangent/position/normal layers; its passes replaced. The
    light's keys and the lobes' parameters are the scene's `[[light]]` and `[shading]` ones."""

    pointwise = True

    params = (
        Param("light", "str", "key", "the light whose diffuse_/specular_ layers are written"),
        *(_kind(Light.declaration(k)) for k in _LIGHT_KEYS),
        *(Shading.declaration(k) for k in _LOBES),
        Param("eye", "vec3", Camera.declaration("position").default,
              "camera position (world), used when the file does not say (default: the scene camera's)"),
        Param("groups", "bool", True, "shade each named group with its own lobes (the file's hairGroupShading "
                                      "and Cryptomatte); off: every hair with this node's"),
    )

    def group_lobes(self, p) -> list[tuple[np.ndarray, dict]]:
        """(its matte (h, w), the lobe keys it sets) of each named group whose lobes differ from
        ``[shading]``; empty when there are none or the file cannot tell."""
        if not self["groups"]:
            return []
        try:   # a file's header: any text at all
            own = json.loads(p.meta.get(GROUPS_ATTR, "{}"))
        except (ValueError, TypeError, RecursionError):
            own = None
        own = {str(g): lobes for g, kv in own.items() if isinstance(kv, dict)
               and (lobes := {k: v for k, v in kv.items() if k in LOBES})} if isinstance(own, dict) else {}
        if not own:
            return []
        found = cryptomatte.find(p.meta, cryptomatte.HAIR)
        ranks = rank_layers(p, cryptomatte.HAIR)
        if found is None or not ranks:
            log.warning("%sthe groups %s have lobes of their own, but the input has no %s Cryptomatte to tell "
                        "them apart: shaded with this node's", self.where(), ", ".join(sorted(own)), cryptomatte.HAIR)
            return []
        return [(cryptomatte.matte(ranks, [g], planar=True), kv) for g, kv in sorted(own.items()) if g in found[1]]

    def scene_light(self) -> Light:
        """The light as the scene declares it (checked, its direction made unit)."""
        return Light(name=self["light"], **{k: self[k] for k in _LIGHT_KEYS})

    def eye(self, meta) -> np.ndarray:
        """The camera position: from the file's ``worldToCamera`` or ``camera_position``, else `eye`.

        The eye is where M⁻¹ takes the camera's origin; the matrix may come back in either the row-vector
        (Imath, translation in the last row) or the column-vector layout, told apart by that last row.
        """
        if "worldToCamera" in meta:
            m = np.linalg.inv(np.asarray(meta["worldToCamera"], np.float64).reshape(4, 4))
            column = np.allclose(m[3], (0, 0, 0, 1))
            return (m[:3, 3] if column else m[3, :3]).astype(np.float32)
        if "camera_position" in meta:
            return np.asarray(meta["camera_position"], np.float32).reshape(3)
        return np.asarray(self["eye"], np.float32)

    def compute(self, req, inputs):
        p = inputs["in"]
        missing = [k for k in _NEEDED if k not in p.layers]
        if missing:
            raise GraphError(f"{self.where()}the input has no {', '.join(missing)} layer: render with "
                             f"[render] layers = [\"tangent\", \"position\", \"normal\", \"v\", \"shading\"]")
        a = p.rgba[..., 3:4]
        covered = a[..., 0] > 0
        inv = np.where(a > 0, 1.0 / np.where(a > 0, a, 1.0), 0.0).astype(np.float32)
        h, w = p.size
        diffuse = np.zeros((h, w, 3), np.float32)
        specular = np.zeros((h, w, 3), np.float32)
        n = int(covered.sum())
        if n:
            def unit(x):
                x = x[covered]
                ln = np.linalg.norm(x, axis=-1, keepdims=True)
                return np.where(ln > 0, x / np.where(ln > 0, ln, 1), 0).astype(np.float32)

            P = (p.layer("position") * inv)[covered]
            T, S = unit(p.layer("tangent")), unit(p.layer("normal"))
            E = self.eye(p.meta) - P
            E /= np.linalg.norm(E, axis=-1, keepdims=True)
            v = (p.layer("v")[..., 0] * inv[..., 0])[covered] if "v" in p.layers else np.zeros(n, np.float32)
            colour = (p.layer("colour") * inv)[covered] if "colour" in p.layers else np.ones((n, 3), np.float32)
            zeros3 = np.zeros((n, 3), np.float32)
            sample = shading.HairSample(P=P, T=T, E=E.astype(np.float32), S=S, v=v, uv=np.zeros((n, 2), np.float32),
                                        rand=np.full(n, 0.5, np.float32), root_colour=zeros3, tip_colour=zeros3)
            base = {k: self[k] for k in _LOBES}
            over = {}
            if "shading" in p.layers:   # the per-hair shift offset and map factors the render used
                k = (p.layer("shading") * inv)[covered]
                over = dict(offset=k[:, 0], kd_scale=k[:, 1], ks_scale=k[:, 2])
            shade = lambda lobes: shading.shade_hair(sample, self.scene_light(),
                                                     Shading(**lobes, random_shift=0.0, shift_map_scale=0.0),
                                                     None, colour=colour, **over)
            d0, s0 = d, s = shade(base)
            for matte, lobes in self.group_lobes(p):   # each group's share moved from [shading]'s to its own
                f = np.clip(matte[covered] / a[covered, 0], 0.0, 1.0)[:, None]
                if f.any():
                    dg, sg = shade({**base, **{k: tuple(v) if isinstance(v, list) else v for k, v in lobes.items()}})
                    d, s = d + f * (dg - d0), s + f * (sg - s0)
            diffuse[covered] = d * a[covered]
            specular[covered] = s * a[covered]
        name = self["light"]
        planar = lambda x: np.ascontiguousarray(x.transpose(2, 0, 1))
        return p.with_layers({f"diffuse_{name}": planar(diffuse), f"specular_{name}": planar(specular)})
