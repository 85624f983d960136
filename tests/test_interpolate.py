"""Interpolation invariants: counts, barycentric uniformity, determinism, frames, backends, modes."""

import dataclasses

import numpy as np
import pytest

from hairpass.errors import InputError
from hairpass.interpolate import InterpolateOptions, counts, expected_count, interpolate, iter_interpolate
from hairpass.interpolate import modes, reference, sampling, synthetic
from hairpass import random as rnd
from hairpass.model import Hairs


def one_triangle(density=20000.0, T=1):
    """T copies of one triangle (0,0,0)-(1,0,0)-(0,1,0) with distinct ids, CVs straight up."""
    P = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    ch = synthetic.from_mesh(P, [[0, 1, 2]], density=density)
    return dataclasses.replace(ch, triangle_id=np.array([7], np.int64)) if T == 1 else ch


@pytest.fixture(scope="module")
def sphere():
    V, F = synthetic.icosphere(1)
    return synthetic.from_mesh(V, F, density=300.0, bend=0.5)


def test_hash_jit_matches_numpy_bit_for_bit():
    from drjit.llvm import Float, UInt32  # noqa: F401  (import after hairpass.jit configured LLVM)
    from hairpass.jit import drjit

    dr = drjit()
    x = np.arange(5000, dtype=np.uint32) * np.uint32(2654435761)
    k = np.arange(5000, dtype=np.uint32)
    ref = rnd.pcg4d(x, 12345, k, 2)
    jit = rnd.pcg4d_jit(dr, UInt32(x), UInt32(12345), UInt32(k), UInt32(2))
    for a, b in zip(ref, jit):
        assert np.array_equal(a, np.asarray(b))
    u = rnd.unit(ref[0])
    assert u.min() >= 0 and u.max() < 1


def test_barycentric_uniform_chi_square():
    """Samples of the Nalu fold over the triangle: equal counts in the 16 congruent sub-triangles."""
    n = 64000
    a, b, c, _, _ = reference.barycentric(np.full(n, 99, np.uint32), 0, np.arange(n, dtype=np.uint32))
    assert np.all(a >= 0) and np.all(b >= 0) and np.all(c >= -1e-7)
    assert np.allclose(a + b + c, 1, atol=1e-6)
    m = 4  # split into m² sub-triangles: cell (i, j) and whether it is the upper or lower half
    i = np.minimum((a * m).astype(int), m - 1)
    j = np.minimum((b * m).astype(int), m - 1)
    upper = (a * m - i) + (b * m - j) > 1
    cell = np.where(upper, m * m + i * m + j, i * m + j)
    valid = np.concatenate([[i * m + j for i in range(m) for j in range(m) if i + j <= m - 1],
                            [m * m + i * m + j for i in range(m) for j in range(m) if i + j <= m - 2]])
    obs = np.bincount(cell, minlength=2 * m * m)[valid]
    assert obs.sum() == n
    exp = n / (m * m)
    chi2 = ((obs - exp) ** 2 / exp).sum()
    # 15 degrees of freedom: the 99.9% quantile is 37.7
    assert chi2 < 37.7, (chi2, obs)


def test_mean_count_matches_density_times_area():
    T = 4000
    P = np.random.default_rng(1).random((3 * T, 3))
    tri = np.arange(3 * T, dtype=np.int32).reshape(T, 3)
    ch = synthetic.from_mesh(P, tri, density=1.0)
    area = ch.rest_area.astype(np.float64)
    ch = dataclasses.replace(ch, density=(2.37 / np.maximum(area, 1e-6)).astype(np.float32))
    n = counts(ch)
    e = ch.density.astype(np.float32) * ch.rest_area
    assert np.all((n == np.floor(e)) | (n == np.floor(e) + 1))
    frac = e - np.floor(e)
    # mean of the Bernoulli rounding matches the fractional parts within 4 standard errors
    extra = (n - np.floor(e)).sum()
    sd = np.sqrt((frac * (1 - frac)).sum())
    assert abs(extra - frac.sum()) < 4 * sd
    assert abs(n.sum() - expected_count(ch)) < 4 * sd + 1


