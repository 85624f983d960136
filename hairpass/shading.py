"""Hair and skin shading (thesis ch. 6) in numpy: the twins of the GLSL, for the tests and the comp.

The maths lives in ``glsl/`` as pure functions, one include per model:

==========================  ===================================================================
``kajiya_kay.glsl``         Kajiya-Kay specular (DESIGN's sign), shifted tangents for two lobes
``blended_normal.glsl``     the diffuse normal between the skin's and a cylinder's (DESIGN)
``hair_colour.glsl``        root→tip colour, two noise frequencies on the surface uv, per-hair variation
``noise.glsl``              integer hash, 2-D value noise
``lights.glsl``             distant and spot lights (direction to the light, colour × intensity, cone)
``hair_shading.glsl``       one entry point for the renderer (``HairSample``, ``hp_shade_hair``)
``skin_shading.glsl``       the skin: Lambert with a colour or a texture
==========================  ===================================================================

Every GLSL function has a numpy twin here of the same name without ``hp_`` (``hp_kk_specular`` →
:func:`kk_specular`), evaluated in float32 over arrays of sample points; the tests compare the two at
many points. This module touches no GL: the parameters are the scene's ``[shading]``
(:class:`hairpass.scene.Shading`) and its lights (:class:`hairpass.scene.Light`); the uniforms and
textures that hand them to the GLSL are :mod:`hairpass.render.uniforms`.

Vectors: ``T`` unit tangent root → tip; ``L``, ``E`` unit vectors from the point **toward** the light
and the eye; ``S`` the unit skin normal at the hair's root; ``N`` a unit hair normal (⊥ T).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import image
from .random import lowbias32
from .scene import Shading, Skin

# --------------------------------------------------------------------------------------------------
# numpy twins of the GLSL (float32, broadcasting over leading dimensions)

F = np.float32


def _dot(a, b):
    return np.sum(a * b, axis=-1)


def _normalize(a):
    return (a / np.linalg.norm(a, axis=-1, keepdims=True)).astype(F, copy=False)


def _u32(x):
    return np.asarray(x).astype(np.uint32)


# noise.glsl

def hash_u32(x):
    """``hp_hash``: lowbias32 (Chris Wellons) on uint32, wrapping like GLSL's uint."""
    return lowbias32(_u32(x))


def hash01(h):
    """``hp_hash01``: the top 24 bits of a hash as a float in [0, 1)."""
    return ((_u32(h) >> np.uint32(8)).astype(F, copy=False) * F(1.0 / 16777216.0)).astype(F, copy=False)


def cell_value(cx, cy, seed):
    """``hp_cell_value``: one uniform value in [0, 1) per integer cell (cx, cy) and seed."""
    cx, cy = np.asarray(cx).astype(np.int32), np.asarray(cy).astype(np.int32)
    return hash01(hash_u32(cx.astype(np.uint32) ^ hash_u32(cy.astype(np.uint32) ^ hash_u32(seed))))


def value_noise(p, seed):
    """``hp_value_noise``: 2-D value noise at ``p`` (..., 2), quintic fade, in [0, 1]."""
    p = np.asarray(p, F)
    i = np.floor(p)
    f = (p - i).astype(F, copy=False)
    c = i.astype(np.int32)
    u = (f * f * f * (f * (f * F(6) - F(15)) + F(10))).astype(F, copy=False)
    x, y = c[..., 0].astype(np.uint32), c[..., 1].astype(np.uint32)
    # cell_value of the 4 corners, each row's inner hash made once (the two corners of a row share it)
    hs = hash_u32(seed)
    row0, row1 = hash_u32(y ^ hs), hash_u32((y + np.uint32(1)) ^ hs)
    x1 = x + np.uint32(1)
    a, b = hash01(hash_u32(x ^ row0)), hash01(hash_u32(x1 ^ row0))
    d, e = hash01(hash_u32(x ^ row1)), hash01(hash_u32(x1 ^ row1))
    ux, uy = u[..., 0], u[..., 1]
    lo = a + (b - a) * ux
    hi = d + (e - d) * ux
    return (lo + (hi - lo) * uy).astype(F, copy=False)


# hair_colour.glsl

def colour_noise(uv, freq, seed):
    """``hp_colour_noise``: the (low, high) noise values at surface uv (..., 2), each in [0, 1]."""
    uv = np.asarray(uv, F)
    seed = int(seed)
    lo = value_noise(uv * F(freq[0]), (2 * seed) & 0xFFFFFFFF)
    hi = value_noise(uv * F(freq[1]), (2 * seed + 1) & 0xFFFFFFFF)
    return lo.astype(F, copy=False), hi.astype(F, copy=False)


