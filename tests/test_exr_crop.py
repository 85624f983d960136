"""EXR data windows: ``exr.write`` stores the box of the pixels with content (``[render] crop``), every
reader sees the whole picture.

The references are other readers of the same files: OpenEXR's own header and pixels, Debian's
``exrheader`` and OpenImageIO, which place a data window in the display window by the file format's
rules (0 outside it), independently of ``hairpass.exr.read``.
"""

import subprocess

import numpy as np
import OpenEXR
import pytest

from hairpass import exr
from hairpass.errors import InputError

H, W = 30, 50


def picture(seed=0):
    """Layers with content in rows 7-19 and columns 11-36 only (one pixel of it a NaN), the colour a
    channel view of a larger array, as the renderer's layers are."""
    rng = np.random.default_rng(seed)
    big = np.zeros((H, W, 8), np.float32)
    big[7:20, 11:37] = rng.uniform(0.1, 1.0, (13, 26, 8))
    big[7:20, 11:37][rng.uniform(size=(13, 26)) < 0.3] = 0.0     # holes inside the box: still inside
    big[19, 36, 0] = np.nan                                      # the box's far corner: a NaN is content
    skin = np.zeros((H, W, 4), np.float32)
    skin[9:12, 11:14] = 0.5
    return {"": big[..., :4], "colour": big[..., 4:7], "depth": big[..., 7:8], "skin": skin[::-1]}


def header_and_pixels(path):
    part = OpenEXR.File(str(path), separate_channels=True).parts[0]
    return part.header, {n: c.pixels for n, c in part.channels.items()}


def test_the_data_window_is_the_content_box_and_the_display_window_the_picture(tmp_path):
    layers = picture()
    exr.write(tmp_path / "f.exr", layers)
    header, px = header_and_pixels(tmp_path / "f.exr")
    (x0, y0), (x1, y1) = header["dataWindow"]
    assert (x0, y0, x1, y1) == (11, 7, 36, 20)   # the skin's rows 9-11, flipped: 18-20
    assert [tuple(v) for v in header["displayWindow"]] == [(0, 0), (W - 1, H - 1)]
    assert px["R"].shape == (y1 - y0 + 1, x1 - x0 + 1)
    np.testing.assert_array_equal(px["colour.G"], layers["colour"][y0:y1 + 1, x0:x1 + 1, 1])
    assert np.isnan(px["R"][19 - y0, 36 - x0])


def test_reading_a_cropped_file_gives_back_every_pixel(tmp_path):
    layers = picture(1)
    exr.write(tmp_path / "f.exr", layers)
    back = exr.read(tmp_path / "f.exr")
    planar = exr.read(tmp_path / "f.exr", planar=True)
    for name, a in layers.items():
        np.testing.assert_array_equal(back.layers[name], a, err_msg=name)
        np.testing.assert_array_equal(planar.layers[name], np.moveaxis(a, -1, 0), err_msg=name)


def test_crop_false_and_an_empty_picture(tmp_path):
    exr.write(tmp_path / "full.exr", picture(), crop=False)
    header, px = header_and_pixels(tmp_path / "full.exr")
    assert [tuple(v) for v in header["dataWindow"]] == [(0, 0), (W - 1, H - 1)]
    exr.write(tmp_path / "empty.exr", {"": np.zeros((H, W, 4), np.float32)})
    header, px = header_and_pixels(tmp_path / "empty.exr")
    assert [tuple(v) for v in header["dataWindow"]] == [(0, 0), (0, 0)]   # EXR has no empty window
    assert exr.read(tmp_path / "empty.exr").layers[""].shape == (H, W, 4)
    with pytest.raises(ValueError, match="not within"):
        exr.write(tmp_path / "bad.exr", picture(), crop=(0, H + 1, 0, W))


