"""An analytic slab: layers of hair at known depths, each of known coverage and opacity, under a distant
light. Past layer k the mean visibility is the product formula prod_j<=k (1 - alpha_j c_j) (the layers
run crosswise or at incommensurate spacings, so their coverages are independent), flat between layers."""

import numpy as np
import pytest

from hairpass import scene as sc
from hairpass import shadow
from hairpass.model import Hairs

# height (the light shines down -y), axis the hairs run along, spacing, width, opacity
LAYERS = [(0.6, "x", 0.08, 0.04, 0.6), (0.4, "z", 0.12, 0.03, 1.0), (0.2, "x", 0.0937, 0.0375, 0.5)]


def slab_hairs():
    parts = []
    for y, axis, spacing, width, alpha in LAYERS:
        offs = np.arange(-1.0, 1.0 + 1e-9, spacing)
        t = np.linspace(-1.0, 1.0, 4)
        P = np.zeros((len(offs), 4, 3), np.float32)
        P[..., 1] = y
        along, across = (0, 2) if axis == "x" else (2, 0)
        P[..., along] = t
        P[..., across] = offs[:, None]
        parts.append(Hairs.from_arrays(P, width=[width, width], opacity=[alpha, alpha]))
    return Hairs.concat(parts)


def expected_after(k):
    return float(np.prod([1 - a * (w / s) for (_, _, s, w, a) in LAYERS[:k]]))


@pytest.fixture(scope="module")
def slab_maps(gl_session):
    s = sc.from_dict({"light": [{"name": "key", "type": "distant", "direction": [0, -1, 0],
                                 "shadow": "deep", "shadow_resolution": 192}]})
    return shadow.build(gl_session, s, slab_hairs(), None)


def mean_visibility(maps, y):
    g = np.linspace(-0.6, 0.6, 80)
    X, Z = np.meshgrid(g, g)
    P = np.stack([X.ravel(), np.full(X.size, y), Z.ravel()], 1)
    return float(maps.visibility(0, P, is_hair=True).mean())


@pytest.mark.parametrize("k,heights", [(0, (0.75, 0.65)), (1, (0.55, 0.45)), (2, (0.35, 0.25)),
                                        (3, (0.15, 0.02))])
def test_slab_steps_follow_the_product_formula(slab_maps, k, heights):
    eps = slab_maps.lights[0].eps
    v = [mean_visibility(slab_maps, y) for y in heights]
    want = expected_after(k)
    for y, got in zip(heights, v):
        assert abs(got - want) <= 0.015, f"below {k} layers, y={y}: mean V {got:.4f}, formula {want:.4f}"
    # flat between the layers (compression may tilt a step by its tolerance)
    assert abs(v[0] - v[1]) <= 2 * eps + 1e-3


def test_slab_nodes_bounded_by_layers(slab_maps):
    """Each layer is one step of a texel's V, and a step after a flat run is one node: at most one node
    per layer, never more (nothing invented), and as many as the layers over the texel (none missed)."""
    m = slab_maps.lights[0]
    assert m.stats["fragments"] > 0
    assert int(m.index[..., 1].max()) <= len(LAYERS)
    # texels inside the slab: a layer of width w every s covers w / s of them, and reaches (samples of)
    # at most (w + 1 texel) / s
    res, t = m.frame.resolution, m.frame.texel0
    x, y, _ = m.frame.project(np.array([[-0.9, 0.5, -0.9], [0.9, 0.5, 0.9]]))
    (x0, x1), (y0, y1) = np.sort(x).astype(int), np.sort(y).astype(int)
    inner = m.index[y0:y1, x0:x1, 1].mean()
    lo = sum(w / s for (_, _, s, w, _) in LAYERS)
    hi = sum((w + t) / s for (_, _, s, w, _) in LAYERS)
    assert lo <= inner <= hi, f"{inner:.3f} nodes per texel, layers over a texel: {lo:.3f}..{hi:.3f}"
