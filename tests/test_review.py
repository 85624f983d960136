"""The review page and contact sheet: encoding, display transform, files; the browser test is in test_review_browser.py."""

import json
import re

import numpy as np
import pytest

from hairpass import exr, review
from hairpass.errors import InputError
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
    code, out, err = run_cli("review", a, "--compare", b, "--max-width", "24", "--columns", "2")
    assert code == 0, err
    html = (a / "review.html").read_text()
    data = json.loads(re.search(r"const DATA = (.*?);\n", html).group(1))
    [shot] = data["shots"]
    assert shot["name"] == "out" and shot["frames"] == [1, 2, 3] and shot["size"] == [48, 32]
    assert shot["width"] == 24 and shot["height"] == 16
    assert len(shot["a"]) == 3 and all(len(row) == 5 for row in shot["a"]) and shot["b"] is not None
    assert "http" not in html.replace("http-equiv", "")  # self-contained: nothing to fetch
    from PIL import Image

    sheet = np.asarray(Image.open(a / "review_contact.png"))
    shots = review.load_shots(a, 24)
    (W, H), cells = review.sheet_cells(shots, 200, 2)
    assert sheet.shape == (H, W, 3)
    # 3 frames x 5 passes, in rows of at most 2 columns: 3 rows a frame, the frames one under another
    assert len(cells) == 15 and {c.x for c in cells} == {review.PAD, review.PAD + 24 + review.PAD}
    first = [c for c in cells if c.frame == 0]
    assert [(c.x, c.y) for c in first[:3]] == [(6, first[0].y), (36, first[0].y), (6, first[0].y + 16 + 16 + 6)]
    assert min(c.y for c in cells if c.frame == 1) > max(c.y + c.h for c in first)
    for c in cells:
        # the pass name is written in the line above its thumbnail
        assert (sheet[c.y - review.LABEL:c.y, c.x:c.x + c.w] > 150).any()
    # a thumbnail is the display transform of the EXR's pixels (reduced), within 8-bit
    for c in (cells[0], cells[7]):
        view = shots[0].views[c.view]
        layers = exr.read(a / f"out.{c.frame + 1:04d}.exr").layers
        ref = review.display(review.reduce(review.view_pixels(layers, view), 24), 0, view.gain)
        cell = sheet[c.y:c.y + c.h, c.x:c.x + c.w].astype(float) / 255
        assert np.abs(cell - ref).max() < 3 / 255, (c, view.name)


def test_shot_names_group_the_files():
    assert review.shot_and_frame("demo.0001.exr") == ("demo", 1)
    assert review.shot_and_frame("demo_comp.0012.exr") == ("demo_comp", 12)
    assert review.shot_and_frame("beauty_0007.exr") == ("beauty", 7)
    assert review.shot_and_frame("still.exr") == ("still", None)
    assert review.shot_and_frame("0003.exr") == ("", 3)


def two_shots(folder):
    """A demo folder: the passes (demo.000f.exr, 48x32, 4 layers) and the composite (demo_comp, 40x20, beauty)."""
    for f in (1, 2):
        write_frames(folder, frames=(f,))
        (folder / f"out.{f:04d}.exr").rename(folder / f"demo.{f:04d}.exr")
        exr.write(folder / f"demo_comp.{f:04d}.exr", {"": np.full((20, 40, 4), 0.25 * f, np.float32)})


def test_two_shots_in_a_folder_are_two_shots_not_two_renders(tmp_path):
    two_shots(tmp_path)
    shots = review.load_shots(tmp_path)
    assert [(s.name, s.frames, s.size) for s in shots] == [("demo", [1, 2], (48, 32)), ("demo_comp", [1, 2], (40, 20))]
    assert [v.name for v in shots[1].views] == ["beauty", "alpha"]  # not the union with demo's passes
    with pytest.raises(InputError, match="holds 2 shots .'demo', 'demo_comp'.: name one"):
        review.load_shot(tmp_path)
    assert review.load_shot(tmp_path, name="demo_comp").size == (40, 20)
    # --passes keeps what each shot has; a shot with none of them is left out
    assert [s.name for s in review.load_shots(tmp_path, passes=["shadow_key"])] == ["demo"]
    with pytest.raises(InputError, match="no pass rim"):
        review.load_shots(tmp_path, passes=["beauty", "rim"])

    code, _, err = run_cli("review", tmp_path, "--compare", tmp_path)
    assert code == 0, err
    data = json.loads(re.search(r"const DATA = (.*?);\n", (tmp_path / "review.html").read_text()).group(1))
    assert [(s["name"], s["frames"], s["width"]) for s in data["shots"]] == [("demo", [1, 2], 48), ("demo_comp", [1, 2], 40)]
    assert all(s["b"] is not None for s in data["shots"])  # B matched by shot name
    # the sheet: a titled section per shot, the composite's below the passes'
    (W, H), cells = review.sheet_cells(review.load_shots(tmp_path))
    assert max(c.y + c.h for c in cells if c.shot == 0) < min(c.y for c in cells if c.shot == 1)
    assert len([c for c in cells if c.shot == 1]) == 2 * 2


def test_compare_with_no_shot_in_common_is_a_clear_error(tmp_path):
    two_shots(tmp_path / "a")
    write_frames(tmp_path / "b")
    code, _, err = run_cli("review", tmp_path / "a", "--compare", tmp_path / "b")
    assert code == 1 and "compare renders of the same shots" in err


def test_empty_folder_is_a_clear_error(tmp_path):
    code, out, err = run_cli("review", tmp_path)
    assert code == 1 and "no .exr files" in err and str(tmp_path) in err


def test_passes_option_keeps_the_named_passes(tmp_path):
    write_frames(tmp_path, frames=(1,))
    assert [v.name for v in review.load_shot(tmp_path, passes=["shadow_key", "beauty"]).views] == ["shadow_key", "beauty"]
    code, _, err = run_cli("review", tmp_path, "--passes", "beauty,specular_rim")
    assert code == 1 and "no pass specular_rim" in err and "diffuse_key" in err
