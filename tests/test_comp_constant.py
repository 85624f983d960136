import numpy as np

from comp import Graph


def test_constant_is_its_colour_everywhere_and_scales_with_proxy():
    g = Graph()
    g.add("Constant", "c", colour=[0.1, 0.2, 0.3], alpha=0.5, width=10, height=4)
    p = g.evaluate()
    assert p.rgba.shape == (4, 10, 4)
    np.testing.assert_array_equal(p.rgba, np.broadcast_to(np.float32([0.1, 0.2, 0.3, 0.5]), (4, 10, 4)))
    assert g.evaluate(proxy=0.5).rgba.shape == (2, 5, 4)
    assert g.evaluate(roi=(2, 1, 5, 3)).rgba.shape == (2, 3, 4)
