"""Grade: gain, offset, gamma, saturation per channel, on unpremultiplied colour."""

import numpy as np

from comp.image import planes
from comp.nodes.grade import Grade

rng = np.random.default_rng(11)
C = rng.uniform(0.05, 1, (5, 5, 3)).astype(np.float32)
A = rng.uniform(0.2, 1, (5, 5, 1)).astype(np.float32)
PRE = np.concatenate([C * A, A], axis=-1)


def _grade(c, gain, offset, gamma, sat):
    c1 = c * gain + offset
    c2 = np.where(c1 > 0, np.power(np.maximum(c1, 0), 1 / np.asarray(gamma)), c1)
    y = c2 @ np.array([0.2126, 0.7152, 0.0722])
    return y[..., None] + np.asarray(sat) * (c2 - y[..., None])


def test_grade_formula_on_unpremultiplied_colour():
    kw = dict(gain=[1.2, 0.9, 1.0], offset=[0.01, 0.0, -0.02], gamma=[1.0, 2.2, 0.8], saturation=[0.5, 1.0, 1.5])
    out = Grade(**kw).apply(in_=planes(PRE)).rgba
    ref = _grade(C, *kw.values()) * A
    np.testing.assert_allclose(out[..., :3], ref, rtol=1e-5, atol=1e-6)
    np.testing.assert_array_equal(out[..., 3:], A)


def test_defaults_are_identity_and_saturation_zero_is_grey():
    np.testing.assert_allclose(Grade().apply(in_=planes(PRE)).rgba, PRE, rtol=1e-6)
    grey = Grade(saturation=0.0).apply(in_=planes(PRE)).rgba
    np.testing.assert_allclose(grey[..., 0], grey[..., 1], rtol=1e-6)
    np.testing.assert_allclose(grey[..., 0] / A[..., 0], C @ np.float32([0.2126, 0.7152, 0.0722]), rtol=1e-5)


def test_straight_input():
    out = Grade(gain=2.0, premultiplied=False).apply(in_=planes(PRE)).rgba
    np.testing.assert_allclose(out[..., :3], 2 * PRE[..., :3], rtol=1e-6)


def test_an_identity_grade_on_straight_colour_passes_every_float_through():
    """The Shake preset's per-light gains at rest: no value changes, NaN and negatives included."""
    odd = PRE.copy()
    odd[0, 0] = [np.nan, -0.5, np.inf, 0.3]
    out = Grade(premultiplied=False).apply(in_=planes(odd)).rgba
    np.testing.assert_array_equal(out, odd)
    assert Grade(premultiplied=False).identity() and not Grade(gain=[1, 1, 1.01], premultiplied=False).identity()
