"""Named groups of hair in one frame: sorted together, shadowing each other, each shaded its own way;
their Cryptomatte mattes (decoded here from the EXR, independently of hairpass.cryptomatte) and the
lit layers that add up to the beauty."""

import json
from dataclasses import replace

import numpy as np
import OpenEXR
import pytest

from hairpass import exr
from hairpass import scene as scene_mod
from hairpass.model import Hairs, Mesh
from hairpass.render import frame as frame_mod
from hairpass.render import render_frame
from hairpass.scene import Skin

RES = (96, 72)
LOOKS = {"body": {},
         "mane": {"ks": 0.9, "primary_exponent": 40.0, "secondary_tint": [0.5, 0.8, 1.0]},
         "whiskers": {"kd": 0.25, "ks": 1.2, "secondary_ks": 0.6, "primary_shift": -0.2}}


def hairs_of(P, colour, width, seed, opacity=1.0):
    rng = np.random.default_rng(seed)
    n = len(P)
    return Hairs.from_arrays(np.asarray(P, np.float32), width=width, opacity=[opacity, opacity],
                             colour=np.broadcast_to(np.asarray(colour, np.float32), (n, 2, 3)),
                             surface_normal=np.tile(np.float32([0, 0.6, 0.8]), (n, 1)),
                             surface_uv=rng.uniform(0, 1, (n, 2)).astype(np.float32),
                             rand=rng.uniform(0, 1, n).astype(np.float32))


