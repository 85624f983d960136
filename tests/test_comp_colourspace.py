"""ColourSpace (colour-science) and DisplayTransform (sRGB, BT.709, ACES through OpenColorIO)."""

import warnings

import numpy as np
import pytest

from comp.image import planes
from comp.nodes.colourspace import ColourSpace, DisplayTransform

rng = np.random.default_rng(4)
X = rng.uniform(0, 2, (4, 5, 4)).astype(np.float32)


def _colour():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import colour
    return colour


def test_colourspace_matches_colour_science_and_round_trips():
    colour = _colour()
    out = ColourSpace(src="Rec.709", dst="ACEScg").apply(in_=planes(X)).rgba
    ref = colour.RGB_to_RGB(X[..., :3].astype(np.float64), colour.RGB_COLOURSPACES["ITU-R BT.709"],
                            colour.RGB_COLOURSPACES["ACEScg"], chromatic_adaptation_transform="Bradford")
    np.testing.assert_allclose(out[..., :3], ref, rtol=1e-5, atol=1e-6)
    np.testing.assert_array_equal(out[..., 3], X[..., 3])
    back = ColourSpace(src="ACEScg", dst="Rec.709").apply(in_=planes(out)).rgba
    np.testing.assert_allclose(back, X, rtol=1e-5, atol=1e-5)
    # Rec.709 and sRGB share primaries and white: the linear conversion is the identity
    same = ColourSpace(src="sRGB", dst="Rec.709").apply(in_=planes(X)).rgba
    np.testing.assert_allclose(same, X, atol=1e-6)
    # white stays white (adaptation maps D65 white to ACES white)
    white = ColourSpace(src="Rec.709", dst="ACEScg").apply(in_=planes(np.ones((1, 1, 4)))).rgba
    np.testing.assert_allclose(white[0, 0, :3], 1.0, atol=1e-4)


@pytest.mark.parametrize("display, f", [
    ("sRGB", lambda L: np.where(L <= 0.0031308, 12.92 * L, 1.055 * np.power(np.maximum(L, 0), 1 / 2.4) - 0.055)),
    ("Rec.709", lambda L: np.where(L < 0.018, 4.5 * L, 1.099 * np.power(np.maximum(L, 0), 0.45) - 0.099)),
])
def test_display_encodings_are_the_formulas_unclamped_and_leave_alpha(display, f):
    out = DisplayTransform(display=display).apply(in_=planes(X)).rgba
    np.testing.assert_allclose(out[..., :3], f(X[..., :3].astype(np.float64)), rtol=1e-5, atol=1e-6)
    assert out[..., :3].max() > 1.0  # not clamped
    np.testing.assert_array_equal(out[..., 3], X[..., 3])


def test_aces_view_through_opencolorio():
    grey = np.zeros((1, 4, 4), np.float32)
    grey[0, :, :3] = np.array([0.0, 0.18, 1.0, 16.0])[:, None]
    grey[..., 3] = 0.7
    out = DisplayTransform(display="ACES").apply(in_=planes(grey)).rgba
    v = out[0, :, 0]
    assert np.all(np.diff(v) > 0) and v[0] < 0.01 and 0.25 < v[1] < 0.5 and v[3] <= 1.0 + 1e-3  # a tone curve
    np.testing.assert_allclose(out[0, :, 0], out[0, :, 1], atol=1e-4)  # neutral stays neutral
    np.testing.assert_array_equal(out[..., 3], np.float32(0.7))
