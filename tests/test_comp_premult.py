"""Premultiply / Unpremultiply round trips, alpha 0 included."""

import numpy as np

from comp.image import planes
from comp.nodes.premult import Premultiply, Unpremultiply

rng = np.random.default_rng(7)


def test_round_trips_with_alpha_zero():
    straight = rng.uniform(0, 1, (6, 6, 4)).astype(np.float32)
    straight[:2, :, 3] = 0.0  # transparent rows
    pre = Premultiply().apply(in_=planes(straight)).rgba
    np.testing.assert_allclose(pre[..., :3], straight[..., :3] * straight[..., 3:], rtol=1e-6)
    assert (pre[:2, :, :3] == 0).all()
    # premultiplied -> unpremultiplied -> premultiplied is exact everywhere, alpha 0 included
    un = Unpremultiply().apply(in_=planes(pre)).rgba
    assert np.isfinite(un).all()
    np.testing.assert_allclose(Premultiply().apply(in_=planes(un)).rgba, pre, rtol=1e-6, atol=1e-7)
    # straight -> premultiplied -> straight gives the colour back where alpha > 0
    np.testing.assert_allclose(un[2:], straight[2:], rtol=1e-5, atol=1e-6)


def test_unpremultiply_leaves_colour_where_alpha_is_zero():
    glow = np.array([[[0.3, 0.2, 0.1, 0.0]]], np.float32)  # additive light: colour without coverage
    np.testing.assert_array_equal(Unpremultiply().apply(in_=planes(glow)).rgba, glow)
