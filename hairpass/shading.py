"""Hair and skin shading (thesis ch. 6): the ``[shading]`` scene section, the GLSL uniforms, and numpy twins.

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
many points. :func:`set_uniforms` fills the uniforms those files declare; :class:`ShadingMaps` holds
the textures of the maps (thesis §6.5) and the skin's texture.

Vectors: ``T`` unit tangent root → tip; ``L``, ``E`` unit vectors from the point **toward** the light
and the eye; ``S`` the unit skin normal at the hair's root; ``N`` a unit hair normal (⊥ T).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InputError, RenderError
from .random import lowbias32
from .scene import SCHEMA, register_section

# --------------------------------------------------------------------------------------------------
# The [shading] section: every parameter once. name -> (type, default, (min, max) or None, meaning)
# (min/max inclusive; None = unbounded on that side). Maps are image paths relative to the scene file.

PARAMS: dict[str, tuple] = {
    "kd": ("float", 1.0, (0.0, None),
           "diffuse weight: the diffuse pass is light × kd × max(0, N_blend·L)"),
    "ks": ("float", 0.35, (0.0, None),
           "primary specular strength (sharp lobe, the light's colour; Marschner's R)"),
    "primary_exponent": ("float", 120.0, (1.0, 10000.0),
                         "Kajiya-Kay exponent p of the primary lobe (larger: sharper)"),
    "primary_shift": ("float", 0.1, (-2.0, 2.0),
                      "tangent shift s of the primary lobe, T' = normalize(T + s·N); s > 0 moves the "
                      "lobe toward the root by 2·atan(s) (0.1 ≈ 11°)"),
    "secondary_ks": ("float", 0.2, (0.0, None),
                     "secondary specular strength (broad lobe, tinted by the hair colour; Marschner's TRT)"),
    "secondary_exponent": ("float", 24.0, (1.0, 10000.0),
                           "Kajiya-Kay exponent p of the secondary lobe"),
    "secondary_shift": ("float", -0.15, (-2.0, 2.0),
                        "tangent shift of the secondary lobe; s < 0 moves it toward the tip (-0.15 ≈ 17°)"),
    "secondary_tint": ("colour", [1.0, 1.0, 1.0], (0.0, None),
                       "linear RGB multiplying the hair colour in the secondary lobe"),
    "noise_low_frequency": ("float", 3.0, (0.0, None),
                            "low-frequency colour noise: cells per unit of surface uv (vast areas alike)"),
    "noise_low_weight": ("float", 0.3, (0.0, 1.0),
                         "weight of the low-frequency noise colour mixed into the hair colour"),
    "noise_high_frequency": ("float", 400.0, (0.0, None),
                             "high-frequency colour noise: cells per unit of surface uv (hair to hair)"),
    "noise_high_weight": ("float", 0.25, (0.0, 1.0),
                          "weight of the high-frequency noise colour mixed into the hair colour"),
    "noise_seed": ("int", 0, (0, 2**31 - 1), "seed of both noise lattices"),
    "random_colour": ("float", 0.1, (0.0, 1.0),
                      "per-hair brightness variation: colour × (1 + a·(2r − 1)), r the hair's random"),
    "random_shift": ("float", 0.05, (0.0, 2.0),
                     "per-hair jitter added to both tangent shifts: ± this much, uniform"),
    "colour_map": ("str", None, None,
                   "image multiplying the hair colour, by surface uv (8/16-bit: sRGB, decoded to linear)"),
    "ks_map": ("str", None, None, "image whose red channel multiplies ks and secondary_ks, by surface uv"),
    "shift_map": ("str", None, None,
                  "image whose red channel m adds shift_map_scale·(m − 0.5) to both shifts, by surface uv"),
    "shift_map_scale": ("float", 0.2, (0.0, 4.0), "how far shift_map moves the shifts"),
    "diffuse_map": ("str", None, None, "image whose red channel multiplies kd, by surface uv"),
}

MAPS = ("colour_map", "ks_map", "shift_map", "diffuse_map")
_MAP_FLAG = {"colour_map": 1, "ks_map": 2, "shift_map": 4, "diffuse_map": 8}
_SAMPLER = {"colour_map": "hp_colour_map", "ks_map": "hp_ks_map", "shift_map": "hp_shift_map",
            "diffuse_map": "hp_diffuse_map", "skin": "hp_skin_texture"}
MAX_LIGHTS = 16  # HP_MAX_LIGHTS in lights.glsl


def _range_text(rng) -> str:
    if rng is None:
        return ""
    lo, hi = rng
    if hi is None:
        return f" (>= {lo})"
    return f" (in [{lo}, {hi}])"


def check_section(table: dict, path=None) -> None:
    """Check the ranges of a filled-in ``[shading]`` table; raise InputError naming the key and the fix."""
    for key, (kind, _, rng, _) in PARAMS.items():
        value = table.get(key)
        if rng is None or value is None:
            continue
        lo, hi = rng
        for x in (value if isinstance(value, list) else [value]):
            if (lo is not None and x < lo) or (hi is not None and x > hi):
                raise InputError(f"[shading] {key} = {value!r}: out of range{_range_text(rng)}; "
                                 f"set it within the range (default {PARAMS[key][1]!r})", path)


register_section("shading", {k: (kind, default, meaning + _range_text(rng))
                             for k, (kind, default, rng, meaning) in PARAMS.items()}, check_section)


def _field(name):
    default = PARAMS[name][1]
    return (name, object, dataclasses.field(default=tuple(default) if isinstance(default, list) else default))


Shading = dataclasses.make_dataclass("Shading", [_field(k) for k in PARAMS], frozen=True)
Shading.__doc__ = "The [shading] parameters (see PARAMS for each one's type, default, range, meaning)."
Shading.__module__ = __name__


def shading_from_table(table: dict | None, base: Path | str | None = None):
    """A :class:`Shading` from a ``[shading]`` table (as the scene holds it); map paths resolved against ``base``."""
    from .scene import check_table

    table = check_table("<shading>", "shading", {k: v for k, v in (table or {}).items() if v is not None},
                        {k: (kind, d, m) for k, (kind, d, _, m) in PARAMS.items()})
    check_section(table)
    for k in MAPS:
        if table[k] and base is not None:
            table[k] = str(Path(base) / table[k])
    return Shading(**{k: tuple(v) if isinstance(v, list) else v for k, v in table.items()})


def shading_from_scene(scene):
    """The scene's shading parameters (defaults where ``[shading]`` is absent)."""
    return shading_from_table(scene.sections.get("shading"), Path(scene.path).parent if scene.path else None)