def test_content_box_of_views_flips_and_nothing():
    layers = picture()
    assert exr.content_box(layers.values(), H, W) == (7, 21, 11, 37)
    assert exr.content_box([layers["skin"]], H, W) == (18, 21, 11, 14)            # flipped rows 9-11
    assert exr.content_box([layers["skin"][..., 3]], H, W) == (18, 21, 11, 14)    # a 2-D view
    assert exr.content_box([np.zeros((H, W), np.float32)], H, W) == (0, 1, 0, 1)
    planar = np.zeros((3, H, W), np.float32)                                      # the compositor's layout
    planar[1, 2:5, 40:44] = 1.0
    assert exr.content_box([planar.transpose(1, 2, 0)], H, W) == (2, 5, 40, 44)
    a = np.zeros((H, W, 3), np.float32)
    a[4, 5, 2] = -0.0                                                             # -0 is 0
    a[29, 49, 1] = -1e-30
    assert exr.content_box([a[..., 1:]], H, W) == (29, 30, 49, 50)


def test_exrheader_and_openimageio_place_the_crop_in_the_picture(tmp_path):
    import OpenImageIO as oiio

    layers = picture(2)
    path = tmp_path / "f.exr"
    exr.write(path, layers)
    r = subprocess.run(["exrheader", str(path)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "dataWindow (type box2i): (11 7) - (36 20)" in r.stdout
    assert f"displayWindow (type box2i): (0 0) - ({W - 1} {H - 1})" in r.stdout
    buf = oiio.ImageBuf(str(path))
    spec = buf.spec()
    assert (spec.full_width, spec.full_height, spec.x, spec.y) == (W, H, 11, 7)
    whole = oiio.ImageBufAlgo.crop(buf, oiio.ROI(0, W, 0, H))   # the display window, 0 outside the data
    pixels = whole.get_pixels(oiio.FLOAT)
    names = list(spec.channelnames)
    for c, (layer, i) in {"G": ("", 1), "colour.B": ("colour", 2), "skin.A": ("skin", 3)}.items():
        np.testing.assert_array_equal(pixels[..., names.index(c)], layers[layer][..., i], err_msg=c)


def test_a_file_with_overscan_or_an_offset_window_reads_as_its_display_window(tmp_path):
    """Files from elsewhere: a data window larger than the display window (overscan) is cut to it, one
    beside it leaves zeros, and a display window too large for the pixel limit is refused."""
    def write(path, data, display):
        (x0, y0), (x1, y1) = data
        header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage,
                  "dataWindow": (np.array([x0, y0], np.int32), np.array([x1, y1], np.int32)),
                  "displayWindow": (np.array(display[0], np.int32), np.array(display[1], np.int32))}
        a = np.arange((y1 - y0 + 1) * (x1 - x0 + 1), dtype=np.float32).reshape(y1 - y0 + 1, x1 - x0 + 1) + 1
        OpenEXR.File(header, {"Y": a}).write(str(path))
        return a

    a = write(tmp_path / "over.exr", ((-2, -3), (11, 9)), ((0, 0), (9, 5)))
    got = exr.read(tmp_path / "over.exr").layers[""][..., 0]
    np.testing.assert_array_equal(got, a[3:9, 2:12])
    a = write(tmp_path / "shifted.exr", ((8, 4), (12, 6)), ((0, 0), (9, 5)))
    got = exr.read(tmp_path / "shifted.exr").layers[""][..., 0]
    assert got.shape == (6, 10) and got[4:, 8:].tolist() == a[:2, :2].tolist() and got.sum() == a[:2, :2].sum()
    write(tmp_path / "huge.exr", ((0, 0), (3, 3)), ((0, 0), (300000, 300000)))
    with pytest.raises(InputError, match="display window"):
        exr.read(tmp_path / "huge.exr")


@pytest.mark.parametrize("crop", [True, False])
def test_every_kind_of_layer_view_is_written_as_its_pixels(tmp_path, crop):
    """The writer de-interleaves a render's pixel block once for all the layers that are channel views
    of it: stepped and reversed channel views, a flipped one, a 2-D plane, a float64 layer and a
    broadcast one all read back as their own pixels."""
    rng = np.random.default_rng(3)
    big = np.zeros((H, W, 12), np.float32)
    big[4:25, 6:40] = rng.uniform(-2, 2, (21, 34, 12))
    layers = {"": big[..., 0:4], "stepped": big[..., 4:10:2], "reversed": big[..., 11:8:-1],
              "flipped": big[::-1, :, 3:6], "plane": big[..., 7], "wide": rng.random((H, W, 5)),
              "same": np.broadcast_to(big[..., 1:2], (H, W, 3)), "tail": big[..., 10:12]}
    exr.write(tmp_path / "v.exr", layers, crop=crop)
    back = exr.read(tmp_path / "v.exr")
    for name, a in layers.items():
        a = np.asarray(a, np.float32)
        np.testing.assert_array_equal(back.layers[name], a if a.ndim == 3 else a[..., None], err_msg=name)


def test_layers_of_part_of_the_picture_are_placed_by_offset_and_size(tmp_path):
    """The renderer's window: layers holding the pixels from ``offset`` of a ``size`` picture are written
    with that display window and a data window inside it (the crop found in the layers, moved by the
    offset); read back, they are in place and 0 round them."""
    part = picture()
    h, w = part[""].shape[:2]
    exr.write(tmp_path / "p.exr", part, offset=(30, 12), size=(200, 100))
    hdr, _ = header_and_pixels(tmp_path / "p.exr")
    (dx0, dy0), (dx1, dy1) = hdr["dataWindow"]
    assert [list(v) for v in hdr["displayWindow"]] == [[0, 0], [199, 99]]
    y0, y1, x0, x1 = exr.content_box(part.values(), h, w)
    assert (dx0, dy0, dx1 + 1, dy1 + 1) == (30 + x0, 12 + y0, 30 + x1, 12 + y1)
    back = exr.read(tmp_path / "p.exr")
    for name, a in part.items():
        full = np.zeros((100, 200, a.shape[2]), np.float32)
        full[12:12 + h, 30:30 + w] = a
        np.testing.assert_array_equal(back.layers[name], full, err_msg=name)
    # the Image's fields of the same names, and its whole picture
    whole = exr.Image(part, {}, offset=(30, 12), size=(200, 100)).whole()
    for name in part:
        np.testing.assert_array_equal(whole.layers[name], back.layers[name], err_msg=name)
    with pytest.raises(ValueError, match="not within"):
        exr.write(tmp_path / "q.exr", part, offset=(190, 0), size=(200, 100))


def test_a_rendered_frame_is_cropped_and_complete(tmp_path):
    """Through the renderer: the file's data window holds every pixel with hair or skin (the picture
    read back equals the one rendered with ``crop = false``), and --resume's check accepts it."""
    from hairpass import shots
    from hairpass.scene import load
    from test_shots import make_shot

    scene = make_shot(tmp_path / "in", frames=(1,), still=True)
    full = tmp_path / "in" / "full.toml"
    full.write_text(scene.read_text() + "\n[render]\ncrop = false\n")
    for s, out in ((scene, "crop.exr"), (full, "full.exr")):
        r = shots.render_shot(s, tmp_path / out, None, cache=False, progress=False)
        assert r.ok, [x.message for x in r.failed]
        assert shots.check_complete(tmp_path / out, load(s)) == ""
    (x0, y0), (x1, y1) = header_and_pixels(tmp_path / "crop.exr")[0]["dataWindow"]
    w, h = load(scene).camera.resolution
    assert (x1 - x0 + 1) * (y1 - y0 + 1) < w * h
    a, b = exr.read(tmp_path / "crop.exr"), exr.read(tmp_path / "full.exr")
    assert a.layers.keys() == b.layers.keys()
    for name in a.layers:
        np.testing.assert_array_equal(a.layers[name], b.layers[name], err_msg=name)
