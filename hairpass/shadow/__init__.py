"""Shadows for the renderer: deep shadow maps (Lokovic & Veach 2000, thesis §6.3), plus a PCF depth map
(Reeves et al. 1987, the thesis' "z-depth method") and a deep opacity map (Yuksel & Keyser 2008) for
comparison; every mode is read through the same lookup, ``glsl/shadow_lookup.glsl``.

The contract the renderer relies on:

* ``build(ctx, scene, hairs, skin, frame) -> ShadowMaps``: one map per light in ``scene.lights``
  (``skin`` is the frame's posed :class:`~hairpass.model.Mesh` or None). ``cache=path`` reuses maps
  saved for the same lights and geometry (a re-render that only moves the camera), else saves them.
* ``ShadowMaps.bind(program, first_unit) -> next_unit``: set the samplers/uniforms that
  ``glsl/shadow_lookup.glsl`` declares, on texture units ``first_unit`` and ``first_unit + 1``.
* ``glsl/shadow_lookup.glsl`` defines ``float hp_visibility(int light, vec3 world_pos, bool is_hair)``:
  the fraction of the light's energy reaching ``world_pos`` (1 lit, 0 in full shadow).
* ``ShadowMaps.release()`` frees the GL objects.

A cache is a file path (``cache=path``, ``####`` for the frame) or a content-keyed folder (an object
with ``shadow_path(key)``, ``used(path)`` and ``stored(path)``: the hair cache of ``hairpass render``,
:class:`hairpass.shots.cache.HairCache`), where every set of maps is its own file named by its key.
The key (:func:`maps_key`) covers the lights' shadow keys, the hair, the skin and this package's code
and shaders, and of the camera only what orients the texel grid (its up and view direction,
:func:`grid_helpers`): a re-render that moves the camera along, or changes shading, reuses the maps;
any change to what they are made of builds them anew.

Per-light keys, declared with the light (:class:`hairpass.scene.Light`, checked when the scene is
loaded): ``shadow``, ``shadow_resolution``, ``shadow_error``, ``shadow_bias``, ``shadow_filter``,
``shadow_layer_depth``.
"""

from __future__ import annotations

import hashlib
import logging
import time
from pathlib import Path

import numpy as np

from .. import glsl
from ..errors import InputError
from ..files import frame_path, has_pattern
from ..scene import Light
from . import deep, depthmap, lightspace, opacity, raster, storage
from .maps import LightMap, ShadowMaps

__all__ = ["build", "build_light", "grid_helpers", "ShadowMaps", "LightMap", "load", "maps_key", "code_digest"]

log = logging.getLogger("hairpass.shadow")


def _points(hairs, skin) -> tuple[np.ndarray, float]:
    pts = []
    pad = 0.0
    if hairs is not None and len(hairs):
        pts.append(hairs.P.reshape(-1, 3))
        pad = 0.5 * float(hairs.width.max())
    if skin is not None and len(skin.P):
        pts.append(skin.P)
    return (np.concatenate(pts) if pts else np.zeros((0, 3), np.float32)), pad


def grid_helpers(scene) -> tuple:
    """The directions that orient every map's texel grid round its light's axis: the camera's up, then
    its view direction (see :func:`hairpass.shadow.lightspace.fit`)."""
    cam = scene.camera
    return (tuple(float(x) for x in cam.up), tuple(float(x) for x in (cam.look_at - cam.position)))


def build_light(ctx, light: Light, hairs, skin=None, geom=None, skin_tex=None, mode: str | None = None,
                cull: bool = True, hair_cull: bool = True, helpers=lightspace.WORLD_UP,
                rasteriser: str = "compute") -> LightMap:
    """One light's map, made as its shadow keys say. ``mode`` overrides ``light.shadow`` (benchmarks
    compare modes on one scene);
    ``cull=False`` turns off the deep build's culling behind the skin (the same map, slower: tests and
    the benchmark compare the two); ``hair_cull=False`` keeps that culling but draws every hair
    (whole hairs behind the skin are otherwise left out of the draw: the same map); ``helpers``: the
    texel grid's orientation (:func:`grid_helpers` of the scene; default world y); ``rasteriser``: who
    fills the deep pass's ribbons, ``[render] rasteriser`` (``"compute"`` or ``"gl"``)."""
    mode = mode or light.shadow
    m = LightMap(light.name, mode, None, light.shadow_bias, 2.0 * light.shadow_bias, light.shadow_filter,
                 light.shadow_error)
    if mode == "none":
        return m
    t0 = time.perf_counter()
    pts, pad = _points(hairs, skin)
    m.frame = lightspace.fit(light, pts, pad, helpers)
    own_geom = geom is None
    if own_geom:
        geom = raster.Geometry(ctx, hairs, skin)
    own_skin = skin_tex is None and geom.has_skin
    try:
        if own_skin:
            skin_tex = raster.nearest_depth(ctx, geom, m.frame, "skin")
        if mode == "deep":
            r = deep.build(ctx, geom, m.frame, m.eps, skin_tex, key=(light.name, m.frame.resolution),
                           cull=cull, hair_cull=hair_cull, compute=rasteriser == "compute")
            m.index, m.pool = r.index, r.pool
            m.stats.update(fragments=r.fragments, passes=r.passes, nodes=int(len(r.pool)), hairs_drawn=r.hairs)
        elif mode == "depth":
            m.index = depthmap.build(ctx, geom, m.frame, skin_tex)
        elif mode == "opacity":
            d = light.shadow_layer_depth or opacity.default_layer_depth(hairs)
            m.index, m.pool, m.layers = opacity.build(ctx, geom, m.frame, d, skin_tex)
        else:
            raise InputError(f"[[light]] {light.name}: shadow = '{mode}': expected deep, depth, opacity or none")
    finally:
        if own_skin and skin_tex is not None:
            skin_tex.release()
        if own_geom:
            geom.release()
    m.stats.update(seconds=time.perf_counter() - t0, bytes=m.nbytes)
    log.info("shadow %s (%s, %d²): %.3f s, %.1f MB", light.name, mode, m.frame.resolution,
             m.stats["seconds"], m.nbytes / 1e6)
    return m