def test_counts_and_barycentrics_identical_across_frames(sphere):
    """A deformed pose (new CVs, same ids and rest areas) gives the same counts and coordinates."""
    V, F = synthetic.icosphere(1)
    posed_V = V * np.array([1.3, 0.8, 1.0]) + 0.2
    posed = synthetic.from_mesh(posed_V, F, density=300.0, bend=0.5, rest_P=V)
    assert np.array_equal(posed.rest_area, sphere.rest_area)
    assert np.array_equal(counts(posed), counts(sphere))
    h0, h1 = interpolate(sphere), interpolate(posed)
    assert len(h0) == len(h1) and np.array_equal(h0.triangle_id, h1.triangle_id)
    assert np.array_equal(h0.rand, h1.rand)
    # the roots are the same barycentric combination of the corners in both poses
    w = _bary_of_roots(sphere, h0)
    w1 = _bary_of_roots(posed, h1)
    assert np.allclose(w, w1, atol=2e-4)
    assert not np.allclose(h0.P, h1.P)


def _bary_of_roots(ch, h):
    """(H, 3) barycentric coordinates of each hair's root in its triangle (least squares)."""
    rows = np.searchsorted(ch.triangle_id, h.triangle_id)
    X = ch.cvs[ch.triangles[rows], 0, :].astype(np.float64)
    A = np.stack([X[:, 0] - X[:, 2], X[:, 1] - X[:, 2]], axis=2)
    sol = np.einsum("hij,hj->hi", np.linalg.pinv(A), h.P[:, 0].astype(np.float64) - X[:, 2])
    return np.column_stack([sol, 1 - sol.sum(1)])


def test_deterministic_and_block_independent(sphere):
    a = interpolate(sphere)
    b = interpolate(sphere)
    c = Hairs.concat(list(iter_interpolate(sphere, InterpolateOptions(block=37))))
    for f in dataclasses.fields(Hairs):
        assert np.array_equal(getattr(a, f.name), getattr(b, f.name))
        assert np.array_equal(getattr(a, f.name), getattr(c, f.name))
    other = interpolate(sphere, InterpolateOptions(seed=5))
    assert not np.array_equal(a.P[: min(len(a), len(other))], other.P[: min(len(a), len(other))])


@pytest.mark.parametrize("modes", [{}, {"lod_fraction": 0.4}, {"guard": False}])
def test_many_blocks_fill_one_set_of_arrays_as_their_concatenation(sphere, modes):
    """``interpolate`` puts many blocks straight into arrays sized for the whole groom: the hairs, their
    dtypes and their order are the blocks' one after the other (a level of detail keeping fewer, and
    the guard hairs last, included)."""
    guard = Hairs.from_arrays(np.arange(24, dtype=np.float32).reshape(2, 4, 3), width=[0.01, 0.002])
    ch = dataclasses.replace(sphere, guard=guard)
    o = InterpolateOptions(block=37, **modes)
    parts = list(iter_interpolate(ch, o))
    assert len(parts) > 3
    a, b = interpolate(ch, o), Hairs.concat(parts)
    assert len(a) == sum(len(p) for p in parts)
    for f in dataclasses.fields(Hairs):
        x, y = getattr(a, f.name), getattr(b, f.name)
        assert x.dtype == y.dtype and np.array_equal(x, y), f.name
    a.validate()


@pytest.mark.parametrize("modes", [{}, {"smooth_roots": "pn"}, {"smooth_roots": "phong"}, {"clump": 0.6},
                                   {"lod_fraction": 0.5}])