def hair_variation(r, amount):
    """``hp_hair_variation``: 1 + amount (2r − 1)."""
    return (1 + F(amount) * (2 * np.asarray(r, F) - 1)).astype(F, copy=False)


def _mix(a, b, t):
    """GLSL's mix: a + (b − a) t, float32."""
    return (a + (b - a) * t).astype(F, copy=False)


def hair_colour_at(root_colour, tip_colour, v, uv, r, freq, weight, seed, variation, noise=None):
    """``hp_hair_colour_at``: the root→tip blend mixed with each frequency's noise colour (the palette at
    the noise value) at its weight, × the per-hair variation. ``noise``: :func:`colour_noise` at ``uv``
    if already known (the root's and the tip's share it)."""
    root, tip = np.asarray(root_colour, F), np.asarray(tip_colour, F)
    v = np.clip(np.asarray(v, F), 0, 1)[..., None]
    lo, hi = colour_noise(uv, freq, seed) if noise is None else noise
    c = _mix(root, tip, v)
    c = _mix(c, _mix(root, tip, lo[..., None]), F(weight[0]))
    c = _mix(c, _mix(root, tip, hi[..., None]), F(weight[1]))
    return (c * hair_variation(r, variation)[..., None]).astype(F, copy=False)


# kajiya_kay.glsl

def shift_tangent(T, N, s):
    """``hp_shift_tangent``: normalize(T + s N); s > 0 moves the lobe toward the root."""
    return _normalize(np.asarray(T, F) + np.asarray(s, F)[..., None] * np.asarray(N, F))


def kk_cone_cosine(T, L, E):
    """``hp_kk_cone_cosine``: sin(T,L) sin(T,E) − (T·L)(T·E) = cos(θi + θr)."""
    tl = np.clip(_dot(T, L), -1, 1)
    te = np.clip(_dot(T, E), -1, 1)
    return (np.sqrt(1 - tl * tl) * np.sqrt(1 - te * te) - tl * te).astype(F, copy=False)


def kk_specular(T, L, E, p):
    """``hp_kk_specular``: max(0, cos(θi + θr))^p."""
    return np.power(np.maximum(kk_cone_cosine(T, L, E), 0), np.asarray(p, F)).astype(F, copy=False)


def kk_diffuse(T, L):
    """``hp_kk_diffuse``: sin(T, L)."""
    tl = np.clip(_dot(T, L), -1, 1)
    return np.sqrt(1 - tl * tl).astype(F, copy=False)


# blended_normal.glsl

_ASIN = [F(c) for c in (-0.0012624911, 0.0066700901, -0.0170881256, 0.0308918810, -0.0501743046,
                          0.0889789874, -0.2145988016, 1.5707963050)]


def asin01(x):
    """``hp_asin01``: asin on [0, 1] to 2e-8 (Abramowitz & Stegun 4.4.46), as the GLSL evaluates it."""
    x = np.asarray(x, F)
    p = np.full(x.shape, _ASIN[0], F)
    for c in _ASIN[1:]:
        p = p * x + c
    return (F(1.57079632679) - np.sqrt(F(1) - x) * p).astype(F, copy=False)


def stand_weight(T, S):
    """``hp_stand_weight``: the hair's angle above the skin over π/2 (0 flat, 1 standing)."""
    return (asin01(np.clip(np.abs(_dot(T, S)), 0, 1)) * F(2 / np.pi)).astype(F, copy=False)


def cylinder_normal(T, L, S):
    """``hp_cylinder_normal``: normalize(L − (L·T)T), falling back to S's then any part ⊥ T."""
    T, L, S = (np.broadcast_to(np.asarray(a, F), np.broadcast_shapes(np.shape(T), np.shape(L), np.shape(S)))
               for a in (T, L, S))
    out = np.empty(T.shape, F)
    done = np.zeros(T.shape[:-1], bool)
    fallback = np.where((np.abs(T[..., :1]) < 0.9), np.array([1, 0, 0], F), np.array([0, 1, 0], F))
    for cand in (L, S, fallback):
        n = cand - _dot(cand, T)[..., None] * T
        ln = np.linalg.norm(n, axis=-1)
        ok = (ln > 1e-6) & ~done
        out[ok] = n[ok] / ln[ok][..., None]
        done |= ok
    return out


def blended_normal(T, S, L):
    """``hp_blended_normal``: normalize((1 − w) S + w Nc), w = stand_weight(T, S)."""
    w = stand_weight(T, S)[..., None]
    return _normalize(np.asarray(S, F) * (1 - w) + cylinder_normal(T, L, S) * w)


def blended_diffuse(T, S, L):
    """``hp_blended_diffuse``: max(0, N_blend · L)."""
    return np.maximum(_dot(blended_normal(T, S, L), L), 0).astype(F, copy=False)


# lights.glsl