# --------------------------------------------------------------------------------------------------
# numpy twins of the GLSL (float32, broadcasting over leading dimensions)

F = np.float32


def _dot(a, b):
    return np.sum(a * b, axis=-1)


def _normalize(a):
    return (a / np.linalg.norm(a, axis=-1, keepdims=True)).astype(F)


def _u32(x):
    return np.asarray(x).astype(np.uint32)


# noise.glsl

def hash_u32(x):
    """``hp_hash``: lowbias32 (Chris Wellons) on uint32, wrapping like GLSL's uint."""
    return lowbias32(_u32(x))


def hash01(h):
    """``hp_hash01``: the top 24 bits of a hash as a float in [0, 1)."""
    return ((_u32(h) >> np.uint32(8)).astype(F) * F(1.0 / 16777216.0)).astype(F)


def cell_value(cx, cy, seed):
    """``hp_cell_value``: one uniform value in [0, 1) per integer cell (cx, cy) and seed."""
    cx, cy = np.asarray(cx).astype(np.int32), np.asarray(cy).astype(np.int32)
    return hash01(hash_u32(cx.astype(np.uint32) ^ hash_u32(cy.astype(np.uint32) ^ hash_u32(seed))))


def value_noise(p, seed):
    """``hp_value_noise``: 2-D value noise at ``p`` (..., 2), quintic fade, in [0, 1]."""
    p = np.asarray(p, F)
    i = np.floor(p)
    f = (p - i).astype(F)
    c = i.astype(np.int32)
    u = (f * f * f * (f * (f * F(6) - F(15)) + F(10))).astype(F)
    x, y = c[..., 0], c[..., 1]
    a, b = cell_value(x, y, seed), cell_value(x + 1, y, seed)
    d, e = cell_value(x, y + 1, seed), cell_value(x + 1, y + 1, seed)
    ux, uy = u[..., 0], u[..., 1]
    lo = a + (b - a) * ux
    hi = d + (e - d) * ux
    return (lo + (hi - lo) * uy).astype(F)


