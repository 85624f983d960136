"""The A-buffer of the resolve (glsl/render_resolve.comp.glsl): fragments of one pixel combine by where
they lie in it (a 32-point coverage mask each, hairpass/render/subsamples.py), not as if uncorrelated."""

import numpy as np
import pytest

from hairpass.model import Hairs
from hairpass.render import render_frame
from hairpass.render import subsamples

from test_render import alpha, make_scene, straight

W, H = 128, 96


def render(gl, P, width, opacity=(1.0, 1.0)):
    P = np.concatenate(P) if isinstance(P, list) else P
    hairs = Hairs.from_arrays(P, width=np.tile(width, (len(P), 1)) if np.ndim(width) == 1 else width,
                              opacity=np.tile(opacity, (len(P), 1)))
    return alpha(render_frame(make_scene(res=(W, H)), ctx=gl, hairs=hairs))


def test_the_table_is_the_half_planes_of_the_points():
    pts = subsamples.points()
    assert len(np.unique(np.floor((pts[:, 0] + 0.5) * 32))) == 32 == len(np.unique(np.floor((pts[:, 1] + 0.5) * 32)))
    table = subsamples.half_plane_masks()
    a = 2 * np.pi * np.arange(subsamples.ANGLES) / subsamples.ANGLES
    d = np.linspace(-subsamples.REACH, subsamples.REACH, subsamples.OFFSETS)
    rng = np.random.default_rng(2)
    for k, j in zip(rng.integers(0, subsamples.ANGLES, 200), rng.integers(0, subsamples.OFFSETS, 200)):
        inside = pts @ [np.cos(a[k]), np.sin(a[k])] + d[j] >= 0
        assert table[k, j] == sum(1 << i for i in np.nonzero(inside)[0])
    assert np.all(table[:, 0] == 0) and np.all(table[:, -1] == 0xFFFFFFFF)


def test_a_hair_drawn_twice_covers_what_it_covers_once(gl):
    """Two identical opaque hairs three pixels wide: where the nearer covers the pixel (its points all,
    its area whole) it hides the other entirely, so the coverage is one hair's (the uncorrelated blend
    would give a + a - a^2); on its edges, where a mask's points only sample the area, the farther adds
    less than that blend would. (A thin hair's points stand for more of the pixel than it covers, each
    closed only by its share: two identical thin hairs, a case interpolation never makes, then hide
    each other only partly; independent ones combine as they should, tests/test_render_reference.py.)"""
    P = straight([-0.4, 0.013, 0.0], [0.4, 0.1, 0.0])
    wide = [0.06, 0.06]   # ~2.7 px at the hair's distance
    one = render(gl, P, wide)
    two = render(gl, [P, P], wide)
    full, edge = one > 0.999, (one > 0.05) & (one < 0.95)
    assert full.sum() > 40 and edge.sum() > 40
    assert np.abs(two - one)[full].max() < 1e-5
    assert np.all(two - one <= one * (1 - one) + 1e-5)
    assert (two - one)[edge].mean() < 0.5 * (one * (1 - one))[edge].mean()


def test_hairs_side_by_side_in_a_pixel_add_up(gl):
    """Two thin parallel hairs a third of a pixel apart share pixels but not points: the coverage is the
    sum of their areas, exactly where their masks do not meet."""
    sc = make_scene(res=(W, H))
    from hairpass.render.camera import make_view

    px = 1.0 / make_view(sc.camera).focal_px * 4.0   # one pixel at the hairs' distance (eye at z = 4)
    a = straight([-0.4, 0.25 * px, 0.0], [0.4, 0.25 * px, 0.0])   # both inside the row above y = 0
    b = straight([-0.4, 0.65 * px, 0.0], [0.4, 0.65 * px, 0.0])
    w = [0.25 * px, 0.25 * px]
    A, B, both = render(gl, a, w), render(gl, b, w), render(gl, [a, b], w)
    shared = (A > 0.02) & (B > 0.02)
    assert shared.sum() > 30
    # uncorrelated would be A + B - AB; side by side the union is the sum
    assert np.abs(both[shared] - (A + B)[shared]).max() < 0.02
    assert np.abs(both[shared] - (A + B - A * B)[shared]).mean() > 0.02


def test_semi_transparent_hair_over_itself(gl):
    """Opacity 0.5 twice where the hair covers the whole pixel: 0.5 + 0.5 x 0.5."""
    P = straight([-0.4, 0.013, 0.0], [0.4, 0.1, 0.0])
    one = render(gl, P, [0.06, 0.06], (0.5, 0.5))
    two = render(gl, [P, P], [0.06, 0.06], (0.5, 0.5))
    full = one > 0.4999
    assert full.sum() > 40
    assert np.allclose(two[full], 0.75, atol=1e-5) and np.allclose(one[full], 0.5, atol=1e-5)


def test_without_masks_fragments_blend_as_uncorrelated(gl):
    """[render] masks = false: the old blend, 1 - (1 - a)(1 - a) for a hair drawn twice."""
    from dataclasses import replace

    from hairpass.render import RenderSettings

    P = straight([-0.4, 0.013, 0.0], [0.4, 0.1, 0.0])
    hairs = lambda n: Hairs.from_arrays(np.concatenate([P] * n), width=np.tile([0.006, 0.004], (n, 1)))
    off = replace(RenderSettings(), masks=False)
    one = alpha(render_frame(make_scene(res=(W, H)), ctx=gl, hairs=hairs(1), settings=off))
    two = alpha(render_frame(make_scene(res=(W, H)), ctx=gl, hairs=hairs(2), settings=off))
    assert (one > 0.1).sum() > 30
    assert np.allclose(two, 1 - (1 - one) ** 2, atol=2e-5)