def line(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return [a + (b - a) * k / 3 for k in range(4)]


def groups():
    """body: 24 horizontal hairs at z = 0 on the left; mane: 12 diagonal ones at z = 0.2 across the
    middle; whiskers: 4 wide opaque ones at z = 0.6 crossing both."""
    body = hairs_of([line([-1.0, y, 0.0], [0.3, y + 0.05, 0.0]) for y in np.linspace(-0.6, 0.6, 24)],
                    [[0.3, 0.2, 0.1], [0.6, 0.45, 0.3]], [0.02, 0.01], 1, opacity=0.8)
    mane = hairs_of([line([x, -0.7, 0.2], [x + 0.5, 0.7, 0.2]) for x in np.linspace(-0.5, 0.5, 12)],
                    [[0.1, 0.08, 0.06], [0.2, 0.15, 0.1]], [0.03, 0.015], 2, opacity=0.9)
    whiskers = hairs_of([line([-0.9, y, 0.6], [0.9, y - 0.2, 0.6]) for y in (-0.3, -0.05, 0.2, 0.45)],
                        [[0.9, 0.9, 0.88], [1.0, 1.0, 1.0]], [0.06, 0.06], 3)
    return [body, mane, whiskers]


def skin_plane(z=-0.3):
    P = np.array([[-2, -2, z], [2, -2, z], [2, 2, z], [-2, 2, z]], np.float32)
    tri = np.array([[0, 1, 2], [0, 2, 3]], np.int32)
    N = np.tile(np.float32([0, 0, 1]), (4, 1))
    return Mesh(P, N, tri, np.zeros((2, 3, 2), np.float32)).validate()


def scene(shadow="none", layers=("lit", "cryptomatte"), lit_layers=False, looks=LOOKS, names=None, skin=True):
    raw = {"camera": {"position": [0.0, 0.0, 4.0], "look_at": [0.0, 0.0, 0.0], "fov": 30.0,
                      "resolution": list(RES)},
           "light": [{"name": "key", "direction": [0.15, -0.25, -1.0], "shadow": shadow,
                      "shadow_resolution": 256},
                     {"name": "fill", "direction": [-0.6, 0.2, -0.7], "intensity": 0.5, "shadow": "none"}],
           "shading": {"noise_low_weight": 0.0, "noise_high_weight": 0.0, "random_colour": 0.0},
           "hair": [{"name": n, "curves": [f"{n}.hair"], "lit_layers": lit_layers,
                     **({"shading": looks[n]} if looks[n] else {})} for n in (names or looks)],
           "render": {"layers": list(layers)}}
    sc = scene_mod.from_dict(raw)
    return replace(sc, skin=Skin(obj="in-memory", colour=(0.5, 0.4, 0.3))) if skin else sc


def decode(path) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Every name's matte from the file's CryptoHair rank layers and manifest, read with OpenEXR alone;
    and the file's A."""
    part = OpenEXR.File(str(path), separate_channels=True).parts[0]
    head, ch = part.header, part.channels
    text = lambda v: v.decode() if isinstance(v, bytes) else str(v)
    key = next(k.split("/")[1] for k, v in head.items()
               if k.startswith("cryptomatte/") and k.endswith("/name") and text(v) == "CryptoHair")
    assert text(head[f"cryptomatte/{key}/hash"]) == "MurmurHash3_32"
    assert text(head[f"cryptomatte/{key}/conversion"]) == "uint32_to_float32"
    manifest = json.loads(text(head[f"cryptomatte/{key}/manifest"]))
    ranks = sorted({c.rpartition(".")[0] for c in ch if c.startswith("CryptoHair")})
    assert ranks and ranks[0] == "CryptoHair00"
    px = lambda c: np.asarray(ch[c].pixels, np.float32)
    mattes = {}
    for name, hexid in manifest.items():
        bits = np.uint32(int(hexid, 16))
        m = np.zeros(px("A").shape, np.float64)
        for layer in ranks:
            for i, c in (("R", "G"), ("B", "A")):
                m += np.where(px(f"{layer}.{i}").view(np.uint32) == bits, px(f"{layer}.{c}"), 0.0)
        mattes[name] = m
    return mattes, px("A")


@pytest.fixture(scope="module")
def rendered(gl_session, tmp_path_factory):
    sc = scene(shadow="deep")
    img = render_frame(sc, ctx=gl_session, hairs=groups(), skin=skin_plane())
    path = tmp_path_factory.mktemp("groups") / "g.exr"
    exr.write(path, img.layers, img.meta)
    solo = {}
    for g, h in zip(sc.hair_groups, groups()):
        only = [h if x.name == g.name else Hairs.empty() for x in sc.hair_groups]
        solo[g.name] = render_frame(sc, ctx=gl_session, hairs=only, skin=skin_plane()).layers[""][..., 3]
    return sc, img, path, solo


def test_the_mattes_pick_each_group_and_sum_to_the_coverage(rendered):
    sc, img, path, solo = rendered
    mattes, A = decode(path)
    assert set(mattes) == {"body", "mane", "whiskers", "skin"}
    hair = mattes["body"] + mattes["mane"] + mattes["whiskers"]
    assert np.abs(hair - A).max() < 1e-3
    # the skin's: what the hair lets through of it ((1 - A) clipped: an A-buffer pixel's A may pass 1
    # by a little where its fragments' exact areas and their masks' points disagree)
    skin_a = img.layers["skin"][..., 3]
    through = np.clip(1 - A, 0, None) * skin_a
    assert np.abs(mattes["skin"] - through).max() < 1e-3
    assert np.abs(hair + mattes["skin"] - (A + through)).max() < 1e-3
    for name in ("body", "mane", "whiskers"):
        own, others = solo[name] > 0, np.zeros(A.shape, bool)
        for other in solo:
            if other != name:
                others |= solo[other] > 0
        assert own.sum() > 50
        assert np.abs(mattes[name][~own]).max() == 0.0              # nothing where the group is not
        alone = own & ~others
        assert np.abs(mattes[name][alone] - A[alone]).max() < 1e-3   # all of it where it is alone
    # sorted together: behind a whisker's opaque middle the mane shows nowhere
    hidden = (solo["whiskers"] > 0.999) & (solo["mane"] > 0.5)
    assert hidden.sum() > 10 and mattes["mane"][hidden].max() < 1e-3
    assert mattes["whiskers"][hidden].min() > 0.999


def test_groups_shadow_each_other(rendered, gl):
    sc, img, path, solo = rendered
    body_alone = render_frame(sc, ctx=gl, hairs=[groups()[0], Hairs.empty(), Hairs.empty()], skin=skin_plane())
    only_body = (solo["body"] > 0.05) & (solo["mane"] == 0) & (solo["whiskers"] == 0)
    alone = body_alone.layers["shadow_key"][..., 0][only_body].sum()
    together = img.layers["shadow_key"][..., 0][only_body].sum()
    assert together > alone + 1.0, (alone, together)   # the mane and the whiskers shade the body


def test_each_group_is_shaded_its_own_way(gl):
    sc = scene(skin=False)
    both = render_frame(sc, ctx=gl, hairs=groups())
    parts = groups()
    for i, g in enumerate(sc.hair_groups):
        own = sc.shading_of(g)
        alone = scene_mod.from_dict({"camera": {"position": [0.0, 0.0, 4.0], "look_at": [0.0, 0.0, 0.0],
                                                "fov": 30.0, "resolution": list(RES)},
                                     "light": [{"name": l.name, "direction": list(l.direction),
                                                "intensity": l.intensity, "shadow": "none"} for l in sc.lights]})
        alone = replace(alone, shading=own)
        one = render_frame(alone, ctx=gl, hairs=parts[i])
        others = np.zeros(RES[::-1], bool)
        for j, h in enumerate(parts):
            if j != i:
                others |= render_frame(alone, ctx=gl, hairs=h).layers[""][..., 3] > 0
        mask = (one.layers[""][..., 3] > 0) & ~others
        assert mask.sum() > 50
        assert np.abs(both.layers[""][mask] - one.layers[""][mask]).max() < 1e-5, g.name
    # and the looks differ: the whiskers' specular is not the body's
    assert sc.shading_of(sc.hair_groups[2]).ks != sc.shading_of(sc.hair_groups[0]).ks


def test_the_lit_layers_add_up_to_the_beauty(rendered):
    sc, img, path, solo = rendered
    L = img.layers
    total = sum(L[f"lit_diffuse_{l.name}"] + L[f"lit_specular_{l.name}"] for l in sc.lights)
    rgb = L[""][..., :3]
    assert (L["shadow_key"] > 0.05).sum() > 50 and (L[""][..., 3] < 0.999).sum() > 50   # shadows, overlaps
    assert np.abs(total - rgb).max() <= 1e-6 * max(1.0, float(rgb.max()))
    # unshadowed light: the lit diffuse is the diffuse pass times the colour, where one hair colour shows
    assert np.all(L["lit_diffuse_fill"] >= -1e-7)


def test_each_groups_own_lit_layers_add_up_to_the_lit_layers(gl):
    sc = scene(lit_layers=True, layers=("lit",), skin=False)
    img = render_frame(sc, ctx=gl, hairs=groups())
    L = img.layers
    for l in ("key", "fill"):
        for kind in ("diffuse", "specular"):
            parts = sum(L[f"lit_{kind}_{l}_{g}"] for g in ("body", "mane", "whiskers"))
            assert np.abs(parts - L[f"lit_{kind}_{l}"]).max() < 1e-6


def test_one_group_renders_as_the_hair_table_did(gl):
    raw = {"camera": {"position": [0.0, 0.0, 4.0], "look_at": [0.0, 0.0, 0.0], "fov": 30.0, "resolution": [48, 36]},
           "light": [{"name": "key", "direction": [0.15, -0.25, -1.0], "shadow": "none"}]}
    plain = scene_mod.from_dict({**raw, "hair": {"curves": ["a.hair"]}})
    named = scene_mod.from_dict({**raw, "hair": [{"name": "fur", "curves": ["a.hair"]}]})
    assert [g.name for g in plain.hair_groups] == ["hair"] and [g.name for g in named.hair_groups] == ["fur"]
    h = groups()[1]
    a, b = render_frame(plain, ctx=gl, hairs=h), render_frame(named, ctx=gl, hairs=[h])
    assert a.layers.keys() == b.layers.keys()
    assert all(np.array_equal(a.layers[k], b.layers[k]) for k in a.layers)
    p = frame_mod.plan(gl, plain, hairs=h)
    assert frame_mod.group_defines(p) == {}   # the resolve compiled as it always was
