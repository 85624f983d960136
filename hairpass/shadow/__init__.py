"""Shadows for the renderer (Lokovic & Veach 2000, thesis §6.3) — the interface the renderer calls.

STUB until issue 6 lands: no light is shadowed. The contract the renderer relies on:

* ``build(ctx, scene, hairs, skin, frame) -> ShadowMaps``: one map per light in ``scene.lights``
  (``skin`` is the frame's posed :class:`~hairpass.model.Mesh` or None).
* ``ShadowMaps.bind(program, first_unit) -> next_unit``: set the samplers/uniforms that
  ``glsl/shadow_lookup.glsl`` declares, on texture units from ``first_unit``.
* ``glsl/shadow_lookup.glsl`` defines ``float hp_visibility(int light, vec3 world_pos, bool is_hair)``:
  the fraction of the light's energy reaching ``world_pos`` (1 lit, 0 in full shadow).
* ``ShadowMaps.release()`` frees the GL objects.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class ShadowMaps:
    n_lights: int = 0

    def bind(self, program, first_unit: int = 0) -> int:
        return first_unit

    def release(self):
        pass


def build(ctx, scene, hairs, skin=None, frame=None) -> ShadowMaps:
    return ShadowMaps(len(scene.lights))
