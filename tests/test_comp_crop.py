import numpy as np

from comp import Graph
from hairpass import exr


def test_crop_is_slicing_and_pads_with_black(tmp_path):
    rgba = np.random.default_rng(2).random((10, 12, 4)).astype(np.float32)
    exr.write(tmp_path / "a.exr", {"": rgba, "depth": rgba[..., :1]})
    g = Graph()
    g.add("Read", "r", file=str(tmp_path / "a.exr"))
    g.add("Crop", "c", {"in": "r"}, box=[2, 3, 9, 8])
    out = g.evaluate()
    assert out.format == (7, 5)
    np.testing.assert_array_equal(out.rgba, rgba[3:8, 2:9])
    np.testing.assert_array_equal(out.layer("depth")[..., 0], rgba[3:8, 2:9, 0])
    g["c"].set(box=[-2, 8, 4, 12])  # past the left and the bottom
    out = g.evaluate().rgba
    assert out.shape == (4, 6, 4)
    np.testing.assert_array_equal(out[:2, 2:], rgba[8:10, 0:4])
    assert (out[2:] == 0).all() and (out[:, :2] == 0).all()
    # a region of a crop is the crop of the region
    g["c"].set(box=[2, 3, 9, 8])
    np.testing.assert_array_equal(g.evaluate(roi=(1, 1, 4, 3)).rgba, rgba[4:6, 3:6])
