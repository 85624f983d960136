"""The merges against their formulas (premultiplied RGBA)."""

import numpy as np
import pytest

from comp.image import planes
from comp.nodes.merge import Add, Inside, KeyMix, Multiply, Outside, Over, Subtract

rng = np.random.default_rng(3)
FG = rng.uniform(0, 1, (5, 7, 4)).astype(np.float32)
BG = rng.uniform(0, 1, (5, 7, 4)).astype(np.float32)
M = rng.uniform(0, 1, (5, 7, 4)).astype(np.float32)


@pytest.mark.parametrize("cls, op", [(Multiply, np.multiply), (Add, np.add), (Subtract, np.subtract)])
def test_arithmetic(cls, op):
    fg, bg = planes(FG), planes(BG, extra=np.ones((5, 7)))
    out = cls().apply(fg=fg, bg=bg)
    np.testing.assert_allclose(out.rgba, op(FG, BG), rtol=1e-6)
    assert "extra" in out.layers  # the bg stream's layers pass through
    rgb = cls(channels="rgb").apply(fg=fg, bg=bg).rgba
    np.testing.assert_allclose(rgb[..., :3], op(FG, BG)[..., :3], rtol=1e-6)
    np.testing.assert_array_equal(rgb[..., 3], BG[..., 3])


def test_over_is_porter_duff():
    out = Over().apply(fg=planes(FG), bg=planes(BG)).rgba
    np.testing.assert_allclose(out, FG + BG * (1 - FG[..., 3:4]), rtol=1e-6)
    opaque = FG.copy()
    opaque[..., 3] = 1
    np.testing.assert_array_equal(Over().apply(fg=planes(opaque), bg=planes(BG)).rgba, opaque)


def test_inside_outside_and_keymix():
    fg, bg, m = planes(FG), planes(BG), planes(M, matte=M[..., 0])
    np.testing.assert_allclose(Inside().apply(fg=fg, mask=m).rgba, FG * M[..., 3:4], rtol=1e-6)
    np.testing.assert_allclose(Outside().apply(fg=fg, mask=m).rgba, FG * (1 - M[..., 3:4]), rtol=1e-6)
    ins = Inside(mask_channel="matte.Y").apply(fg=fg, mask=m).rgba
    np.testing.assert_allclose(ins, FG * M[..., :1], rtol=1e-6)
    k = KeyMix().apply(fg=fg, bg=bg, mask=m).rgba
    np.testing.assert_allclose(k, FG * M[..., 3:4] + BG * (1 - M[..., 3:4]), rtol=1e-5, atol=1e-6)
    # inside + outside of the same mask is the whole
    np.testing.assert_allclose(Inside().apply(fg=fg, mask=m).rgba + Outside().apply(fg=fg, mask=m).rgba,
                               FG, rtol=1e-5)