def test_jit_kernel_equals_numpy_reference(sphere, modes):
    """Bit for bit in control-point mode, with every mode on top: the renderer picks numpy for small
    grooms in a process without Dr.Jit (hairpass.render.sources.backend_for) and must not change a bit."""
    a = interpolate(sphere, InterpolateOptions(backend="jit", **modes))
    b = interpolate(sphere, InterpolateOptions(backend="numpy", **modes))
    for f in dataclasses.fields(Hairs):
        assert np.array_equal(getattr(a, f.name), getattr(b, f.name)), f.name


def test_the_renderer_interpolates_small_grooms_with_numpy_until_drjit_is_imported(sphere, monkeypatch):
    import sys

    from hairpass.render import sources
    from hairpass.scene import Hair

    monkeypatch.delitem(sys.modules, "drjit", raising=False)
    plain = Hair(control="x.xml")
    assert sources.backend_for(sphere, plain) == "numpy"
    assert sources.backend_for(sphere, Hair(control="x.xml", params=True)) == "jit"   # float32 growing
    monkeypatch.setattr(sources, "JIT_FROM", 1)
    assert sources.backend_for(sphere, plain) == "jit"


def test_every_attribute_is_the_barycentric_blend():
    ch = one_triangle(density=400.0)
    rng = np.random.default_rng(3)
    ch = dataclasses.replace(ch, root_colour=rng.random((3, 3), dtype=np.float32),
                             uv=rng.random((3, 2), dtype=np.float32),
                             root_width=np.array([1, 2, 3], np.float32),
                             normal=np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1]], np.float32))
    h = interpolate(ch).validate()
    assert len(h) > 100 and np.all(h.triangle_id == 7)
    w = _bary_of_roots(ch, h)
    assert np.allclose(h.colour[:, 0], w @ ch.root_colour, atol=1e-5)
    assert np.allclose(h.surface_uv, w @ ch.uv, atol=1e-5)
    assert np.allclose(h.width[:, 0], w @ ch.root_width, atol=1e-4)
    assert np.allclose(h.opacity, w @ ch.opacity, atol=1e-5)
    n = w @ ch.normal
    assert np.allclose(h.surface_normal, n / np.linalg.norm(n, axis=1, keepdims=True), atol=1e-5)
    assert np.allclose(np.linalg.norm(h.surface_normal, axis=1), 1, atol=1e-6)
    assert 0.4 < h.rand.mean() < 0.6 and h.rand.min() >= 0 and h.rand.max() < 1


def test_guard_hairs_pass_through(sphere):
    guard = Hairs.from_arrays(np.arange(24, dtype=np.float32).reshape(2, 4, 3), width=[0.01, 0.002])
    ch = dataclasses.replace(sphere, guard=guard)
    h = interpolate(ch)
    assert len(h) == counts(sphere).sum() + 2
    assert np.array_equal(h.P[-2:], guard.P) and np.all(h.triangle_id[-2:] == -1)
    assert len(interpolate(ch, InterpolateOptions(guard=False))) == len(h) - 2


def test_bad_density_is_an_input_error():
    ch = one_triangle()
    ch = dataclasses.replace(ch, density=np.array([np.nan], np.float32))
    with pytest.raises(InputError, match="triangle 7"):
        interpolate(ch)
    with pytest.raises(InputError, match="clump"):
        InterpolateOptions(clump=2).check()
    with pytest.raises(InputError, match="save_params = true"):  # no groom parameters in the file
        interpolate(one_triangle(), InterpolateOptions(params=True))


# ---- modes -------------------------------------------------------------------------------------

def test_smooth_roots_on_a_coarse_icosphere_ten_times_closer():
    V, F = synthetic.icosphere(1)  # 80 faces
    ch = synthetic.from_mesh(V, F, density=2000.0)
    flat = np.abs(np.linalg.norm(interpolate(ch).P[:, 0], axis=1) - 1).mean()
    pn = np.abs(np.linalg.norm(interpolate(ch, InterpolateOptions(smooth_roots="pn")).P[:, 0], axis=1) - 1).mean()
    phong = np.abs(np.linalg.norm(interpolate(ch, InterpolateOptions(smooth_roots="phong")).P[:, 0], axis=1) - 1).mean()
    assert flat / pn >= 10, (flat, pn)
    assert flat / phong >= 10, (flat, phong)
    # the corners stay put: a hair at a vertex does not move
    X = ch.cvs[ch.triangles[:, :1], 0, :][:, 0]
    off = modes.smooth_root_offset(ch.cvs[ch.triangles, 0, :], modes.vertex_normals(ch)[ch.triangles],
                                   np.tile([1.0, 0, 0], (len(X), 1)), "pn")
    assert np.abs(off).max() < 1e-6


