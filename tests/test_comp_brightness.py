"""Brightness with a mask: the thesis' shadow pass used as a mask for the brightness."""

import numpy as np

from comp.image import planes
from comp.nodes.brightness import Brightness

rng = np.random.default_rng(5)
X = rng.uniform(0, 1, (4, 6, 4)).astype(np.float32)
SH = rng.uniform(0, 1, (4, 6)).astype(np.float32)


def test_unmasked_scales_rgb_not_alpha():
    out = Brightness(value=2.5).apply(in_=planes(X)).rgba
    np.testing.assert_allclose(out[..., :3], 2.5 * X[..., :3], rtol=1e-6)
    np.testing.assert_array_equal(out[..., 3], X[..., 3])


def test_value_zero_masked_by_shadow_is_full_shadow_where_the_mask_is_one():
    mask = planes(np.zeros((4, 6, 4)), shadow_key=SH)
    out = Brightness(value=0.0, mask_channel="shadow_key.Y").apply(in_=planes(X), mask=mask).rgba
    np.testing.assert_allclose(out[..., :3], X[..., :3] * (1 - SH)[..., None], rtol=1e-6, atol=1e-7)
    half = Brightness(value=0.5, mask_channel="shadow_key.Y").apply(in_=planes(X), mask=mask).rgba
    np.testing.assert_allclose(half[..., :3], X[..., :3] * (1 - 0.5 * SH)[..., None], rtol=1e-6)
    one = Brightness(value=1.0, mask_channel="shadow_key.Y").apply(in_=planes(X), mask=mask).rgba
    np.testing.assert_array_equal(one, X)
