"""The scene file as one typed boundary: frozen, checked sections; the digest of the file as written."""

import dataclasses

import numpy as np
import pytest

from comp.nodes.relight import Relight
from hairpass import scene
from hairpass.errors import InputError
from hairpass.scene import Camera, Hair, Light, RenderSettings, Shading, Skin

TEXT = """
[camera]
resolution = [64, 48]
[[light]]
name = "key"
shadow = "opacity"
shadow_bias = 2.5
shadow_filter = 0.0
shadow_layer_depth = 0.02
[[light]]
type = "spot"
direction = [0.0, -2.0, 0.0]
[skin]
obj = "skin.####.obj"
[hair]
control = "ch.xml"
opacity = 0.5
curves = "strands.hair"
[render]
layers = ["v"]
[shading]
colour_map = "maps/c.png"
"""


def write(folder, text=TEXT):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "scene.toml").write_text(text)
    return folder / "scene.toml"


def test_every_section_is_a_frozen_checked_value(tmp_path):
    s = scene.load(write(tmp_path))
    assert isinstance(s.camera, Camera) and s.camera.resolution == (64, 48)
    key, spot = s.lights
    assert isinstance(key, Light) and (key.shadow, key.shadow_bias, key.shadow_filter, key.shadow_layer_depth) == (
        "opacity", 2.5, 0.0, 0.02)
    assert key.shadow_error == Light.declaration("shadow_error").default   # every key, defaults filled in
    assert spot.name == "light2" and np.allclose(spot.direction, [0, -1, 0])   # named by order, made unit
    assert isinstance(s.skin, Skin) and s.skin.obj == str(tmp_path / "skin.####.obj")
    assert s.skin.rest == s.skin.obj                                             # rest defaults to obj
    assert isinstance(s.hair, Hair) and s.hair.opacity == (0.5, 0.5)
    assert s.hair.curves == (str(tmp_path / "strands.hair"),)                    # one path is a list of one
    assert s.hair.options() == {"opacity": (0.5, 0.5), "seed": 0, "params": False}   # no paths in it
    assert s.render == RenderSettings(layers=("v",)) and s.shading.colour_map == str(tmp_path / "maps" / "c.png")
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.lights[0].intensity = 2.0
    with pytest.raises(ValueError):
        s.camera.position[0] = 1.0   # the vectors are read-only too
    assert scene.load(write(tmp_path / "b", "")).skin is None and scene.from_dict({}).shading == Shading()


@pytest.mark.parametrize("table, match", [
    ({"light": [{"name": "key", "cone_angle": 200.0}]},
     r"\[\[light\]\] key: cone_angle = 200.0: out of range \(0, 180\]"),
    ({"light": [{"name": "k y"}]}, "use letters, digits and _ only"),
    ({"light": [{"direction": [0, 0, 0]}]}, r"\[\[light\]\] light1: direction is zero"),
    ({"camera": {"fov": 180}}, r"\[camera\] fov = 180: out of range \(0, 180\)"),
    ({"hair": {"control": "a.xml", "rib": "b.rib"}}, "both control and rib"),
    ({"skin": {"colour": [1, 1, 1]}}, r"\[skin\] needs obj"),
    ({"render": {"layers": ["v", "depth"]}}, r"\[render\] layers = \['v', 'depth'\]: unknown \['depth'\]"),
    ({"shading": {"ks": "shiny"}}, r"\[shading\] ks = 'shiny': expected a finite number"),
    ({"lights": {}}, r"unknown section \[lights\]"),
])
def test_bad_values_name_the_key_the_constraint_and_the_file(tmp_path, table, match):
    with pytest.raises(InputError, match=match) as e:
        scene.from_dict(table, tmp_path / "bad.toml")
    assert str(tmp_path / "bad.toml") in str(e.value)


def test_a_section_made_in_python_is_checked_the_same_way():
    with pytest.raises(InputError, match=r"\[\[light\]\] key: shadow_resolution = 4: out of range \[8, 16384\]"):
        Light("key", shadow_resolution=4)
    with pytest.raises(InputError, match=r"\[render\] batch = 0"):
        dataclasses.replace(RenderSettings(), batch=0)