def test_clumping_pulls_tips_together_and_keeps_roots(sphere):
    base = interpolate(sphere)
    o = InterpolateOptions(clump=1.0, clump_noise=0.0, clump_size=0.15)
    cl = interpolate(sphere, o)
    assert np.array_equal(base.P[:, 0], cl.P[:, 0])
    # each clump (same tip after full clumping) holds several hairs
    tips = np.round(cl.P[:, 3], 5)
    _, inverse, sizes = np.unique(tips, axis=0, return_inverse=True, return_counts=True)
    assert sizes.mean() > 3
    # frame-stable: the same clump membership in a deformed pose
    V, F = synthetic.icosphere(1)
    posed = synthetic.from_mesh(V * 1.2, F, density=300.0, bend=0.5, rest_P=V)
    tips1 = np.round(interpolate(posed, o).P[:, 3], 5)
    _, inverse1 = np.unique(tips1, axis=0, return_inverse=True)
    same = inverse[:, None] == inverse[None, :]
    assert np.array_equal(same, inverse1[:, None] == inverse1[None, :])


def test_lod_keeps_area_and_thins_smoothly(sphere):
    ch = dataclasses.replace(sphere, density=np.full(sphere.n_triangles, 3000, np.float32))
    full = interpolate(ch)
    area_full = full.width.sum()
    for f in (0.8, 0.5, 0.2):
        h = interpolate(ch, InterpolateOptions(lod_fraction=f, lod_band=0.1))
        assert len(h) < len(full)
        assert abs(h.width.sum() / area_full - 1) < 0.03, f
    # the rank never changes: a lower f keeps a subset of the hairs of a higher f
    keep = lambda f: set(map(tuple, np.round(interpolate(ch, InterpolateOptions(lod_fraction=f)).P[:, 0], 6)))
    assert keep(0.3) <= keep(0.6)
    # a small change of f changes each hair's width only a little (no popping)
    w1 = modes.lod_weight(np.linspace(0, 1, 10001), np.full(10001, 0.50), 0.1) * 0.50
    w2 = modes.lod_weight(np.linspace(0, 1, 10001), np.full(10001, 0.51), 0.1) * 0.51
    assert np.abs(w1 - w2).max() < 0.11
    assert abs(w1.mean() - 0.5) < 1e-3


def test_lod_from_camera_and_detail(sphere):
    from hairpass.scene import Camera

    near = Camera(np.array([0, 0, 3.0]), np.zeros(3), np.array([0, 1.0, 0]), 35.0, (64, 64))
    far = dataclasses.replace(near, position=np.array([0, 0, 300.0]))
    fn = modes.lod_fraction_camera(sphere.cvs[sphere.triangles, 0].mean(1), sphere.density, near, 4.0)
    ff = modes.lod_fraction_camera(sphere.cvs[sphere.triangles, 0].mean(1), sphere.density, far, 4.0)
    assert np.all(fn == 1.0) and np.all(ff < 0.01)
    n_far = len(interpolate(sphere, InterpolateOptions(lod_hairs_per_pixel=4.0, lod_camera=far)))
    assert 0 < n_far < counts(sphere).sum() * 0.05
    H = counts(sphere).sum()
    n_detail = len(interpolate(sphere, InterpolateOptions(lod_hairs_per_pixel=1.0, lod_detail=H / 4)))
    assert abs(n_detail / H - 0.25) < 0.1
