"""EXR output: half floats only for the colour layers (and said so), OpenEXR's threads, other readers.

The files are real EXRs written by OpenEXR's bindings and read back by them, by Debian's
``exrheader`` (OpenEXR 3.1) and by OpenImageIO.
"""

import logging
import subprocess

import numpy as np
import OpenEXR
import pytest

from hairpass import exr
from hairpass.errors import InputError
from hairpass.scene import RenderSettings
from hairpass.scene.render import half_channels

H, W = 24, 40
# the layers of a frame with one light "key", a skin and the default extra layers
LAYERS = {"": 4, "diffuse_key": 3, "specular_key": 3, "shadow_key": 1, "colour": 3, "depth": 1, "skin": 4,
          "skin_key": 3, "skin_shadow_key": 1, "tangent": 3, "position": 3, "normal": 3, "v": 1, "shading": 3}
# (3-component layers are named R G B in the files, vectors too: exr.channel_names)
FLOAT_CHANNELS = {"A", "depth.Z", "v.Y"} | {f"{l}.{c}" for l in ("tangent", "position", "normal", "shading") for c in "RGB"}


def frame_layers(seed=0):
    rng = np.random.default_rng(seed)
    out = {k: rng.uniform(0.0, 1.0, (H, W, c)).astype(np.float32) for k, c in LAYERS.items()}
    out["position"] = out["position"] * 3.0 - 1.5
    out["depth"] = out["depth"] * 4.0 + 2.0
    # a layer view that is not contiguous, as the renderer's are
    out["colour"] = np.ascontiguousarray(rng.uniform(0, 1, (H, W, 5)).astype(np.float32))[..., 1:4]
    return out


def channel_types(path):
    f = OpenEXR.File(str(path), separate_channels=True)
    return {name: c.pixels.dtype for name, c in f.parts[0].channels.items()}, f.parts[0].header


def test_half_is_only_for_the_colour_layers_and_the_header_says_so(tmp_path):
    layers = frame_layers()
    path = tmp_path / "f.exr"
    written = exr.write(path, layers, {"frame": 3}, half=half_channels(layers))
    types, header = channel_types(path)
    halves = {c for c, t in types.items() if t == np.float16}
    assert halves == set(types) - FLOAT_CHANNELS
    assert {c for c, t in types.items() if t == np.float32} == FLOAT_CHANNELS
    assert header[exr.HALF_ATTR] == ",".join(sorted(halves)) and sorted(halves) == written
    assert {"R", "G", "B", "diffuse_key.R", "shadow_key.Y", "skin.A", "skin_shadow_key.Y"} <= halves
    back = exr.read(path)
    for name, a in layers.items():
        for i, c in enumerate(exr.channel_names(name, a.shape[2])):
            got = back.layers[name][..., i]
            assert got.dtype == np.float32
            want = a[..., i].astype(np.float16).astype(np.float32) if c in halves else a[..., i]
            np.testing.assert_array_equal(got, want, err_msg=c)
            if c in halves:   # half's rounding: at most 2^-11 of the value
                assert np.all(np.abs(got - a[..., i]) <= np.abs(a[..., i]) * 2.0 ** -11 + 1e-7), c


def test_float_by_default_and_a_stale_half_attribute_is_not_copied(tmp_path):
    layers = frame_layers(1)
    path = tmp_path / "f.exr"
    # metadata read from a half file (the comp passes its input's attributes on) must not claim half
    assert exr.write(path, layers, {exr.HALF_ATTR: "R,G,B"}) == []
    types, header = channel_types(path)
    assert set(types.values()) == {np.dtype(np.float32)} and exr.HALF_ATTR not in header


def test_a_layer_beyond_halfs_range_stays_float_and_is_logged(tmp_path, caplog):
    layers = frame_layers(2)
    layers["specular_key"][3, 4, 1] = 1.0e5   # a blown-out highlight: inf as half
    with caplog.at_level(logging.WARNING, logger="hairpass.exr"):
        written = exr.write(tmp_path / "f.exr", layers, half=half_channels(layers))
    types, header = channel_types(tmp_path / "f.exr")
    assert types["specular_key.G"] == np.float32 and "specular_key.G" not in header[exr.HALF_ATTR]
    assert types["specular_key.R"] == np.float16 and "specular_key.R" in written
    assert "specular_key.G" in caplog.text and "float32" in caplog.text
    assert exr.read(tmp_path / "f.exr").layers["specular_key"][3, 4, 1] == 1.0e5


def test_writes_use_openexrs_thread_pool(tmp_path):
    exr.write(tmp_path / "f.exr", frame_layers())
    assert OpenEXR.global_thread_count() >= min(exr.THREADS, 2) or exr.THREADS == 1


