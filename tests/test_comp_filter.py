"""Blur and Resize (scikit-image) against formulas."""

import numpy as np

from comp import Graph
from comp.image import planes
from comp.nodes.filter import Blur, Resize
from hairpass import exr


def test_blur_of_a_point_is_the_gaussian_and_keeps_the_total():
    img = np.zeros((41, 41, 4), np.float32)
    img[20, 20] = 1.0
    out = Blur(size=3.0).apply(in_=planes(img)).rgba[..., 0]
    y, x = np.mgrid[0:41, 0:41]
    g = np.exp(-((x - 20) ** 2 + (y - 20) ** 2) / (2 * 9.0))
    np.testing.assert_allclose(out, g / g.sum(), atol=2e-4)
    np.testing.assert_allclose(out.sum(), 1.0, rtol=1e-3)


def test_blur_size_zero_is_identity():
    img = np.random.default_rng(0).random((5, 5, 4)).astype(np.float32)
    np.testing.assert_array_equal(Blur(size=0.0).apply(in_=planes(img)).rgba, img)


def test_blur_region_equals_the_whole_cropped(tmp_path):
    img = np.random.default_rng(1).random((30, 30, 4)).astype(np.float32)
    exr.write(tmp_path / "a.exr", {"": img})
    g = Graph()
    g.add("Read", "r", file=str(tmp_path / "a.exr"))
    g.add("Blur", "b", {"in": "r"}, size=2.0)
    full = g.evaluate().rgba
    np.testing.assert_allclose(g.evaluate(roi=(0, 4, 12, 20)).rgba, full[4:20, 0:12], atol=1e-6)


def test_resize_nearest_upscale_is_repeat_and_shrink_keeps_constants():
    img = np.random.default_rng(2).random((4, 6, 4)).astype(np.float32)
    up = Resize(scale=2.0, order=0).apply(in_=planes(img, v=img[..., 0]))
    np.testing.assert_array_equal(up.rgba, img.repeat(2, 0).repeat(2, 1))
    assert up.layer("v").shape == (8, 12, 1) and up.format == (12, 8)
    const = np.full((8, 8, 4), 0.25, np.float32)
    np.testing.assert_allclose(Resize(width=3).apply(in_=planes(const)).rgba, 0.25, rtol=1e-6)
    assert Resize(width=3).apply(in_=planes(const)).format == (3, 3)
    assert Resize(width=10, height=2).apply(in_=planes(const)).rgba.shape == (2, 10, 4)
