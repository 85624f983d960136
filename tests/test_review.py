"""The review page and contact sheet: encoding, display transform, files; the browser test is in test_review_browser.py."""

import json
import re

import numpy as np
import pytest

from hairpass import exr, review
from conftest import run_cli


def write_frames(folder, frames=(1, 2, 3), size=(48, 32), scale=1.0):
    """A tiny shot with the pass table's layers; frame f has a bright bar at column 4f."""
    w, h = size
    for f in frames:
        y, x = np.mgrid[0:h, 0:w].astype(np.float32)
        ramp = (x / (w - 1))[..., None] * scale
        beauty = np.concatenate([ramp * [0.8, 0.5, 0.3], np.ones((h, w, 1))], -1).astype(np.float32)
        beauty[:, 4 * f] = [4.0, 4.0, 4.0, 1.0]  # over-bright: only a lower exposure shows it
        layers = {"": beauty, "diffuse_key": (ramp * [0.5, 0.5, 0.5]).astype(np.float32),
                  "shadow_key": (y / (h - 1)).astype(np.float32),
                  "depth": np.where(x > w / 2, 3.0 + x / w, np.inf).astype(np.float32)}
        exr.write(folder / f"out.{f:04d}.exr", layers)


def test_rgbe_round_trip_keeps_float_precision():
    rng = np.random.default_rng(0)
    img = np.exp(rng.normal(0, 4, (20, 30, 3))).astype(np.float32)  # 1e-7 .. 1e7
    img[0, 0] = 0
    back = review.unrgbe(review.rgbe(img))
    assert back[0, 0].tolist() == [0, 0, 0]
    top = img.max(-1, keepdims=True)
    # RGBE's error is at most one step of the largest channel's 8-bit mantissa
    assert (np.abs(back - img) <= top / 128).all()


def test_display_is_the_srgb_curve_with_exposure():
    v = np.array([0.0, 0.0031308, 0.18, 1.0, 5.0], np.float32)
    np.testing.assert_allclose(review.display(v), [0, 0.04045, 0.46136, 1, 1], atol=1e-4)
    np.testing.assert_allclose(review.display(v, exposure=-1), review.display(v / 2), atol=1e-6)


def test_views_cover_every_pass_and_beauty_alpha(tmp_path):
    write_frames(tmp_path, frames=(1,))
    shot = review.load_shot(tmp_path)
    assert [v.name for v in shot.views] == ["beauty", "alpha", "depth", "diffuse_key", "shadow_key"]
    depth = shot.views[2]
    assert depth.gain == pytest.approx(1 / (3 + 47 / 48), rel=1e-5)  # largest finite depth → 1
    np.testing.assert_array_equal(shot.pixels[0][2][:, 0], 0)  # no hair (inf depth) shows as 0


def test_frames_ordered_by_number_hidden_files_ignored(tmp_path):
    write_frames(tmp_path, frames=(10, 2, 1))
    (tmp_path / ".out.0003.part.exr").write_bytes(b"half")
    assert [f for f, _ in review.frame_files(tmp_path)] == [1, 2, 10]


def test_command_writes_page_and_contact_sheet(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    write_frames(a)
    write_frames(b, scale=0.5)
    code, out, err = run_cli("review", a, "--compare", b, "--max-width", "24")
    assert code == 0, err
    html = (a / "review.html").read_text()
    data = json.loads(re.search(r"const DATA = (.*?);\n", html).group(1))
    assert data["frames"] == [1, 2, 3] and data["width"] == 24 and data["height"] == 16
    assert len(data["a"]) == 3 and all(len(row) == 5 for row in data["a"]) and data["b"] is not None
    assert "http" not in html.replace("http-equiv", "")  # self-contained: nothing to fetch
    from PIL import Image

    sheet = np.asarray(Image.open(a / "review_contact.png"))
    # a header row and a column of labels, then 3 rows of 5 thumbnails 24 wide
    assert sheet.shape[1] == 56 + 5 * (24 + 4) + 4 and sheet.shape[0] == 20 + 3 * (16 + 4) + 4
    label = sheet[:20, 60:84]
    assert (label > 150).any()  # the pass names are drawn
    # the beauty thumbnail of frame 1: the display transform of the EXR's pixels (reduced), within 8-bit
    cell = sheet[20:36, 60:84].astype(float) / 255
    ref = review.display(review.reduce(exr.read(a / "out.0001.exr").layers[""][..., :3], 24))
    assert np.abs(cell - ref).max() < 3 / 255


def test_empty_folder_is_a_clear_error(tmp_path):
    code, out, err = run_cli("review", tmp_path)
    assert code == 1 and "no .exr files" in err and str(tmp_path) in err


def test_passes_option_keeps_the_named_passes(tmp_path):
    write_frames(tmp_path, frames=(1,))
    assert [v.name for v in review.load_shot(tmp_path, passes=["shadow_key", "beauty"]).views] == ["shadow_key", "beauty"]
    code, _, err = run_cli("review", tmp_path, "--passes", "beauty,specular_rim")
    assert code == 1 and "no pass specular_rim" in err and "diffuse_key" in err
