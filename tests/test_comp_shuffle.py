import numpy as np
import pytest

from comp import GraphError
from comp.image import planes
from comp.nodes.shuffle import Shuffle


def test_shuffle_takes_any_channel_or_constants():
    rng = np.random.default_rng(0)
    rgba, d, s = rng.random((3, 4, 4)), rng.random((3, 4, 3)), rng.random((3, 4))
    p = planes(rgba, diffuse_key=d, shadow_key=s)
    out = Shuffle(red="diffuse_key.B", green="shadow_key.Y", blue="0", alpha="A").apply(in_=p)
    np.testing.assert_array_equal(out.rgba[..., 0], d[..., 2].astype(np.float32))
    np.testing.assert_array_equal(out.rgba[..., 1], s.astype(np.float32))
    assert (out.rgba[..., 2] == 0).all()
    np.testing.assert_array_equal(out.rgba[..., 3], rgba[..., 3].astype(np.float32))
    assert out.layers["diffuse_key"] is p.layers["diffuse_key"]  # other layers pass through, not copied
    ident = Shuffle().apply(in_=p)
    np.testing.assert_array_equal(ident.rgba, p.rgba)


def test_shuffle_unknown_channel_lists_the_channels():
    p = planes(np.zeros((2, 2, 4)), shadow_key=np.zeros((2, 2)))
    with pytest.raises(GraphError, match="red = 'shadow_fill.Y': no such channel .*shadow_key.Y"):
        Shuffle("s", red="shadow_fill.Y").apply(in_=p)