# hair_colour.glsl

def colour_noise(uv, freq, weight, seed):
    """``hp_colour_noise``: (1 + w_lo(2n_lo − 1))(1 + w_hi(2n_hi − 1)) at surface uv (..., 2)."""
    uv = np.asarray(uv, F)
    seed = int(seed)
    lo = value_noise(uv * F(freq[0]), (2 * seed) & 0xFFFFFFFF)
    hi = value_noise(uv * F(freq[1]), (2 * seed + 1) & 0xFFFFFFFF)
    return ((1 + F(weight[0]) * (2 * lo - 1)) * (1 + F(weight[1]) * (2 * hi - 1))).astype(F)


def hair_variation(r, amount):
    """``hp_hair_variation``: 1 + amount (2r − 1)."""
    return (1 + F(amount) * (2 * np.asarray(r, F) - 1)).astype(F)


def hair_colour_at(root_colour, tip_colour, v, uv, r, freq, weight, seed, variation):
    """``hp_hair_colour_at``: mix(root, tip, v) × noise × per-hair variation."""
    v = np.clip(np.asarray(v, F), 0, 1)[..., None]
    base = np.asarray(root_colour, F) * (1 - v) + np.asarray(tip_colour, F) * v
    k = colour_noise(uv, freq, weight, seed) * hair_variation(r, variation)
    return (base * k[..., None]).astype(F)


# kajiya_kay.glsl

def shift_tangent(T, N, s):
    """``hp_shift_tangent``: normalize(T + s N); s > 0 moves the lobe toward the root."""
    return _normalize(np.asarray(T, F) + np.asarray(s, F)[..., None] * np.asarray(N, F))


def kk_cone_cosine(T, L, E):
    """``hp_kk_cone_cosine``: sin(T,L) sin(T,E) − (T·L)(T·E) = cos(θi + θr)."""
    tl = np.clip(_dot(T, L), -1, 1)
    te = np.clip(_dot(T, E), -1, 1)
    return (np.sqrt(1 - tl * tl) * np.sqrt(1 - te * te) - tl * te).astype(F)


def kk_specular(T, L, E, p):
    """``hp_kk_specular``: max(0, cos(θi + θr))^p."""
    return np.power(np.maximum(kk_cone_cosine(T, L, E), 0), np.asarray(p, F)).astype(F)


def kk_diffuse(T, L):
    """``hp_kk_diffuse``: sin(T, L)."""
    tl = np.clip(_dot(T, L), -1, 1)
    return np.sqrt(1 - tl * tl).astype(F)


# blended_normal.glsl

_ASIN = [F(c) for c in (-0.0012624911, 0.0066700901, -0.0170881256, 0.0308918810, -0.0501743046,
                          0.0889789874, -0.2145988016, 1.5707963050)]


def asin01(x):
    """``hp_asin01``: asin on [0, 1] to 2e-8 (Abramowitz & Stegun 4.4.46), as the GLSL evaluates it."""
    x = np.asarray(x, F)
    p = np.full(x.shape, _ASIN[0], F)
    for c in _ASIN[1:]:
        p = p * x + c
    return (F(1.57079632679) - np.sqrt(F(1) - x) * p).astype(F)


def stand_weight(T, S):
    """``hp_stand_weight``: the hair's angle above the skin over π/2 (0 flat, 1 standing)."""
    return (asin01(np.clip(np.abs(_dot(T, S)), 0, 1)) * F(2 / np.pi)).astype(F)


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
    return np.maximum(_dot(blended_normal(T, S, L), L), 0).astype(F)