def light_dir(light, P):
    """``hp_light_dir``: unit vector from P (..., 3) toward ``light`` (a scene Light)."""
    P = np.asarray(P, F)
    if light.type == "spot":
        d = np.asarray(light.position, F) - P
        n = np.linalg.norm(d, axis=-1, keepdims=True)
        axis = _normalize(np.asarray(light.direction, F))
        return np.where(n > 0, d / np.where(n > 0, n, 1), -axis).astype(F, copy=False)
    return np.broadcast_to(-_normalize(np.asarray(light.direction, F)), P.shape).astype(F)


def light_cone_factor(light, L):
    """``hp_light_cone_factor``: smoothstep(cos outer, cos inner, cos angle) of a spot; 1 if distant."""
    L = np.asarray(L, F)
    if light.type != "spot":
        return np.ones(L.shape[:-1], F)
    c = -_dot(L, _normalize(np.asarray(light.direction, F)))
    k0, k1 = light.cones()
    if k1 - k0 <= 1e-7:
        return (c >= k0).astype(F, copy=False)
    t = np.clip((c - k0) / (k1 - k0), 0, 1)
    return (t * t * (3 - 2 * t)).astype(F, copy=False)


def light_radiance(light, P, L):
    """``hp_light_radiance``: colour × intensity × cone factor, (..., 3)."""
    lc = np.asarray(light.colour, F) * F(light.intensity)
    return (lc * light_cone_factor(light, L)[..., None]).astype(F, copy=False)


# hair_shading.glsl

@dataclass(frozen=True)
class HairSample:
    """Shading inputs at n points (the GLSL struct ``HairSample``), world space.

    P, T, E, S: (n, 3) float32 point, unit tangent root→tip, unit vector toward the eye, unit skin normal
    v: (n,) float32 0 root .. 1 tip;  uv: (n, 2) float32 surface uv at the root
    rand: (n,) float32 the hair's random in [0, 1);  root_colour, tip_colour: (n, 3) float32 linear RGB
    """

    P: np.ndarray
    T: np.ndarray
    E: np.ndarray
    S: np.ndarray
    v: np.ndarray
    uv: np.ndarray
    rand: np.ndarray
    root_colour: np.ndarray
    tip_colour: np.ndarray


def _map_or(maps, name, uv, none):
    if maps and maps.get(name) is not None:
        return image.sample(maps[name], uv)
    return np.broadcast_to(np.asarray(none, F), np.shape(uv)[:-1] + (len(none),))


def hair_colour(s: HairSample, shading=None, maps: dict | None = None, at_uv=None):
    """``hp_hair_colour``: (n, 3) the colour pass. ``maps``: name → (H, W, C) picture, as
    :func:`hairpass.render.uniforms.load_maps` gives (absent: no map). ``at_uv``: what depends on
    ``s.uv`` alone, :func:`colour_at_uv`'s, if already known (a hair's root and tip share it)."""
    sh = shading or Shading()
    noise, cmap = at_uv if at_uv is not None else colour_at_uv(s.uv, sh, maps)
    c = hair_colour_at(s.root_colour, s.tip_colour, s.v, s.uv, s.rand,
                       (sh.noise_low_frequency, sh.noise_high_frequency),
                       (sh.noise_low_weight, sh.noise_high_weight), sh.noise_seed, sh.random_colour, noise)
    return (c * cmap).astype(F, copy=False)


def colour_at_uv(uv, shading=None, maps: dict | None = None):
    """The parts of :func:`hair_colour` that depend on the surface uv alone: the (low, high) colour
    noise and the colour map's RGB there."""
    sh = shading or Shading()
    return (colour_noise(uv, (sh.noise_low_frequency, sh.noise_high_frequency), sh.noise_seed),
            _map_or(maps, "colour_map", uv, (1, 1, 1))[..., :3])


@dataclass(frozen=True)
class PerHair:
    """What of a hair's shading is the same all along it (its root's uv, its random, its colours), as
    the renderer computes it once per hair (``hairpass.render.ribbons.pack``) rather than per fragment:
    root_colour, tip_colour: (n, 3) float32 the ``colour`` pass at v = 0 and v = 1 (it is affine in v,
    so a fragment's is their blend); offset: (n,) :func:`shift_offset`; kd_factor, ks_factor: (n,) the
    diffuse and ks maps' factors at the root (1 where absent)."""

    root_colour: np.ndarray
    tip_colour: np.ndarray
    offset: np.ndarray
    kd_factor: np.ndarray
    ks_factor: np.ndarray


