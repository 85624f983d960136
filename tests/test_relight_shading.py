"""The `shading` layer (per-hair shift offset, diffuse-map and ks-map factors) and Relight's use of it."""

import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from comp.image import planes
from comp.nodes.relight import Relight
from hairpass import exr, image, shading
from hairpass import scene as scene_mod
from hairpass.model import Hairs
from hairpass.render import passes, render_frame
from hairpass.render.uniforms import load_maps

ROOT = Path(__file__).resolve().parents[1]
LIGHT = {"name": "key", "direction": [-0.3, -0.5, -1.0], "intensity": 1.5, "colour": [1.0, 0.9, 0.8]}
LOBES = {"kd": 0.8, "ks": 0.5, "primary_exponent": 20.0, "primary_shift": 0.1,
         "secondary_ks": 0.3, "secondary_exponent": 8.0, "secondary_shift": -0.15}


def make_scene(tmp_path, layers=None, **shade):
    rng = np.random.default_rng(5)
    maps = {}
    for name in ("ks_map", "shift_map", "diffuse_map"):   # small data maps (red channel read)
        exr.write(tmp_path / f"{name}.exr", {"Y": rng.uniform(0.2, 1.0, (4, 4, 1)).astype(np.float32)})
        maps[name] = str(tmp_path / f"{name}.exr")
    raw = {"camera": {"position": [0.0, 0.0, 4.0], "look_at": [0.0, 0.0, 0.0], "fov": 30.0,
                      "resolution": [64, 48]},
           "light": [{**LIGHT, "shadow": "none"}],
           "shading": {**LOBES, "random_shift": 0.3, **maps, "shift_map_scale": 0.4, **shade}}
    if layers is not None:
        raw["render"] = {"layers": layers}
    return scene_mod.from_dict(raw)


def hairs():
    """Seven straight hairs, well apart (one fragment a pixel), each its own tilt, rand and uv."""
    rng = np.random.default_rng(8)
    P = []
    for i, y in enumerate(np.linspace(-0.7, 0.7, 7)):
        a = np.array([-0.8, y, 0.0])
        b = np.array([0.8, y + 0.08 * (i - 3) / 3, 0.6 * (i - 3) / 3])
        P.append([a + (b - a) * k / 3 for k in range(4)])
    return Hairs.from_arrays(np.array(P, np.float32), width=[0.05, 0.05], opacity=[1.0, 1.0],
                             colour=rng.uniform(0.2, 0.9, (7, 2, 3)),
                             surface_normal=np.tile(np.float32([0, 0.6, 0.8]), (7, 1)),
                             surface_uv=rng.uniform(0, 1, (7, 2)).astype(np.float32),
                             rand=rng.uniform(0, 1, 7).astype(np.float32))


def nearest_hair(h, X):
    """Index of the hair whose centre line (a segment: they are straight) is nearest each point X."""
    a, b = h.P[:, 0].astype(np.float64), h.P[:, 3].astype(np.float64)
    ab = b - a
    t = np.clip(np.einsum("nhk,hk->nh", X[:, None] - a, ab) / np.sum(ab * ab, -1), 0, 1)
    d = np.linalg.norm(X[:, None] - (a + t[..., None] * ab), axis=-1)
    return np.argmin(d, axis=1), np.min(d, axis=1)


def relight(img, with_shading=True):
    layers = {k: v for k, v in img.layers.items() if k and (with_shading or k != "shading")}
    p = planes(img.layers[""], **layers)
    p.meta.update(img.meta)
    return Relight(light="key", direction=LIGHT["direction"], intensity=LIGHT["intensity"],
                   colour=LIGHT["colour"], **LOBES).apply(in_=p)


def test_channel_table_and_shader_defines_agree():
    src = (ROOT / "glsl" / "render_resolve.comp.glsl").read_text()
    d = {k: int(v) for k, v in re.findall(r"#define HP_C_(\w+) (\d+)", src)}
    assert d.pop("BEAUTY") == passes.HAIR[""][0]
    assert d.pop("LIGHT") == passes.LIGHT_BASE
    assert {k.lower(): v for k, v in d.items()} == {k: c for k, (c, _) in passes.HAIR.items() if k}
    assert re.search(r"#define HP_CHANNELS \((\d+) \+ (\d+) \* HP_NLIGHTS\)", src).groups() == (
        str(passes.LIGHT_BASE), str(passes.PER_LIGHT))
    ends = sorted(c + n for c, n in passes.HAIR.values())
    assert ends[-1] == passes.LIGHT_BASE