# lights.glsl

def _cones(light) -> tuple[float, float]:
    """(cos outer half-angle, cos inner half-angle) of a spot."""
    outer = np.radians(light.cone_angle) / 2
    inner = max(outer - np.radians(light.penumbra), 0.0)
    return float(np.cos(outer)), float(np.cos(inner))


def light_dir(light, P):
    """``hp_light_dir``: unit vector from P (..., 3) toward ``light`` (a scene Light)."""
    P = np.asarray(P, F)
    if light.type == "spot":
        d = np.asarray(light.position, F) - P
        n = np.linalg.norm(d, axis=-1, keepdims=True)
        axis = _normalize(np.asarray(light.direction, F))
        return np.where(n > 0, d / np.where(n > 0, n, 1), -axis).astype(F)
    return np.broadcast_to(-_normalize(np.asarray(light.direction, F)), P.shape).astype(F)


def light_cone_factor(light, L):
    """``hp_light_cone_factor``: smoothstep(cos outer, cos inner, cos angle) of a spot; 1 if distant."""
    L = np.asarray(L, F)
    if light.type != "spot":
        return np.ones(L.shape[:-1], F)
    c = -_dot(L, _normalize(np.asarray(light.direction, F)))
    k0, k1 = _cones(light)
    if k1 - k0 <= 1e-7:
        return (c >= k0).astype(F)
    t = np.clip((c - k0) / (k1 - k0), 0, 1)
    return (t * t * (3 - 2 * t)).astype(F)


def light_radiance(light, P, L):
    """``hp_light_radiance``: colour × intensity × cone factor, (..., 3)."""
    lc = np.asarray(light.colour, F) * F(light.intensity)
    return (lc * light_cone_factor(light, L)[..., None]).astype(F)


# maps (GL conventions: texel centres at (i + ½)/W, repeat wrap, row 0 = v 0 = the image's bottom)

def sample_map(image, uv):
    """Bilinear lookup of ``image`` (H, W, C) float32, row 0 at v = 0, at uv (..., 2), repeating."""
    img = np.asarray(image, F)
    h, w = img.shape[:2]
    uv = np.asarray(uv, F)
    x = uv[..., 0] * w - 0.5
    y = uv[..., 1] * h - 0.5
    x0, y0 = np.floor(x), np.floor(y)
    fx, fy = (x - x0)[..., None], (y - y0)[..., None]
    x0, y0 = x0.astype(np.int64), y0.astype(np.int64)
    x1, y1 = (x0 + 1) % w, (y0 + 1) % h
    x0, y0 = x0 % w, y0 % h
    top = img[y0, x0] * (1 - fx) + img[y0, x1] * fx
    bot = img[y1, x0] * (1 - fx) + img[y1, x1] * fx
    return (top * (1 - fy) + bot * fy).astype(F)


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
        return sample_map(maps[name], uv)
    return np.broadcast_to(np.asarray(none, F), np.shape(uv)[:-1] + (len(none),))


def hair_colour(s: HairSample, shading=None, maps: dict | None = None):
    """``hp_hair_colour``: (n, 3) the colour pass. ``maps``: name → (H, W, C) image as load_maps gives."""
    sh = shading or Shading()
    c = hair_colour_at(s.root_colour, s.tip_colour, s.v, s.uv, s.rand,
                       (sh.noise_low_frequency, sh.noise_high_frequency),
                       (sh.noise_low_weight, sh.noise_high_weight), sh.noise_seed, sh.random_colour)
    return (c * _map_or(maps, "colour_map", s.uv, (1, 1, 1))[..., :3]).astype(F)


def ribbon_normal(s: HairSample):
    """``hp_ribbon_normal``: the part of E ⊥ T (the camera-facing ribbon's normal)."""
    n = s.E - _dot(s.E, s.T)[..., None] * s.T
    ln = np.linalg.norm(n, axis=-1, keepdims=True)
    return np.where(ln > 1e-6, n / np.where(ln > 1e-6, ln, 1), cylinder_normal(s.T, s.S, s.S)).astype(F)