def test_the_digest_names_the_file_as_written_wherever_it_is(tmp_path):
    a, b = scene.load(write(tmp_path / "a")), scene.load(write(tmp_path / "b"))
    assert a.digest() == b.digest()   # resolved paths differ, the file does not
    assert a.skin.obj != b.skin.obj
    other = scene.load(write(tmp_path / "c", TEXT.replace("shadow_bias = 2.5", "shadow_bias = 2.0")))
    assert other.digest() != a.digest()
    assert scene.Scene().digest() != scene.Scene(lights=(Light("a"),)).digest()   # made in Python: its sections


def test_relight_takes_the_scenes_light():
    light = Relight(light="rim", type="spot", position=[1.0, 2.0, 1.0]).scene_light()
    assert isinstance(light, Light) and light.cone_angle == Light.declaration("cone_angle").default == 30.0
    assert {p.name: p for p in Relight.params}["cone_angle"] == Light.declaration("cone_angle")


GROUPS = """
[shading]
ks = 0.4
colour_map = "maps/c.png"
[[hair]]
name = "body"
control = "body.xml"
[[hair]]
control = "mane.xml"
clump = 0.5
lod_hairs_per_pixel = 2.0
[hair.shading]
ks = 0.9
shift_map = "maps/s.png"
"""


def test_named_groups_each_with_its_own_shading_over_the_scenes(tmp_path):
    s = scene.load(write(tmp_path, GROUPS))
    body, mane = s.hair_groups
    assert s.groups == (body, mane) and s.hair is body
    assert (body.name, mane.name) == ("body", "hair2")                  # unnamed: by its place
    assert s.shading_of(body) is s.shading and body.shading is None
    own = s.shading_of(mane)
    assert (own.ks, own.kd) == (0.9, s.shading.kd)                      # its keys over the scene's
    assert own.colour_map == s.shading.colour_map and own.shift_map == str(tmp_path / "maps" / "s.png")
    assert mane.clump == 0.5 and mane.interpolation()["lod_hairs_per_pixel"] == 2.0
    assert "clump" in mane.options() and "clump" not in body.options()  # the cache key: only what is set
    one = scene.load(write(tmp_path / "one", '[hair]\ncontrol = "a.xml"\n'))
    assert one.groups == () and one.hair_groups == (one.hair,) and one.hair.name == "hair"


def test_a_hair_table_written_before_groups_keeps_its_digest(tmp_path):
    # the keys that came with groups (and with [render]'s motion blur, Cryptomatte) are left out of the
    # digest while at their defaults: this is the digest of the same file before them
    s = scene.load(write(tmp_path, '[hair]\ncontrol = "a.xml"\nopacity = 0.5\n'))
    t = scene.load(write(tmp_path / "b", '[hair]\ncontrol = "a.xml"\nopacity = 0.5\nclump = 0.0\n'))
    assert s.digest() == t.digest()
    u = scene.load(write(tmp_path / "c", '[hair]\ncontrol = "a.xml"\nopacity = 0.5\nclump = 0.2\n'))
    assert u.digest() != s.digest()


@pytest.mark.parametrize("text, match", [
    ('[[hair]]\nname = "a b"\n', "use letters, digits and _ only"),
    ('[[hair]]\nname = "skin"\n', "names the skin's matte"),
    ('[[hair]]\nname = "x"\n[[hair]]\nname = "x"\n', "two \\[\\[hair\\]\\] groups named 'x'"),
    ('[[hair]]\nname = "x"\n[hair.shading]\nkss = 1.0\n', "unknown key 'kss' in \\[\\[hair\\]\\] x shading"),
    ('[[hair]]\nname = "x"\nclump = 3.0\n', "clump = 3.0: out of range"),
    ('[[hair]]\nname = "x"\nshading = 1.0\n', "shading"),
])
def test_bad_groups_name_the_key_and_the_file(tmp_path, text, match):
    with pytest.raises(InputError, match=match) as e:
        scene.load(write(tmp_path, text))
    assert "scene.toml" in str(e.value)
