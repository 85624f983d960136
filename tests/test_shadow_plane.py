"""The shadow of a small hair patch on a plane against a brute-force CPU reference: rays from the plane
to the light tested exactly against every hair's ribbon (facing the light, as RenderMan draws curves),
averaged over the lookup's footprint (the texel's box convolved with the tent filter)."""

import numpy as np
import pytest

from hairpass import scene as sc
from hairpass import shadow
from hairpass.model import Hairs, Mesh

DIRECTION = np.array([-0.3, -1.0, -0.2]) / np.linalg.norm([-0.3, -1.0, -0.2])


def patch(n=40, seed=4):
    rng = np.random.default_rng(seed)
    root = np.c_[rng.uniform(-0.15, 0.15, n), np.full(n, 0.3), rng.uniform(-0.15, 0.15, n)]
    lean = np.c_[rng.normal(0, 1, n), np.zeros(n), rng.normal(0, 1, n)]
    lean /= np.linalg.norm(lean, axis=1, keepdims=True)
    up = np.array([0.0, 1.0, 0.0])
    P = np.stack([root, root + 0.05 * up + 0.01 * lean, root + 0.09 * up + 0.05 * lean,
                  root + 0.11 * up + 0.10 * lean], 1)
    return Hairs.from_arrays(P, width=[0.012, 0.006], opacity=[0.8, 0.4])


def plane():
    P = np.array([[-1, 0, -1], [1, 0, -1], [1, 0, 1], [-1, 0, 1]], np.float32)
    return Mesh(P=P, N=np.tile(np.float32([0, 1, 0]), (4, 1)), triangles=np.array([[0, 1, 2], [0, 2, 3]], np.int32),
                uv=np.zeros((2, 3, 2), np.float32))


def bezier(P, t):
    t = t[None, :, None]
    s = 1 - t
    return (s ** 3 * P[:, None, 0] + 3 * s * s * t * P[:, None, 1] + 3 * s * t * t * P[:, None, 2]
            + t ** 3 * P[:, None, 3])


def footprint(n=12):
    """1D quadrature of the lookup's footprint in texels: the texel's box convolved with the tent of
    radius 1 (support [-1.5, 1.5]); returns n offsets and their weights (summing to 1)."""
    o = (np.arange(n) + 0.5) / n * 3.0 - 1.5
    y = np.linspace(-0.5, 0.5, 201)
    w = np.maximum(0.0, 1.0 - np.abs(o[:, None] - y[None])).mean(1)
    return o, w / w.sum()


def reference(hairs, Q, frame, steps=48):
    """Transmittance of rays from the points Q toward the light, integrated over the lookup's footprint
    in the plane perpendicular to the light (a 12 x 12 quadrature of box(texel) * tent(1 texel))."""
    f = DIRECTION
    s = frame.M[0, :3] / np.linalg.norm(frame.M[0, :3])
    u = np.cross(f, s)
    texel = frame.texel0
    o, w1 = footprint()
    ox, oy = np.meshgrid(o, o)
    weight = np.outer(w1, w1).ravel()
    # 2D positions of every ray in the light's (s, u) plane, and the points' depths
    rx = (Q @ s)[:, None] + ox.ravel()[None] * texel
    ry = (Q @ u)[:, None] + oy.ravel()[None] * texel
    qd = np.repeat((Q @ f)[:, None], rx.shape[1], 1)
    rx, ry, qd = rx.ravel(), ry.ravel(), qd.ravel()
    T = np.ones(rx.shape)
    t = np.linspace(0, 1, steps + 1)
    C = bezier(hairs.P.astype(np.float64), t)                # (H, steps+1, 3), a fine centre line
    for h in range(len(hairs)):
        a2 = np.stack([C[h] @ s, C[h] @ u], -1)              # projected along the light
        depth = C[h] @ f
        pad = 0.5 * hairs.width[h].max()
        near = np.nonzero((rx > a2[:, 0].min() - pad) & (rx < a2[:, 0].max() + pad)
                          & (ry > a2[:, 1].min() - pad) & (ry < a2[:, 1].max() + pad))[0]
        x, y, T_h = rx[near], ry[near], T[near]
        for k in range(steps):
            # the ribbon faces the light: seen from it, segment k's piece is the rectangle of points
            # whose foot on the segment lies inside it (0 <= w < 1, so joints count once) and whose
            # distance from it is under half the width there. Each crossing attenuates the ray.
            p0, d = a2[k], a2[k + 1] - a2[k]
            L2 = float(d @ d)
            if L2 < 1e-30:
                continue
            w = ((x - p0[0]) * d[0] + (y - p0[1]) * d[1]) / L2
            dist = np.abs((x - p0[0]) * d[1] - (y - p0[1]) * d[0]) / np.sqrt(L2)
            tt = t[k] + w * (t[k + 1] - t[k])
            half = 0.5 * (hairs.width[h, 0] + (hairs.width[h, 1] - hairs.width[h, 0]) * tt)
            hit = (w >= 0) & (w < 1) & (dist < half) & (min(depth[k], depth[k + 1]) < qd[near])
            alpha = hairs.opacity[h, 0] + (hairs.opacity[h, 1] - hairs.opacity[h, 0]) * tt
            T_h = np.where(hit, T_h * (1 - alpha), T_h)
        T[near] = T_h
    return (T.reshape(len(Q), -1) * weight[None]).sum(1)