def shift_offset(s: HairSample, shading=None, maps: dict | None = None):
    """``hp_shift_offset``: per-hair jitter plus the shift map, added to both shifts."""
    sh = shading or Shading()
    r2 = hash01(hash_u32((np.asarray(s.rand, F) * F(16777216.0)).astype(np.uint32)))
    m = _map_or(maps, "shift_map", s.uv, (0.5,))[..., 0]
    return (F(sh.random_shift) * (2 * r2 - 1) + F(sh.shift_map_scale) * (m - F(0.5))).astype(F)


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
    return diffuse.astype(F), (Lc * (ksm[..., None] * spec)).astype(F)


# skin_shading.glsl

def skin_albedo(uv, skin: dict | None = None, maps: dict | None = None):
    """``hp_skin_albedo``: the [skin] texture at uv if loaded (maps['skin']), else [skin] colour."""
    if maps and maps.get("skin") is not None:
        return sample_map(maps["skin"], uv)[..., :3]
    colour = (skin or {}).get("colour") or SCHEMA["skin"]["colour"][1]
    return np.broadcast_to(np.asarray(colour, F), np.shape(uv)[:-1] + (3,)).astype(F)


def skin_diffuse(P, N, light):
    """``hp_skin_diffuse``: Lc × max(0, N·L), no albedo."""
    L = light_dir(light, P)
    return (light_radiance(light, P, L) * np.maximum(_dot(N, L), 0)[..., None]).astype(F)


def shade_skin(P, N, uv, light, skin: dict | None = None, maps: dict | None = None):
    """``hp_shade_skin``: albedo × Lc × max(0, N·L)."""
    return (skin_albedo(uv, skin, maps) * skin_diffuse(P, N, light)).astype(F)


# --------------------------------------------------------------------------------------------------
# images for the maps