def test_shading_layer_is_the_hairs_offset_and_map_factors(gl, tmp_path):
    sc = make_scene(tmp_path)
    h = hairs()
    img = render_frame(sc, ctx=gl, hairs=h)
    A = img.layers[""][..., 3]
    m = A > 0
    assert m.sum() > 200
    k = img.layers["shading"][m] / A[m][:, None]
    X = (img.layers["position"][m] / A[m][:, None]).astype(np.float64)
    which, dist = nearest_hair(h, X)
    assert dist.max() < 0.02 and len(set(which)) == 7

    sh = sc.shading
    maps = load_maps(sh)
    n = len(h.P)
    s = shading.HairSample(P=h.P[:, 0], T=np.tile(np.float32([1, 0, 0]), (n, 1)), E=np.tile(np.float32([0, 0, 1]), (n, 1)),
                           S=h.surface_normal, v=np.zeros(n, np.float32), uv=h.surface_uv, rand=h.rand,
                           root_colour=h.colour[:, 0], tip_colour=h.colour[:, 1])
    want = np.stack([shading.shift_offset(s, sh, maps),
                     image.sample(maps["diffuse_map"], h.surface_uv)[:, 0],
                     image.sample(maps["ks_map"], h.surface_uv)[:, 0]], -1)
    np.testing.assert_allclose(k, want[which], atol=2e-5)
    assert np.ptp(want[:, 0]) > 0.1 and np.ptp(want[:, 2]) > 0.1   # the values differ hair to hair


def test_relight_with_the_shading_layer_reproduces_the_render_and_without_it_does_not(gl, tmp_path):
    img = render_frame(make_scene(tmp_path), ctx=gl, hairs=hairs())
    L = img.layers
    assert L["specular_key"].max() > 0.05 and L["diffuse_key"].max() > 0.1
    out = relight(img)
    np.testing.assert_allclose(out.layer("diffuse_key"), L["diffuse_key"], atol=1e-4)
    np.testing.assert_allclose(out.layer("specular_key"), L["specular_key"], atol=1e-4)

    old = relight(img, with_shading=False)   # no jitter, no maps: the gap the layer closes
    assert np.abs(old.layer("specular_key") - L["specular_key"]).max() > 0.02
    assert np.abs(old.layer("diffuse_key") - L["diffuse_key"]).max() > 0.02


@pytest.mark.parametrize("layers", [["tangent", "position", "normal", "v"], ["tangent", "v"]])
def test_layers_without_shading_give_the_old_channel_set(gl, tmp_path, layers):
    sc = make_scene(tmp_path, layers=layers)
    img = render_frame(sc, ctx=gl, hairs=hairs())
    old = ["", "colour", "depth", "diffuse_key", "specular_key", "shadow_key"] + layers
    assert list(img.layers) == old
    default = render_frame(make_scene(tmp_path), ctx=gl, hairs=hairs())
    assert list(default.layers) == old[:6] + ["tangent", "position", "normal", "v", "shading"]
    for name in img.layers:   # the extra layer changes none of the others
        assert np.array_equal(img.layers[name], default.layers[name]), name
    path = tmp_path / "f.exr"
    exr.write(path, default.layers)
    assert {"shading.R", "shading.G", "shading.B"} <= set(exr.layer_names(path))
    assert np.array_equal(exr.read(path).layers["shading"], default.layers["shading"])


GROUP_B = {"ks": 1.2, "primary_shift": -0.2, "primary_exponent": 60.0, "secondary_tint": [0.2, 0.5, 1.0]}


def groups_scene(layers):
    return scene_mod.from_dict({
        "camera": {"position": [0.0, 0.0, 4.0], "look_at": [0.0, 0.0, 0.0], "fov": 30.0, "resolution": [64, 48]},
        "light": [{**LIGHT, "shadow": "none"}],
        "shading": {**LOBES, "random_shift": 0.3},
        "hair": [{"name": "fur", "curves": ["a.hair"]}, {"name": "mane", "curves": ["b.hair"], "shading": GROUP_B}],
        "render": {"layers": layers}})


