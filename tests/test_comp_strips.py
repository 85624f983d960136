"""Strips: a pointwise chain computed in strips of rows on threads gives the whole-region result."""

import numpy as np
import pytest

from comp import Graph
from hairpass import exr

H, W = 45, 37  # not a multiple of the strip height, nor of a SIMD width


@pytest.fixture
def pattern(tmp_path):
    rng = np.random.default_rng(7)
    rgba = rng.uniform(0, 1, (H, W, 4)).astype(np.float32)
    rgba[::5, ::3, 3] = 0.0  # alpha 0 somewhere: the unpremultiply's other branch
    rgba[..., :3] *= rgba[..., 3:]
    exr.write(tmp_path / "in.0001.exr", {"": rgba, "shadow_key": rng.uniform(0, 1, (H, W, 1)).astype(np.float32),
                                         "diffuse_key": rng.uniform(0, 1, (H, W, 3)).astype(np.float32)})
    return str(tmp_path / "in.####.exr")


def every_pointwise_node(pattern, strip_rows, threads) -> Graph:
    """Every pointwise node type, with a Blur (not pointwise) in the middle of the chain."""
    g = Graph(strip_rows=strip_rows, threads=threads)
    g.add("Read", "read", file=pattern)
    g.add("Shuffle", "diffuse", {"in": "read"}, red="diffuse_key.R", green="diffuse_key.G", blue="diffuse_key.B")
    g.add("Shuffle", "shadow", {"in": "read"}, red="shadow_key.Y", green="shadow_key.Y", blue="shadow_key.Y")
    g.add("Unpremultiply", "un", {"in": "read"})
    g.add("Grade", "grade", {"in": "un"}, gain=(1.5, 1.0, 0.7), offset=0.01, gamma=(2.2, 1.0, 0.8),
          saturation=0.6, premultiplied=False)
    g.add("Premultiply", "pre", {"in": "grade"})
    g.add("Multiply", "mul", {"fg": "diffuse", "bg": "pre"}, channels="rgb")
    g.add("Brightness", "bright", {"in": "mul", "mask": "shadow"}, value=0.2, mask_channel="R")
    g.add("Blur", "blur", {"in": "bright"}, size=1.3)
    g.add("ColourSpace", "aces", {"in": "blur"}, src="Rec.709", dst="ACEScg")
    g.add("Constant", "const", colour=(0.1, 0.2, 0.3), alpha=0.5, width=W, height=H)
    g.add("Over", "over", {"fg": "aces", "bg": "const"})
    g.add("Subtract", "sub", {"fg": "shadow", "bg": "over"})
    g.add("Add", "add", {"fg": "diffuse", "bg": "sub"})
    g.add("Inside", "inside", {"fg": "add", "mask": "shadow"}, mask_channel="R")
    g.add("KeyMix", "keymix", {"fg": "inside", "bg": "add", "mask": "shadow"}, mask_channel="R")
    g.add("DisplayTransform", "display", {"in": "keymix"}, display="sRGB")
    return g


@pytest.mark.parametrize("threads", [1, 3])
def test_strips_give_the_whole_regions_bits(pattern, threads):
    whole = every_pointwise_node(pattern, 0, 1).evaluate(frame=1)
    strips = every_pointwise_node(pattern, 8, threads).evaluate(frame=1)
    assert whole.box == strips.box == (0, 0, W, H) and whole.format == strips.format
    assert set(whole.layers) == set(strips.layers)
    for k in whole.layers:
        np.testing.assert_array_equal(strips.layers[k], whole.layers[k], err_msg=k)


def test_strips_in_a_region_of_interest(pattern):
    roi = (3, 5, 30, 41)
    whole = every_pointwise_node(pattern, 0, 1).evaluate(frame=1, roi=roi)
    strips = every_pointwise_node(pattern, 8, 2).evaluate(frame=1, roi=roi)
    assert strips.box == whole.box == roi
    np.testing.assert_array_equal(strips.main, whole.main)


def test_the_chain_stands_on_nodes_computed_once_and_passes_layers_through_uncopied(pattern):
    g = every_pointwise_node(pattern, 8, 2)
    out = g.evaluate(frame=1)
    assert g.computed["read"] == 1 and g.computed["blur"] == 1  # whole, once, shared by every strip
    assert g.computed["display"] == -(-H // 8)                  # one per strip
    bright, read = g.evaluate("bright", frame=1), g.evaluate("read", frame=1)
    # a layer no node changed comes back as a view of the Read's array, not a joined copy
    assert np.shares_memory(bright.layers["diffuse_key"], read.layers["diffuse_key"])
    np.testing.assert_array_equal(bright.layers["diffuse_key"], read.layers["diffuse_key"])
    assert not np.shares_memory(bright.main, read.main)


def test_a_change_recomputes_only_the_strips_downstream(pattern):
    g = every_pointwise_node(pattern, 8, 2)
    g.evaluate(frame=1)
    before = dict(g.computed)
    g["add"].set(channels="rgb")
    g.evaluate(frame=1)
    again = {n: g.computed[n] - before.get(n, 0) for n in g.nodes}
    strips = -(-H // 8)
    assert again == {n: (strips if n in ("add", "inside", "keymix", "display") else 0) for n in g.nodes}
