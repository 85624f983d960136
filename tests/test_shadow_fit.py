"""The light's frame fitted to the frame's points (``hairpass.shadow.lightspace.fit``): made a chunk of
points at a time, it is the frame the whole array at once gives, to the bit, for distant and spot lights
(points behind a spot included), so a large groom's map is the one it always was."""

import numpy as np
import pytest

from hairpass import scene as sc
from hairpass.shadow import lightspace

LIGHTS = {
    "distant": {"name": "key", "type": "distant", "direction": [-0.4, -1.0, -0.3], "shadow": "deep"},
    "spot": {"name": "fill", "type": "spot", "position": [0.9, 1.4, 0.6], "direction": [-0.9, -1.4, -0.6],
             "cone_angle": 50.0, "penumbra": 5.0, "shadow": "deep"},
}


def fit_at_once(light, P, pad, helpers=lightspace.WORLD_UP):
    """The fit as one pass over every point in float64 (the formula of the module, unchunked)."""
    res = int(light.shadow_resolution)
    f = np.asarray(light.direction, np.float64)
    f = f / np.linalg.norm(f)
    s, u = lightspace._basis(f, helpers)
    P = np.asarray(P, np.float64).reshape(-1, 3)
    B = lightspace.BORDER_TEXELS
    if light.type == "distant":
        a, b, d = P @ s, P @ u, P @ f
        half = max(0.5 * max(a.max() - a.min(), b.max() - b.min()) + pad, 1e-6) / (1.0 - 2.0 * B / res)
        return (0.5 * (a.max() + a.min()), 0.5 * (b.max() + b.min()), half, d.min() - pad, d.max() + pad)
    rel = P - np.asarray(light.position, np.float64)
    d = rel @ f
    front = d > 1e-6
    dd = d[front]
    tx, ty = np.abs(rel[front] @ s) + pad, np.abs(rel[front] @ u) + pad
    return float(max((tx / dd).max(), (ty / dd).max())), float(dd.min() - pad), float(dd.max() + pad)


@pytest.mark.parametrize("kind", ["distant", "spot"])
def test_the_fit_in_chunks_is_the_fit_at_once(kind, monkeypatch):
    rng = np.random.default_rng(9)
    light = sc.from_dict({"light": [LIGHTS[kind]]}).lights[0]
    f = np.asarray(light.direction, np.float64) / np.linalg.norm(light.direction)
    s, u = lightspace._basis(f)
    # wider along the map's second axis than its first: that axis decides the fit
    P = (rng.normal(scale=0.05, size=(5003, 3)) + np.outer(rng.uniform(-0.3, 0.3, 5003), u)
         + np.outer(rng.uniform(-0.1, 0.1, 5003), s)).astype(np.float32)
    if kind == "spot":
        P[:40] = np.array([3.0, 4.0, 2.0], np.float32)   # behind the spot light: not in its frame
    monkeypatch.setattr(lightspace, "CHUNK", 256)
    got = lightspace.fit(light, P, 0.003)
    monkeypatch.setattr(lightspace, "CHUNK", 1 << 30)
    whole = lightspace.fit(light, P, 0.003)
    assert np.array_equal(got.M, whole.M) and (got.zmin, got.zmax) == (whole.zmin, whole.zmax)
    assert (got.texel0, got.texel1) == (whole.texel0, whole.texel1)
    ref = fit_at_once(light, P, 0.003)
    if kind == "distant":
        cs, cu, half, zmin, zmax = ref
        assert np.array_equal(got.M[0, :3], s / half) and got.M[0, 3] == -cs / half
        assert np.array_equal(got.M[1, :3], u / half) and got.M[1, 3] == -cu / half
        span = max(zmax - zmin, 1e-6)
        assert got.zmax == (zmax + 0.01 * span + 1e-6) - (zmin - 0.01 * span - 1e-6)
    else:
        t_fit, zmin, zmax = ref
        t = t_fit
        assert t_fit < np.tan(np.radians(0.5 * light.cone_angle + light.penumbra))   # the points, not the cone
        assert got.texel1 == 2.0 * (t / (1.0 - 2.0 * lightspace.BORDER_TEXELS / light.shadow_resolution)) \
            / light.shadow_resolution