def per_hair(colour, uv, rand, shading=None, maps: dict | None = None) -> PerHair:
    """:class:`PerHair` of hairs with ``colour`` (n, 2, 3) root/tip, surface ``uv`` (n, 2), ``rand`` (n,)."""
    sh = shading or Shading()
    n = len(rand)
    z = np.zeros((n, 3), F)
    at = lambda v: HairSample(z, z, z, z, np.full(n, v, F), np.asarray(uv, F), np.asarray(rand, F),
                              np.asarray(colour[:, 0], F), np.asarray(colour[:, 1], F))
    root = at(0.0)
    shared = colour_at_uv(root.uv, sh, maps)   # the root's and the tip's: the same uv
    return PerHair(hair_colour(root, sh, maps, shared), hair_colour(at(1.0), sh, maps, shared),
                   shift_offset(root, sh, maps),
                   _map_or(maps, "diffuse_map", root.uv, (1,))[..., 0].astype(F),
                   _map_or(maps, "ks_map", root.uv, (1,))[..., 0].astype(F))


def ribbon_normal(s: HairSample):
    """``hp_ribbon_normal``: the part of E ⊥ T (the camera-facing ribbon's normal)."""
    n = s.E - _dot(s.E, s.T)[..., None] * s.T
    ln = np.linalg.norm(n, axis=-1, keepdims=True)
    return np.where(ln > 1e-6, n / np.where(ln > 1e-6, ln, 1),
                    cylinder_normal(s.T, s.S, s.S)).astype(F, copy=False)


def shift_offset(s: HairSample, shading=None, maps: dict | None = None):
    """``hp_shift_offset``: per-hair jitter plus the shift map, added to both shifts."""
    sh = shading or Shading()
    r2 = hash01(hash_u32((np.asarray(s.rand, F) * F(16777216.0)).astype(np.uint32)))
    m = _map_or(maps, "shift_map", s.uv, (0.5,))[..., 0]
    return (F(sh.random_shift) * (2 * r2 - 1) + F(sh.shift_map_scale) * (m - F(0.5))).astype(F, copy=False)


def shade_hair(s: HairSample, light, shading=None, maps: dict | None = None, colour=None,
               offset=None, kd_scale=None, ks_scale=None):
    """``hp_shade_hair``: (diffuse, specular), each (n, 3), unshadowed, not premultiplied.

    ``offset``, ``kd_scale``, ``ks_scale`` ((n,) arrays, each optional) replace, when given, the
    per-hair :func:`shift_offset`, the diffuse map's and the ks map's factors (what the renderer's
    ``shading`` layer holds): the comp's Relight passes them per pixel.
    """
    sh = shading or Shading()
    if colour is None:
        colour = hair_colour(s, sh, maps)
    L = light_dir(light, s.P)
    Lc = light_radiance(light, s.P, L)
    kdm = _map_or(maps, "diffuse_map", s.uv, (1,))[..., 0] if kd_scale is None else np.asarray(kd_scale, F)
    kd = F(sh.kd) * kdm
    diffuse = Lc * (kd * blended_diffuse(s.T, s.S, L))[..., None]
    N = ribbon_normal(s)
    off = shift_offset(s, sh, maps) if offset is None else np.asarray(offset, F)
    T1 = shift_tangent(s.T, N, F(sh.primary_shift) + off)
    T2 = shift_tangent(s.T, N, F(sh.secondary_shift) + off)
    ksm = _map_or(maps, "ks_map", s.uv, (1,))[..., 0] if ks_scale is None else np.asarray(ks_scale, F)
    spec = (F(sh.ks) * kk_specular(T1, L, s.E, sh.primary_exponent))[..., None] \
        + (F(sh.secondary_ks) * kk_specular(T2, L, s.E, sh.secondary_exponent))[..., None] \
        * np.asarray(sh.secondary_tint, F) * colour
    return diffuse.astype(F, copy=False), (Lc * (ksm[..., None] * spec)).astype(F, copy=False)


# skin_shading.glsl

def skin_albedo(uv, skin: Skin | None = None, maps: dict | None = None):
    """``hp_skin_albedo``: the [skin] texture at uv if loaded (maps['skin']), else [skin] colour."""
    if maps and maps.get("skin") is not None:
        return image.sample(maps["skin"], uv)[..., :3]
    colour = skin.colour if skin is not None else Skin.declaration("colour").default
    return np.broadcast_to(np.asarray(colour, F), np.shape(uv)[:-1] + (3,)).astype(F)


def skin_diffuse(P, N, light):
    """``hp_skin_diffuse``: Lc × max(0, N·L), no albedo."""
    L = light_dir(light, P)
    return (light_radiance(light, P, L) * np.maximum(_dot(N, L), 0)[..., None]).astype(F, copy=False)


def shade_skin(P, N, uv, light, skin: Skin | None = None, maps: dict | None = None):
    """``hp_shade_skin``: albedo × Lc × max(0, N·L)."""
    return (skin_albedo(uv, skin, maps) * skin_diffuse(P, N, light)).astype(F, copy=False)