def test_relight_shades_each_group_with_its_own_lobes(gl):
    """Two groups, the second with lobes of its own ([hair.shading]): the render's diffuse and specular
    rebuilt per group where one hair covers a pixel; with groups = false (one set of lobes) the second
    group's pixels are off; without a Cryptomatte in the file, one set of lobes (and a warning)."""
    h = hairs()
    parts = [h.take(slice(0, 4)), h.take(slice(4, 7))]
    sc = groups_scene(["tangent", "position", "normal", "v", "shading", "cryptomatte"])
    img = render_frame(sc, ctx=gl, hairs=parts)
    assert img.meta["hairGroupShading"] and "mane" in img.meta["hairGroupShading"]
    L = img.layers
    out = relight(img)
    np.testing.assert_allclose(out.layer("diffuse_key"), L["diffuse_key"], atol=1e-4)
    np.testing.assert_allclose(out.layer("specular_key"), L["specular_key"], atol=1e-4)
    p = planes(L[""], **{k: v for k, v in L.items() if k})
    p.meta.update(img.meta)
    one = Relight(light="key", direction=LIGHT["direction"], intensity=LIGHT["intensity"], colour=LIGHT["colour"],
                  groups=False, **LOBES).apply(in_=p)
    assert np.abs(one.layer("specular_key") - L["specular_key"]).max() > 0.05
    bare = render_frame(groups_scene(["tangent", "position", "normal", "v", "shading"]), ctx=gl, hairs=parts)
    np.testing.assert_allclose(relight(bare).layer("specular_key"), one.layer("specular_key"), atol=1e-6)


def test_where_groups_mix_relight_weights_each_groups_shading_by_its_matte(gl):
    """Crossing hairs of two groups, each with lobes of its own: where they share a pixel, Relight is
    the sum of each group's own shading (a Relight with that group's lobes for every hair) weighted by
    the group's Cryptomatte share of A — not the second group's over the first's."""
    own = {"fur": {"ks": 0.9, "primary_exponent": 40.0}, "mane": {"ks": 0.2, "primary_shift": -0.25}}
    h = hairs()
    across = replace(h, P=h.P[..., [1, 0, 2]].copy())            # the same hairs turned 90°: they cross
    sc = scene_mod.from_dict({
        "camera": {"position": [0.0, 0.0, 4.0], "look_at": [0.0, 0.0, 0.0], "fov": 30.0, "resolution": [64, 48]},
        "light": [{**LIGHT, "shadow": "none"}], "shading": {**LOBES, "random_shift": 0.3},
        "hair": [{"name": g, "curves": [f"{g}.hair"], "shading": kv} for g, kv in own.items()],
        "render": {"layers": ["tangent", "position", "normal", "v", "shading", "cryptomatte"]}})
    img = render_frame(sc, ctx=gl, hairs=[h, across])
    p = planes(img.layers[""], **{k: v for k, v in img.layers.items() if k})
    p.meta.update(img.meta)
    light = dict(light="key", direction=LIGHT["direction"], intensity=LIGHT["intensity"], colour=LIGHT["colour"])
    got = Relight(**light, **LOBES).apply(in_=p).layer("specular_key")
    A = img.layers[""][..., 3:4]
    from hairpass import cryptomatte
    ranks = [img.layers[k].transpose(2, 0, 1) for k in sorted(img.layers) if k.startswith("CryptoHair")]
    want = np.zeros_like(got)
    for g, kv in own.items():
        f = np.divide(cryptomatte.matte(ranks, [g], planar=True)[..., None], A, out=np.zeros_like(A), where=A > 0)
        alone = Relight(**light, **{**LOBES, **kv}, groups=False).apply(in_=p).layer("specular_key")
        want += np.clip(f, 0, 1) * alone
    both = (cryptomatte.matte(ranks, ["fur"], planar=True) > 0.05) & (cryptomatte.matte(ranks, ["mane"], planar=True) > 0.05)
    assert both.sum() >= 10                                      # pixels the two groups share
    np.testing.assert_allclose(got, want, atol=2e-5)
    assert np.abs(got - want)[both].max() < 2e-5 and np.abs(want[both]).max() > 0.05
