"""The skin in the map (an opaque body shadows the fur on its far side), and the bias: no self-shadow
acne on a lit hair patch, while a hair just under another is still shadowed (not detached)."""

import numpy as np
import pytest

from hairpass import scene as sc
from hairpass import shadow
from hairpass.model import Hairs, Mesh

MODES = ["deep", "depth", "opacity"]


def sphere(r=0.5, n_lat=24, n_lon=48):
    th = np.linspace(0, np.pi, n_lat + 1)
    ph = np.linspace(0, 2 * np.pi, n_lon, endpoint=False)
    T, Ph = np.meshgrid(th, ph, indexing="ij")
    N = np.stack([np.sin(T) * np.cos(Ph), np.cos(T), np.sin(T) * np.sin(Ph)], -1).reshape(-1, 3)
    tris = []
    for i in range(n_lat):
        for j in range(n_lon):
            a, b = i * n_lon + j, i * n_lon + (j + 1) % n_lon
            c, d = a + n_lon, b + n_lon
            tris += [[a, c, b], [b, c, d]]
    tris = np.array(tris, np.int32)
    return Mesh(P=(r * N).astype(np.float32), N=N.astype(np.float32), triangles=tris,
                uv=np.zeros((len(tris), 3, 2), np.float32))


def fur(n=400, r=0.5, length=0.05, seed=2):
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(n, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    root = v * r * 0.995
    P = np.stack([root + v * length * k / 3 for k in range(4)], 1)
    return Hairs.from_arrays(P, width=[0.004, 0.002], opacity=[0.9, 0.9], surface_normal=v)


def scene(mode, res=128, direction=(0, -1, 0), **extra):
    return sc.from_dict({"light": [{"name": "key", "type": "distant", "direction": list(direction),
                                    "shadow": mode, "shadow_resolution": res, **extra}]})


@pytest.mark.parametrize("mode", MODES)
def test_skin_shadows_fur_on_its_far_side(gl, mode):
    hairs = fur()
    maps = shadow.build(gl, scene(mode), hairs, sphere())
    mid = 0.5 * (hairs.P[:, 1] + hairs.P[:, 2])
    n = hairs.surface_normal
    far = n[:, 1] < -0.6          # under the body (the light shines down -y): inside its silhouette
    near = n[:, 1] > 0.7
    v = maps.visibility(0, mid, is_hair=True)
    assert v[far].max() < 0.02, f"{mode}: fur under the body gets light: max V {v[far].max():.3f}"
    assert np.median(v[near]) > 0.8, f"{mode}: fur facing the light is dark: median V {np.median(v[near]):.3f}"
    # without the skin in the map the far side would be lit by the sparse fur alone
    bare = shadow.build(gl, scene(mode), hairs, None).visibility(0, mid, is_hair=True)
    assert np.median(bare[far]) > 0.5


def tilted_patch(y=0.3, n=12, spacing=0.06, width=0.012, opacity=1.0):
    """Parallel straight hairs at 45 degrees to a light shining down -y, side by side in z: from the
    light no hair covers another."""
    z = (np.arange(n) - (n - 1) / 2) * spacing
    t = np.linspace(0, 1, 4)[None, :, None]
    root = np.stack([np.full(n, -0.1), np.full(n, y), z], 1)[:, None]
    P = root + t * np.array([0.2, 0.2, 0.0])
    return Hairs.from_arrays(P, width=[width, width], opacity=[opacity, opacity])


@pytest.mark.parametrize("mode", MODES)
def test_no_acne_on_a_lit_patch(gl, mode):
    hairs = tilted_patch()
    maps = shadow.build(gl, scene(mode, res=256), hairs, None)
    t = np.linspace(0.02, 0.98, 60)
    P0, P3 = hairs.P[:, 0].astype(np.float64), hairs.P[:, 3].astype(np.float64)
    pts = (P0[:, None] + t[None, :, None] * (P3 - P0)[:, None]).reshape(-1, 3)
    v = maps.visibility(0, pts, is_hair=True)
    assert v.min() >= 0.99, f"{mode}: acne, min V {v.min():.3f} on a patch nothing shadows"


@pytest.mark.parametrize("mode", MODES)
def test_bias_does_not_detach_close_shadows(gl, mode):
    """An opaque hair layer 4 texels above another: the lower one is in its shadow."""
    top = tilted_patch(y=0.3, spacing=0.012, width=0.02)   # overlapping: an opaque sheet from the light
    maps0 = shadow.build(gl, scene(mode, res=256), top, None)
    texel = maps0.lights[0].frame.texel0
    low = tilted_patch(y=0.3 - 4 * texel, spacing=0.012, width=0.02)
    maps = shadow.build(gl, scene(mode, res=256), Hairs.concat([top, low]), None)
    t = np.linspace(0.3, 0.7, 20)
    P0, P3 = low.P[3:-3, 0].astype(np.float64), low.P[3:-3, 3].astype(np.float64)
    pts = (P0[:, None] + t[None, :, None] * (P3 - P0)[:, None]).reshape(-1, 3)
    v = maps.visibility(0, pts, is_hair=True)
    # the opacity map spreads each layer's opacity linearly over the layer's depth (Yuksel & Keyser's
    # interpolation), so just under an opaque layer it is only partly dark: its own limit, not the bias's
    limit = 0.3 if mode == "opacity" else 0.1
    assert v.max() < limit, f"{mode}: the shadow detaches: V up to {v.max():.3f} 4 texels under an opaque layer"