def test_zip_files_are_deflated_at_zip_level_and_read_back_exactly(tmp_path):
    """The level reaches the writes (a level-9 file of the same pixels differs) and a level-1 file is
    still the ZIP every reader decodes: OpenEXR, OpenImageIO and exrheader."""
    import OpenImageIO as oiio

    layers = frame_layers(5)
    layers["depth"][:12] = 3.0   # some runs, where the levels differ most
    fast, best = tmp_path / "fast.exr", tmp_path / "best.exr"
    exr.write(fast, layers)
    assert exr.zip_level() == exr.ZIP_LEVEL == 1
    try:
        assert exr.set_zip_level(9)
        exr.write(best, layers)
    finally:
        exr.set_zip_level(exr.ZIP_LEVEL)
    assert fast.read_bytes() != best.read_bytes()
    a, b = exr.read(fast), exr.read(best)
    for k, v in layers.items():
        np.testing.assert_array_equal(a.layers[k], v, err_msg=k)
        np.testing.assert_array_equal(b.layers[k], v, err_msg=k)
    assert subprocess.run(["exrheader", str(fast)], capture_output=True).returncode == 0
    inp = oiio.ImageInput.open(str(fast))
    assert inp is not None, oiio.geterror()
    names, pixels = list(inp.spec().channelnames), inp.read_image(format="float")
    inp.close()
    np.testing.assert_array_equal(pixels[..., names.index("depth.Z")], layers["depth"][..., 0])


def test_exrheader_and_openimageio_read_a_half_frame(tmp_path):
    import OpenImageIO as oiio

    layers = frame_layers(3)
    path = tmp_path / "f.exr"
    halves = set(exr.write(path, layers, {"frame": 3}, half=half_channels(layers)))
    r = subprocess.run(["exrheader", str(path)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    lines = {ln.split(",")[0].strip(): ln for ln in r.stdout.splitlines() if "floating-point" in ln}
    assert all("16-bit" in lines[c] for c in halves) and all("32-bit" in lines[c] for c in FLOAT_CHANNELS)
    assert exr.HALF_ATTR in r.stdout
    inp = oiio.ImageInput.open(str(path))
    assert inp is not None, oiio.geterror()
    spec = inp.spec()
    names = list(spec.channelnames)
    assert (spec.width, spec.height) == (W, H) and len(names) == sum(LAYERS.values())
    assert spec.getattribute(exr.HALF_ATTR) == ",".join(sorted(halves))
    pixels = inp.read_image(format="float")   # (H, W, C) in the file's channel order
    inp.close()
    for c in ("diffuse_key.G", "position.R", "A"):
        layer, _, _ = c.rpartition(".")
        i = exr.channel_names(layer, LAYERS[layer]).index(c)
        want = layers[layer][..., i]
        want = want.astype(np.float16).astype(np.float32) if c in halves else want
        np.testing.assert_array_equal(pixels[..., names.index(c)], want, err_msg=c)


def test_render_half_setting():
    assert RenderSettings.from_table({}).half is False
    assert RenderSettings.from_table({"half": True}).half is True
    with pytest.raises(InputError, match=r"\[render\] half = 'yes'"):
        RenderSettings.from_table({"half": "yes"})
    names = half_channels(["", "diffuse_rim", "specular_rim", "shadow_rim", "colour", "depth", "skin",
                           "skin_rim", "skin_shadow_rim", "tangent", "position", "normal", "v", "shading", "motion"])
    assert names == {"R", "G", "B", "diffuse_rim", "specular_rim", "shadow_rim", "colour", "skin", "skin_rim",
                     "skin_shadow_rim"}


def test_files_get_the_umask_mode_not_mkstemps(tmp_path):
    import os

    exr.write(tmp_path / "f.exr", {"": np.zeros((2, 2, 4), np.float32)})
    mask = os.umask(0o022)
    os.umask(mask)
    assert (tmp_path / "f.exr").stat().st_mode & 0o777 == 0o666 & ~mask


def test_a_rendered_frame_with_half_true(tmp_path):
    """``[render] half = true`` through the real renderer: the colour layers half, the rest float, the
    header says which, and --resume's completeness check accepts the file."""
    from hairpass import shots
    from hairpass.scene import load
    from test_shots import make_shot

    scene = make_shot(tmp_path / "in", frames=(1,), still=True)
    scene.write_text(scene.read_text() + "\n[render]\nhalf = true\n")
    r = shots.render_shot(scene, tmp_path / "f.####.exr", [1, 2], cache=False, progress=False)
    assert r.ok, [x.message for x in r.failed]
    for f in (1, 2):
        path = tmp_path / f"f.{f:04d}.exr"
        types, header = channel_types(path)
        halves = {c for c, t in types.items() if t == np.float16}
        assert {"R", "G", "B", "diffuse_key.R", "specular_key.B", "shadow_key.Y", "colour.G", "skin.A",
                "skin_key.R", "skin_shadow_key.Y"} <= halves
        assert not halves & {"A", "depth.Z", "v.Y", "position.R", "tangent.G", "normal.B", "shading.R"}
        assert header[exr.HALF_ATTR] == ",".join(sorted(halves))
        assert shots.check_complete(path, load(scene)) == ""