def shadow_region(hairs, n=32):
    """Points on the plane y = 0 under the patch's shadow, and a margin round it."""
    pts = hairs.P.reshape(-1, 3).astype(np.float64)
    on_plane = pts - (pts[:, 1] / DIRECTION[1])[:, None] * DIRECTION
    lo, hi = on_plane.min(0) - 0.04, on_plane.max(0) + 0.04
    gx, gz = np.linspace(lo[0], hi[0], n), np.linspace(lo[2], hi[2], n)
    X, Z = np.meshgrid(gx, gz)
    return np.stack([X.ravel(), np.zeros(X.size), Z.ravel()], 1)


@pytest.fixture(scope="module")
def setup(gl_session):
    hairs = patch()
    s = sc.from_dict({"light": [{"name": "key", "type": "distant", "direction": DIRECTION.tolist(),
                                 "shadow": "deep", "shadow_resolution": 256}]})
    maps = shadow.build(gl_session, s, hairs, plane())
    Q = shadow_region(hairs)
    return hairs, maps, Q, reference(hairs, Q, maps.lights[0].frame)


def test_plane_shadow_matches_ray_traced_reference(setup, tmp_path):
    hairs, maps, Q, ref = setup
    got = maps.visibility(0, Q, is_hair=False)
    err = got - ref
    mae = float(np.abs(err).mean())
    shade = (ref < 0.98) | (got < 0.98)
    assert ref.min() < 0.3 and shade.mean() > 0.15, "the reference must actually see a shadow"
    if mae > 0.03:
        np.savez(tmp_path / "plane_shadow.npz", got=got, ref=ref, Q=Q)
    assert mae <= 0.03, f"MAE {mae:.4f} against the ray-traced reference (max {np.abs(err).max():.3f})"
    # where there is shadow at all: no bias (neither lighter nor darker overall), small error. The
    # bias is within the deep map's compression tolerance (shadow_error 0.01): it varies from -0.001
    # to -0.011 with the orientation of this 256² map's texel grid round the light (measured)
    assert abs(float(err[shade].mean())) <= 0.012
    assert float(np.abs(err[shade]).mean()) <= 0.06


def test_plane_deep_beats_depth_map(setup, gl):
    """The z-depth method draws thin hair opaque and aliased: the deep map is much nearer the truth."""
    hairs, maps, Q, ref = setup
    s = sc.from_dict({"light": [{"name": "key", "type": "distant", "direction": DIRECTION.tolist(),
                                 "shadow": "depth", "shadow_resolution": 256}]})
    depth = shadow.build(gl, s, hairs, plane())
    mae_deep = np.abs(maps.visibility(0, Q, False) - ref).mean()
    mae_depth = np.abs(depth.visibility(0, Q, False) - ref).mean()
    assert mae_deep < 0.5 * mae_depth


def test_plane_shadow_gpu_lookup_is_the_cpu_lookup(setup, gl):
    from hairpass.shadow import probe

    _, maps, Q, _ = setup
    assert np.abs(probe.visibility(gl, maps, 0, Q, False) - maps.visibility(0, Q, False)).max() < 1e-4