_code: str | None = None


def code_digest() -> str:
    """sha256 of the source that builds the maps (this package and ``glsl/shadow_*.glsl``), so that
    maps built by other code are never reused from a cache."""
    global _code
    if _code is None:
        h = hashlib.sha256(f"hairpass-shadow-{storage.FORMAT}".encode())
        files = sorted(Path(__file__).resolve().parent.glob("*.py")) + sorted(glsl.shader_dir().glob("shadow_*.glsl"))
        for f in files:
            h.update(f.name.encode())
            h.update(f.read_bytes())
        _code = h.hexdigest()
    return _code


def maps_key(scene, hairs, skin) -> str:
    """A digest of everything the maps depend on (lights' shadow keys, hair, skin, the code): a cache key."""
    h = hashlib.sha256(code_digest().encode())
    h.update(repr((grid_helpers(scene), scene.render.rasteriser)).encode())
    for light in scene.lights:
        h.update(repr((light.name, light.type, light.direction.tolist(), light.position.tolist(),
                       light.cone_angle, light.penumbra, light.shadow, light.shadow_resolution,
                       light.shadow_error, light.shadow_bias, light.shadow_filter,
                       light.shadow_layer_depth)).encode())
    for a in ((hairs.P, hairs.width, hairs.opacity) if hairs is not None else ()):
        h.update(np.ascontiguousarray(a).tobytes())
    if skin is not None:
        h.update(np.ascontiguousarray(skin.P).tobytes())
        h.update(np.ascontiguousarray(skin.triangles).tobytes())
    return h.hexdigest()[:32]


def build(ctx, scene, hairs, skin=None, frame=None, cache=None) -> ShadowMaps:
    """The shadow maps of every light of ``scene`` for this frame's ``hairs`` and ``skin``.

    ``cache``: a path (``####`` is replaced by ``frame``), or a cache folder (see the module's
    docstring): maps saved there for the same key are loaded instead of built; otherwise the built maps
    are saved there. A cache entry that cannot be read is built again and replaced.
    """
    key = path = None
    if cache is not None and any(light.shadow != "none" for light in scene.lights):
        key = maps_key(scene, hairs, skin)
        if hasattr(cache, "shadow_path"):
            path = cache.shadow_path(key)
        else:
            path = frame_path(cache, frame if has_pattern(cache) else None)
        if Path(path).is_file():
            try:
                maps = ShadowMaps.load(path, ctx, key)
                log.info("shadow maps reused from %s", path)
                if hasattr(cache, "used"):
                    cache.used(path)
                return maps
            except FileNotFoundError:   # pruned by another process just now
                pass
            except InputError as e:
                log.info("shadow cache %s not used: %s", path, e)
    lights = []
    if any(light.shadow != "none" for light in scene.lights):
        geom = raster.Geometry(ctx, hairs, skin)
        try:
            for light in scene.lights:
                lights.append(build_light(ctx, light, hairs, skin, geom, helpers=grid_helpers(scene),
                                          rasteriser=scene.render.rasteriser))
        finally:
            geom.release()
    else:
        lights = [LightMap(light.name, "none", None) for light in scene.lights]
    maps = ShadowMaps(lights, ctx)
    if path is not None:
        maps.save(path, key)
        if hasattr(cache, "stored"):
            cache.stored(path)
    return maps


def load(path, ctx=None, key: str | None = None) -> ShadowMaps:
    return ShadowMaps.load(path, ctx, key)
