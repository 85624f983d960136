"""Read and Write: EXR layers by frame pattern, lossless; previews through a display transform."""

import subprocess

import numpy as np
import pytest

from comp import Graph, GraphError
from comp.nodes.io import write_preview
from hairpass import exr


def _frame(tmp_path, f, value):
    rgba = np.full((6, 8, 4), value, np.float32)
    rgba[..., 3] = 0.5
    exr.write(tmp_path / f"in.{f:04d}.exr", {"": rgba, "diffuse_key": np.full((6, 8, 3), 2 * value, np.float32),
                                             "shadow_key": np.full((6, 8, 1), 0.25, np.float32)})


def test_read_by_frame_and_layer(tmp_path):
    for f in (1, 2):
        _frame(tmp_path, f, 0.1 * f)
    g = Graph()
    g.add("Read", "r", file=str(tmp_path / "in.####.exr"))
    p1, p2 = g.evaluate(frame=1), g.evaluate(frame=2)
    np.testing.assert_allclose(p1.rgba[..., 0], 0.1)
    np.testing.assert_allclose(p2.layer("diffuse_key"), 0.4)
    assert set(p1.layers) == {"", "diffuse_key", "shadow_key"} and p1.format == (8, 6)
    g["r"].set(layers=["shadow_key"])
    assert set(g.evaluate(frame=1).layers) == {"", "shadow_key"}
    g["r"].set(layers=["specular_key"])
    with pytest.raises(GraphError, match="has no layer 'specular_key'"):
        g.evaluate(frame=1)


def test_read_a_missing_frame_names_the_file(tmp_path):
    g = Graph()
    g.add("Read", "r", file=str(tmp_path / "in.####.exr"))
    with pytest.raises(Exception, match="in.0007.exr"):
        g.evaluate(frame=7)


def test_write_exr_layers_lossless_and_exrheader_reads_it(tmp_path):
    _frame(tmp_path, 1, 0.3)
    g = Graph()
    g.add("Read", "r", file=str(tmp_path / "in.####.exr"))
    g.add("Write", "w", {"in": "r"}, file=str(tmp_path / "out.####.exr"), layers=["", "shadow_key"])
    g.evaluate("w", frame=1)
    g.evaluate("w", frame=1)  # a Write is never served from the cache: it writes each time it is pulled
    assert g.computed["w"] == 2
    back = exr.read(tmp_path / "out.0001.exr")
    assert set(back.layers) == {"", "shadow_key"}
    np.testing.assert_array_equal(back.layers[""], exr.read(tmp_path / "in.0001.exr").layers[""])
    hdr = subprocess.run(["exrheader", str(tmp_path / "out.0001.exr")], capture_output=True, text=True)
    assert hdr.returncode == 0 and "shadow_key.Y" in hdr.stdout and "zip" in hdr.stdout.lower()


def test_write_unknown_layer_and_extension(tmp_path):
    from comp.image import planes
    from comp.nodes.io import write

    p = planes(np.zeros((2, 2, 4), np.float32))
    with pytest.raises(GraphError, match="no layer 'depth' to write"):
        write(p, tmp_path / "x.exr", {"layers": ("depth",)})
    with pytest.raises(GraphError, match="use .exr, .png or .jpg"):
        write(p, tmp_path / "x.tif")


def test_png_preview_is_the_srgb_encoding(tmp_path):
    import imageio.v3 as iio

    lin = np.array([0.0, 0.0031308, 0.18, 1.0, 4.0], np.float32)
    rgba = np.zeros((1, 5, 4), np.float32)
    rgba[0, :, :3] = lin[:, None]
    rgba[..., 3] = 1.0
    write_preview(rgba, tmp_path / "p.png")
    px = iio.imread(tmp_path / "p.png")
    srgb = np.where(lin <= 0.0031308, 12.92 * lin, 1.055 * np.power(lin, 1 / 2.4) - 0.055)
    np.testing.assert_array_equal(px[0, :, 0], np.round(np.clip(srgb, 0, 1) * 255).astype(np.uint8))
    assert px.shape == (1, 5, 3)


def test_png_preview_with_straight_alpha(tmp_path):
    import imageio.v3 as iio

    rgba = np.array([[[0.25, 0.25, 0.25, 0.5]]], np.float32)  # premultiplied 0.5 grey at half cover
    write_preview(rgba, tmp_path / "a.png", alpha=True)
    px = iio.imread(tmp_path / "a.png")
    srgb = 1.055 * 0.5 ** (1 / 2.4) - 0.055
    assert px.shape == (1, 1, 4) and px[0, 0, 3] == 128 and px[0, 0, 0] == round(srgb * 255)


def test_write_keeps_the_inputs_camera_matrices(tmp_path):
    m = np.arange(16, dtype=np.float32).reshape(4, 4)
    exr.write(tmp_path / "a.exr", {"": np.zeros((2, 3, 4), np.float32)}, {"worldToCamera": m, "frame": 3})
    g = Graph()
    g.add("Read", "r", file=str(tmp_path / "a.exr"))
    g.add("Write", "w", {"in": "r"}, file=str(tmp_path / "b.exr"))
    g.evaluate("w")
    meta = exr.read(tmp_path / "b.exr").meta
    np.testing.assert_array_equal(np.asarray(meta["worldToCamera"]), exr.read(tmp_path / "a.exr").meta["worldToCamera"])
    assert meta["frame"] == 3 and meta["software"] == "hairpass comp"