def read_image(path, colour: bool) -> np.ndarray:
    """An image as (H, W, 4) float32 linear RGBA with row 0 at the BOTTOM (GL, uv v = 0).

    8/16-bit files: a colour image is sRGB (decoded with colour-science), a data map is value / max.
    EXR and float files are taken as linear. Grey images are repeated into RGB; alpha is kept or 1.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError("no such image (a [shading] or [skin] map)", path)
    if path.suffix.lower() == ".exr":
        from . import exr

        layers = exr.read(path).layers
        img = layers.get("") if "" in layers else next(iter(layers.values()), None)
        if img is None:
            raise InputError("the EXR has no channels", path)
        img = np.asarray(img, F)
    else:
        import skimage.io

        try:
            raw = skimage.io.imread(str(path))
        except Exception as e:
            raise InputError(f"not a readable image ({e}); use PNG, JPEG, TIFF or EXR", path) from e
        if np.issubdtype(raw.dtype, np.integer):
            img = raw.astype(F) / F(np.iinfo(raw.dtype).max)
            if colour:
                import warnings

                with warnings.catch_warnings():   # colour-science warns that matplotlib is absent
                    warnings.simplefilter("ignore")
                    import colour as colour_science
                rgb = img[..., :3] if img.ndim == 3 else img
                rgb = np.asarray(colour_science.cctf_decoding(rgb, function="sRGB"), F)
                img = np.concatenate([rgb, img[..., 3:]], -1) if img.ndim == 3 else rgb
        else:
            img = raw.astype(F)
    if img.ndim == 2:
        img = img[..., None]
    if img.ndim != 3 or img.shape[2] not in (1, 2, 3, 4):
        raise InputError(f"image of shape {img.shape}: expected grey, RGB or RGBA", path)
    c = img.shape[2]
    if c in (1, 2):
        img = np.concatenate([np.repeat(img[..., :1], 3, -1), img[..., 1:2] if c == 2 else np.ones_like(img[..., :1])], -1)
    elif c == 3:
        img = np.concatenate([img, np.ones_like(img[..., :1])], -1)
    return np.ascontiguousarray(img[::-1], F)


def load_maps(shading=None, skin: dict | None = None) -> dict[str, np.ndarray]:
    """The images of the shading's maps and of the skin's texture: name → (H, W, 4), row 0 = v 0."""
    sh = shading or Shading()
    out = {}
    for name in MAPS:
        p = getattr(sh, name)
        if p:
            out[name] = read_image(p, colour=(name == "colour_map"))
    if skin and skin.get("texture"):
        out["skin"] = read_image(skin["texture"], colour=True)
    return out


class ShadingMaps:
    """GL textures of the maps (bilinear, repeating, level 0); a 1×1 white texture stands in for absent ones.

    ``images``: name → (H, W, 4) float32 as :func:`load_maps` gives (``colour_map``, ``ks_map``,
    ``shift_map``, ``diffuse_map``, ``skin``). Release with :meth:`release` (or use as a context manager).
    """

    def __init__(self, ctx, images: dict[str, np.ndarray] | None = None):
        self.ctx = ctx
        self.images = dict(images or {})
        self.textures = {}
        for name, img in self.images.items():
            if name not in _SAMPLER:
                raise RenderError(f"unknown shading map '{name}' (known: {', '.join(_SAMPLER)})")
            self.textures[name] = self._texture(img)
        self._white = self._texture(np.ones((1, 1, 4), F))

    @classmethod
    def from_scene(cls, ctx, scene, shading=None) -> "ShadingMaps":
        return cls(ctx, load_maps(shading or shading_from_scene(scene), scene.skin))

    def _texture(self, img):
        img = np.ascontiguousarray(img, F)
        tex = self.ctx.texture((img.shape[1], img.shape[0]), img.shape[2], img.tobytes(), dtype="f4")
        import moderngl

        tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
        tex.repeat_x = tex.repeat_y = True
        return tex

    @property
    def flags(self) -> int:
        return sum(_MAP_FLAG[n] for n in self.textures if n in _MAP_FLAG)

    def bind(self, program, first_unit: int = 0) -> int:
        """Bind each sampler the program uses to a unit from ``first_unit``; return the next free unit."""
        unit = first_unit
        for name, sampler in _SAMPLER.items():
            if sampler not in program:
                continue
            self.textures.get(name, self._white).use(unit)
            program[sampler].value = unit
            unit += 1
        _set(program, "hp_map_flags", self.flags)
        _set(program, "hp_skin_has_texture", "skin" in self.textures)
        return unit

    def release(self):
        for t in list(self.textures.values()) + [self._white]:
            t.release()
        self.textures = {}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()


# --------------------------------------------------------------------------------------------------
# uniforms

def _set(program, name, value):
    if name in program:
        program[name].value = value


def _set_array(program, name, rows, dtype):
    if name not in program:
        return
    u = program[name]
    n = u.array_length
    a = np.zeros((n,) + np.shape(rows)[1:], dtype)
    k = min(n, len(rows))
    if k:
        a[:k] = np.asarray(rows, dtype)[:k]
    u.write(a.tobytes())


def light_arrays(lights) -> dict[str, np.ndarray]:
    """The lights as the arrays lights.glsl declares (before padding to HP_MAX_LIGHTS)."""
    n = len(lights)
    out = {"hp_light_type": np.zeros(n, np.int32), "hp_light_to": np.zeros((n, 3), F),
           "hp_light_position": np.zeros((n, 3), F), "hp_light_axis": np.zeros((n, 3), F),
           "hp_light_colour": np.zeros((n, 3), F), "hp_light_cone": np.zeros((n, 2), F)}
    for i, l in enumerate(lights):
        d = np.asarray(l.direction, float)
        d = d / np.linalg.norm(d)
        out["hp_light_type"][i] = 1 if l.type == "spot" else 0
        out["hp_light_to"][i] = -d
        out["hp_light_position"][i] = l.position
        out["hp_light_axis"][i] = d
        out["hp_light_colour"][i] = np.asarray(l.colour, float) * l.intensity
        out["hp_light_cone"][i] = _cones(l) if l.type == "spot" else (1.0, 1.0)
    return out


def set_uniforms(program, shading=None, lights=(), camera=None, maps: ShadingMaps | None = None,
                 skin: dict | None = None, first_unit: int = 0) -> int:
    """Fill the uniforms of hair_shading.glsl, skin_shading.glsl and lights.glsl that ``program`` uses.

    ``shading``: a :class:`Shading` (or a ``[shading]`` table, or None for the defaults); ``lights``: the
    scene's :class:`~hairpass.scene.Light` s, at most HP_MAX_LIGHTS; ``camera``: the scene's Camera (its
    position is the eye); ``maps``: a :class:`ShadingMaps` (None: no maps, white stand-ins bound);
    ``skin``: the scene's ``[skin]`` table (its colour). Samplers take units from ``first_unit``;
    returns the next free unit.
    """
    sh = shading if isinstance(shading, Shading) else shading_from_table(shading)
    lights = list(lights)
    cap = program["hp_light_colour"].array_length if "hp_light_colour" in program else MAX_LIGHTS
    if len(lights) > cap:
        raise RenderError(f"{len(lights)} lights, but the shader holds at most {cap} (HP_MAX_LIGHTS): "
                          f"render the lights in groups, or compile with a larger HP_MAX_LIGHTS")
    _set(program, "hp_n_lights", len(lights))
    for name, rows in light_arrays(lights).items():
        _set_array(program, name, rows, np.int32 if name == "hp_light_type" else F)
    scalars = {"hp_kd": sh.kd, "hp_ks": sh.ks, "hp_primary_exponent": sh.primary_exponent,
               "hp_primary_shift": sh.primary_shift, "hp_secondary_ks": sh.secondary_ks,
               "hp_secondary_exponent": sh.secondary_exponent, "hp_secondary_shift": sh.secondary_shift,
               "hp_random_colour": sh.random_colour, "hp_random_shift": sh.random_shift,
               "hp_shift_map_scale": sh.shift_map_scale}
    for name, value in scalars.items():
        _set(program, name, float(value))
    _set(program, "hp_secondary_tint", tuple(float(x) for x in sh.secondary_tint))
    _set(program, "hp_noise_frequency", (float(sh.noise_low_frequency), float(sh.noise_high_frequency)))
    _set(program, "hp_noise_weight", (float(sh.noise_low_weight), float(sh.noise_high_weight)))
    _set(program, "hp_noise_seed", int(sh.noise_seed))
    if camera is not None:
        _set(program, "hp_eye_position", tuple(float(x) for x in camera.position))
    colour = (skin or {}).get("colour") or SCHEMA["skin"]["colour"][1]
    _set(program, "hp_skin_colour", tuple(float(x) for x in colour))
    if maps is None:
        maps = _stand_in(program.ctx)
    return maps.bind(program, first_unit)


_STAND_INS: dict[int, tuple] = {}


def _stand_in(ctx) -> ShadingMaps:
    """One map-less ShadingMaps per context (its white texture), so unused samplers never clash."""
    key = id(ctx)
    hit = _STAND_INS.get(key)
    if hit is None or hit[0] is not ctx:
        hit = _STAND_INS[key] = (ctx, ShadingMaps(ctx))
    return hit[1]


def parameter_table() -> str:
    """The [shading] parameters as a Markdown table (docs/shading.md holds it; a test keeps them equal)."""
    lines = ["| key | type | default | range | meaning |", "|---|---|---|---|---|"]
    for key, (kind, default, rng, meaning) in PARAMS.items():
        if rng is None:
            r = "path" if kind == "str" else ""
        else:
            lo, hi = (f"{x:g}" if isinstance(x, float) else x for x in rng)
            r = f"≥ {lo}" if hi is None else f"[{lo}, {hi}]"
        d = "—" if default is None else (f"{default}" if not isinstance(default, float) else f"{default:g}")
        lines.append(f"| `{key}` | {kind} | {d} | {r} | {meaning} |")
    return "\n".join(lines) + "\n"
