"""Shader maths: each GLSL function against its numpy twin at many points, and the invariants.

Every harness in glsl/test/ is compiled with hairpass.glsl.compute on the real context (llvmpipe here)
and evaluated at a few thousand sample points. Tolerances are stated per test: float32 on both sides,
so differences are a few ulps, amplified where a power or a texture filter is involved.
"""

import numpy as np
import pytest

from hairpass import glsl, shading
from hairpass.render import uniforms
from hairpass.errors import RenderError
from hairpass.scene import Camera, Light, Shading, Skin

RNG_SEED = 5


def run_harness(gl, name, inputs, n_out, uniforms=None):
    """Evaluate glsl/test/<name>_test.glsl at len(inputs) points; inputs (n, K, 4) → (n, n_out, 4)."""
    cs = glsl.compute(gl, f"test/{name}_test.glsl")
    inp = np.ascontiguousarray(inputs, np.float32)
    n = len(inp)
    b_in = gl.buffer(inp.tobytes())
    b_out = gl.buffer(reserve=n * n_out * 16)
    try:
        b_in.bind_to_storage_buffer(0)
        b_out.bind_to_storage_buffer(1)
        cs["hp_test_n"] = n
        if uniforms:
            uniforms(cs)
        cs.run(group_x=(n + 63) // 64)
        return np.frombuffer(b_out.read(), np.float32).reshape(n, n_out, 4).copy()
    finally:
        b_in.release()
        b_out.release()
        cs.release()


def unit(rng, n):
    v = rng.normal(size=(n, 3))
    return (v / np.linalg.norm(v, axis=1, keepdims=True)).astype(np.float32)


def perp(rng, T):
    """A random unit vector perpendicular to each row of T."""
    v = unit(rng, len(T))
    v = v - np.sum(v * T, 1, keepdims=True) * T
    return (v / np.linalg.norm(v, axis=1, keepdims=True)).astype(np.float32)


def w4(a, w=0.0):
    a = np.asarray(a, np.float32)
    w = np.broadcast_to(np.asarray(w, np.float32), a.shape[:-1])
    return np.concatenate([a, w[..., None]], -1)


def in_plane(T, N, theta):
    """sin θ T + cos θ N: the direction at longitudinal angle θ (positive toward the tip)."""
    theta = np.asarray(theta, np.float32)[..., None]
    return (np.sin(theta) * T + np.cos(theta) * N).astype(np.float32)


# --- Kajiya-Kay -------------------------------------------------------------------------------------

def test_kajiya_kay_matches_numpy(gl):
    rng = np.random.default_rng(RNG_SEED)
    n = 4096
    T, L, E = unit(rng, n), unit(rng, n), unit(rng, n)
    N = perp(rng, T)
    p = rng.uniform(1, 200, n).astype(np.float32)
    s = rng.uniform(-0.5, 0.5, n).astype(np.float32)
    out = run_harness(gl, "kajiya_kay", np.stack([w4(T, p), w4(L), w4(E), w4(N, s)], 1), 2)
    Ts = shading.shift_tangent(T, N, s)
    # tangents: a few ulps; sines: 2e-5 (sqrt(1 − x²) is steep as |x| → 1, so an ulp of T·L grows);
    # the powers: 2e-4 (p up to 200 amplifies the cosine's error)
    np.testing.assert_allclose(out[:, 0, 1], shading.kk_cone_cosine(T, L, E), atol=2e-5)
    np.testing.assert_allclose(out[:, 0, 2], shading.kk_diffuse(T, L), atol=2e-5)
    np.testing.assert_allclose(out[:, 1, :3], Ts, atol=2e-6)
    np.testing.assert_allclose(out[:, 0, 0], shading.kk_specular(T, L, E, p), atol=2e-4)
    np.testing.assert_allclose(out[:, 0, 3], shading.kk_specular(Ts, L, E, p), atol=2e-4)


def test_highlight_peaks_on_the_mirror_cone(gl):
    """Spec = 1 for every E on the cone T·E = −T·L, less off it, falling with the angle from it."""
    rng = np.random.default_rng(RNG_SEED + 1)
    m = 64                                  # hairs (T, L) ...
    k = 41                                  # ... times eye directions at θr = −θi + δ, δ in [−0.4, 0.4]
    T = unit(rng, m)
    theta_i = rng.uniform(-1.1, 1.1, m).astype(np.float32)   # |θr| = |θi| + 0.4 stays below π/2
    L = in_plane(T, perp(rng, T), theta_i)
    N = perp(rng, T)                        # an arbitrary azimuth for E (the cone is azimuth-free)
    delta = np.linspace(-0.4, 0.4, k).astype(np.float32)
    theta_r = -theta_i[:, None] + delta[None, :]
    E = in_plane(T[:, None], N[:, None], theta_r).reshape(-1, 3)
    TT, LL = np.repeat(T, k, 0), np.repeat(L, k, 0)
    p = 50.0
    out = run_harness(gl, "kajiya_kay", np.stack([w4(TT, p), w4(LL), w4(E), w4(np.repeat(N, k, 0))], 1), 2)
    spec = out[:, 0, 0].reshape(m, k)
    centre = k // 2
    np.testing.assert_allclose(spec[:, centre], 1.0, atol=1e-4)          # on the cone: the maximum, 1
    assert np.all(np.argmax(spec, axis=1) == centre)
    left, right = spec[:, :centre + 1], spec[:, centre:]
    assert np.all(np.diff(left, axis=1) >= -1e-6) and np.all(np.diff(right, axis=1) <= 1e-6)
    # the thesis' "+" would put the peak at θr = +θi: there ours is below 1 wherever θi is not ~0
    E_plus = in_plane(T, N, theta_i)
    far = np.abs(theta_i) > 0.2
    wrong = shading.kk_specular(T, L, E_plus, p)
    assert np.all(wrong[far] < 0.5)


def _peak_theta(gl, T, N, theta_i, shift, p=200.0, k=801):
    """θr of the brightest eye direction in the T-N plane, light at θi in the same plane."""
    L = in_plane(T, N, theta_i)
    theta_r = np.linspace(-1.4, 1.4, k).astype(np.float32)
    E = in_plane(T, N, theta_r)
    rows = np.stack([w4(np.broadcast_to(T, E.shape), p), w4(np.broadcast_to(L, E.shape)), w4(E),
                     w4(np.broadcast_to(N, E.shape), shift)], 1)
    spec = run_harness(gl, "kajiya_kay", rows, 2)[:, 0, 3]
    return theta_r[np.argmax(spec)], theta_r[1] - theta_r[0]


@pytest.mark.parametrize("shift", [0.1, 0.25, -0.1, -0.25])
@pytest.mark.parametrize("theta_i", [-0.5, 0.0, 0.6])
def test_each_shift_moves_its_lobe_the_stated_way(gl, shift, theta_i):
    """T' = normalize(T + sN): the peak moves to θr = −θi − 2 atan(s): s > 0 toward the root (−T)."""
    T = np.array([0.0, 1.0, 0.0], np.float32)      # root → tip along +y
    N = np.array([0.0, 0.0, 1.0], np.float32)
    peak, step = _peak_theta(gl, T, N, theta_i, shift)
    expect = -theta_i - 2 * np.arctan(shift)
    assert abs(peak - expect) <= step
    if shift > 0:
        assert peak < -theta_i - 0.1      # toward the root: the lobe swings to −T
    else:
        assert peak > -theta_i + 0.1      # toward the tip


def test_shift_keeps_its_sign_at_every_light_azimuth(gl):
    """Out of the T-N plane the swing is smaller but, while N·L > 0, in the same direction."""
    rng = np.random.default_rng(RNG_SEED + 2)
    T = np.array([0.0, 1.0, 0.0], np.float32)
    N = np.array([0.0, 0.0, 1.0], np.float32)
    B = np.cross(T, N)
    k = 801
    theta_r = np.linspace(-1.4, 1.4, k).astype(np.float32)
    E = in_plane(T, N, theta_r)
    for _ in range(12):
        ti, phi = rng.uniform(-0.6, 0.6), rng.uniform(-1.3, 1.3)          # N·L = cos θi cos φ > 0
        L = (np.sin(ti) * T + np.cos(ti) * (np.cos(phi) * N + np.sin(phi) * B)).astype(np.float32)
        peaks = {}
        for s in (0.0, 0.15, -0.15):
            rows = np.stack([w4(np.broadcast_to(T, E.shape), 200.0), w4(np.broadcast_to(L, E.shape)),
                             w4(E), w4(np.broadcast_to(N, E.shape), s)], 1)
            peaks[s] = theta_r[np.argmax(run_harness(gl, "kajiya_kay", rows, 2)[:, 0, 3])]
        assert peaks[0.15] < peaks[0.0] < peaks[-0.15]


# --- blended normal ---------------------------------------------------------------------------------

def test_blended_normal_matches_numpy(gl):
    rng = np.random.default_rng(RNG_SEED + 3)
    n = 4096
    T, S, L = unit(rng, n), unit(rng, n), unit(rng, n)
    out = run_harness(gl, "blended_normal", np.stack([w4(T), w4(S), w4(L)], 1), 2)
    # the weight's asin is a polynomial (no driver transcendental), steep near |S·T| = 1: weight,
    # normal and diffuse to 5e-5; the cylinder normal to 1e-5
    np.testing.assert_allclose(out[:, 0, 3], shading.stand_weight(T, S), atol=5e-5)
    np.testing.assert_allclose(out[:, 0, :3], shading.blended_normal(T, S, L), atol=5e-5)
    np.testing.assert_allclose(out[:, 1, :3], shading.cylinder_normal(T, L, S), atol=1e-5)
    np.testing.assert_allclose(out[:, 1, 3], shading.blended_diffuse(T, S, L), atol=5e-5)


def test_blended_normal_limits(gl):
    """Flat hair → the skin normal S; standing hair → the cylinder normal, N·L = sin(T, L)."""
    rng = np.random.default_rng(RNG_SEED + 4)
    n = 1024
    S, L = unit(rng, n), unit(rng, n)
    flat = perp(rng, S)                                           # T ⊥ S: lying on the skin
    stand = S * np.where(rng.random(n) < 0.5, 1, -1)[:, None].astype(np.float32)  # T = ±S
    out_flat = run_harness(gl, "blended_normal", np.stack([w4(flat), w4(S), w4(L)], 1), 2)
    np.testing.assert_allclose(out_flat[:, 0, 3], 0.0, atol=1e-5)
    np.testing.assert_allclose(out_flat[:, 0, :3], S, atol=1e-5)
    np.testing.assert_allclose(out_flat[:, 1, 3], np.maximum(np.sum(S * L, 1), 0), atol=1e-5)
    out_up = run_harness(gl, "blended_normal", np.stack([w4(stand), w4(S), w4(L)], 1), 2)
    Nb = out_up[:, 0, :3]
    np.testing.assert_allclose(out_up[:, 0, 3], 1.0, atol=1e-3)
    sin_tl = np.sqrt(1 - np.sum(stand * L, 1) ** 2)
    np.testing.assert_allclose(np.sum(Nb * L, 1), sin_tl, atol=1e-3)      # Kajiya-Kay's diffuse
    np.testing.assert_allclose(out_up[:, 1, 3], sin_tl, atol=1e-3)
    np.testing.assert_allclose(np.sum(Nb * stand, 1), 0.0, atol=1e-3)     # ⊥ T
    np.testing.assert_allclose(np.einsum("ij,ij->i", np.cross(stand, L), Nb), 0.0, atol=1e-3)  # in T-L plane


def test_blended_weight_is_linear_in_the_angle(gl):
    S = np.array([0.0, 0.0, 1.0], np.float32)
    X = np.array([1.0, 0.0, 0.0], np.float32)
    beta = np.linspace(0, np.pi / 2, 91).astype(np.float32)
    T = (np.cos(beta)[:, None] * X + np.sin(beta)[:, None] * S).astype(np.float32)
    L = np.broadcast_to(np.array([0.0, 1.0, 0.0], np.float32), T.shape)
    out = run_harness(gl, "blended_normal", np.stack([w4(T), w4(np.broadcast_to(S, T.shape)), w4(L)], 1), 2)
    np.testing.assert_allclose(out[:, 0, 3], beta / (np.pi / 2), atol=1e-5)


# --- noise and colour -------------------------------------------------------------------------------

def test_hash_and_noise_match_numpy(gl):
    rng = np.random.default_rng(RNG_SEED + 5)
    n = 4096
    p = rng.uniform(-300, 300, (n, 2)).astype(np.float32)
    seed = rng.integers(0, 2**32, n, dtype=np.uint64).astype(np.uint32)
    x = rng.integers(0, 2**32, n, dtype=np.uint64).astype(np.uint32)
    rows = np.concatenate([p, seed.view(np.float32)[:, None], x.view(np.float32)[:, None]], 1)[:, None]
    out = run_harness(gl, "noise", rows, 1)[:, 0]
    h = shading.hash_u32(x)
    assert np.array_equal(out[:, 2].astype(np.uint32), h & 0xFFFF)           # bit-exact hash
    assert np.array_equal(out[:, 3].astype(np.uint32), h >> 16)
    np.testing.assert_array_equal(out[:, 1], shading.hash01(h))
    noise = np.array([shading.value_noise(p[i], seed[i]) for i in range(n)])
    np.testing.assert_allclose(out[:, 0], noise, atol=1e-5)                  # blend: a few ulps


def test_noise_range_mean_continuity():
    rng = np.random.default_rng(RNG_SEED + 6)
    p = rng.uniform(0, 1000, (20000, 2)).astype(np.float32)
    v = shading.value_noise(p, 3)
    assert v.min() >= 0 and v.max() <= 1
    assert abs(v.mean() - 0.5) < 0.01
    # at lattice points it is the cell's value; a tiny step changes it a little (C0, bounded slope)
    c = np.floor(p[:50])
    np.testing.assert_allclose(shading.value_noise(c, 3), shading.cell_value(c[:, 0], c[:, 1], 3), atol=1e-7)
    d = np.abs(shading.value_noise(p + np.float32(1e-3), 3) - v)
    assert d.max() < 4e-3
    assert np.mean(np.abs(shading.value_noise(p, 4) - v)) > 0.1            # another seed: another field


def test_two_noise_frequencies_low_shared_high_per_hair():
    """§6.4: the high frequency changes from hair to hair, the low one is the same over vast areas."""
    rng = np.random.default_rng(RNG_SEED + 7)
    uv = rng.uniform(0, 1, (5000, 2)).astype(np.float32)
    nb = uv + np.float32(0.003)                 # a neighbouring hair's root
    sh = Shading()
    lo = lambda q: shading.value_noise(q * np.float32(sh.noise_low_frequency), 0)
    hi = lambda q: shading.value_noise(q * np.float32(sh.noise_high_frequency), 1)
    assert np.corrcoef(lo(uv), lo(nb))[0, 1] > 0.99
    assert np.corrcoef(hi(uv), hi(nb))[0, 1] < 0.5


def test_hair_colour_matches_numpy_and_limits(gl):
    rng = np.random.default_rng(RNG_SEED + 8)
    n = 4096
    root, tip = rng.uniform(0, 1, (n, 3)).astype(np.float32), rng.uniform(0, 1, (n, 3)).astype(np.float32)
    v, r = rng.uniform(0, 1, n).astype(np.float32), rng.uniform(0, 1, n).astype(np.float32)
    uv = rng.uniform(0, 1, (n, 2)).astype(np.float32)
    freq, weight, seed, var = (3.0, 400.0), (0.3, 0.25), 7, 0.1
    rows = np.stack([w4(root, v), w4(tip, r),
                     np.concatenate([uv, np.broadcast_to(np.float32(freq), (n, 2))], 1),
                     np.concatenate([np.broadcast_to(np.float32(weight), (n, 2)),
                                     np.full((n, 1), np.uint32(seed)).view(np.float32),
                                     np.full((n, 1), var, np.float32)], 1)], 1)
    out = run_harness(gl, "hair_colour", rows, 2)
    ref = shading.hair_colour_at(root, tip, v, uv, r, freq, weight, seed, var)
    np.testing.assert_allclose(out[:, 0, :3], ref, atol=2e-5)
    lo, hi = shading.colour_noise(uv, freq, seed)
    np.testing.assert_allclose(out[:, 0, 3], lo, atol=2e-6)
    np.testing.assert_allclose(out[:, 1, 0], hi, atol=2e-6)
    # no noise, no variation: exactly the root→tip blend
    plain = shading.hair_colour_at(root, tip, v, uv, r, freq, (0, 0), seed, 0)
    np.testing.assert_allclose(plain, root + (tip - root) * v[:, None], atol=1e-6)
    np.testing.assert_allclose(shading.hair_colour_at(root, tip, np.zeros(n), uv, r, freq, (0, 0), 0, 0), root)
    # the noise colours mix into the hair's at the weights (thesis §6.4): at weight 1 the high frequency's
    # noise colour alone, the palette at its noise value; any weights keep the colour inside the palette
    full = shading.hair_colour_at(root, tip, v, uv, r, freq, (0.0, 1.0), seed, 0)
    np.testing.assert_allclose(full, root + (tip - root) * hi[:, None], atol=1e-6)
    lo_ = np.minimum(root, tip) - 1e-6
    hi_ = np.maximum(root, tip) + 1e-6
    assert ((ref / (1 + var * (2 * r - 1))[:, None] >= lo_) & (ref / (1 + var * (2 * r - 1))[:, None] <= hi_)).all()
    # the noise values are uniform-ish on [0, 1] over many cells: their mean is 1/2
    big = rng.uniform(0, 200, (50000, 2)).astype(np.float32)
    assert all(abs(x.mean() - 0.5) < 0.01 for x in shading.colour_noise(big, freq, 0))


# --- lights -----------------------------------------------------------------------------------------

def _light(name, type_="distant", direction=(-0.4, -1.0, -0.3), position=(0, 5, 0), cone=30.0,
           penumbra=5.0, intensity=1.0, colour=(1, 1, 1)):
    d = np.array(direction, float)
    return Light(name, type_, d / np.linalg.norm(d), np.array(position, float), cone, penumbra,
                 intensity, np.array(colour, float))


def test_lights_match_numpy_and_spot_cone(gl):
    lights = [_light("key", colour=(1.0, 0.9, 0.8), intensity=2.0),
              _light("spot", "spot", direction=(0, -1, 0), position=(0, 2, 0), cone=40, penumbra=10,
                     colour=(0.5, 0.6, 1.0), intensity=3.0),
              _light("hard", "spot", direction=(0, -1, 0), position=(0, 2, 0), cone=40, penumbra=0)]
    rng = np.random.default_rng(RNG_SEED + 9)
    n = 3000
    P = np.concatenate([rng.uniform(-1.5, 1.5, (n, 1)), np.zeros((n, 1)), rng.uniform(-1.5, 1.5, (n, 1))], 1)
    P = P.astype(np.float32)
    idx = np.arange(n) % 3
    out = run_harness(gl, "lights", w4(P, idx)[:, None], 2,
                      lambda cs: uniforms.set_shading(cs, None, lights))
    for i, l in enumerate(lights):
        m = idx == i
        L = shading.light_dir(l, P[m])
        np.testing.assert_allclose(out[m, 0, :3], L, atol=1e-6)
        np.testing.assert_allclose(out[m, 0, 3], shading.light_cone_factor(l, L), atol=1e-4)
        np.testing.assert_allclose(out[m, 1, :3], shading.light_radiance(l, P[m], L), atol=1e-4)
    # distant: L is minus the travel direction, radiance colour × intensity
    np.testing.assert_allclose(out[idx == 0, 0, :3], np.broadcast_to(-lights[0].direction, (np.sum(idx == 0), 3)),
                               atol=1e-6)
    np.testing.assert_allclose(out[idx == 0, 1, :3], np.broadcast_to([2.0, 1.8, 1.6], (np.sum(idx == 0), 3)),
                               atol=1e-6)
    # spot: full inside c/2 − penumbra (10°), none outside c/2 (20°), monotone between
    ang = np.degrees(np.arctan2(np.hypot(P[:, 0], P[:, 2]), 2.0))
    f = out[:, 0, 3]
    s = idx == 1
    assert np.all(f[s & (ang < 9.9)] == 1) and np.all(f[s & (ang > 20.1)] == 0)
    mid = s & (ang > 10) & (ang < 20)
    order = np.argsort(ang[mid])
    assert mid.sum() > 20 and np.all(np.diff(f[mid][order]) <= 1e-6)
    h = idx == 2
    assert np.all(f[h & (ang < 19.9)] == 1) and np.all(f[h & (ang > 20.1)] == 0)


def test_too_many_lights_is_a_clear_error(gl):
    cs = glsl.compute(gl, "test/lights_test.glsl")
    try:
        with pytest.raises(RenderError, match="HP_MAX_LIGHTS"):
            uniforms.set_shading(cs, None, [_light(f"l{i}") for i in range(17)])
    finally:
        cs.release()


# --- the whole hair shading, with maps --------------------------------------------------------------

def _samples(rng, n):
    T = unit(rng, n)
    S = unit(rng, n)
    P = rng.uniform(-0.5, 0.5, (n, 3)).astype(np.float32)
    return dict(P=P, T=T, S=S, v=rng.uniform(0, 1, n).astype(np.float32),
                uv=rng.uniform(0, 1, (n, 2)).astype(np.float32),
                rand=(rng.integers(0, 1 << 24, n) / (1 << 24)).astype(np.float32),
                root_colour=rng.uniform(0, 0.5, (n, 3)).astype(np.float32),
                tip_colour=rng.uniform(0.3, 1, (n, 3)).astype(np.float32))


def _shade_gpu(gl, d, light_idx, shading_, lights, camera, maps):
    n = len(d["P"])
    rows = np.stack([w4(d["P"], d["v"]), w4(d["T"], d["rand"]), w4(d["S"], light_idx),
                     w4(np.concatenate([d["uv"], np.zeros((n, 1), np.float32)], 1)),
                     w4(d["root_colour"]), w4(d["tip_colour"])], 1)
    return run_harness(gl, "hair_shading", rows, 4,
                       lambda cs: uniforms.set_shading(cs, shading_, lights, camera, maps))


def _write_png(path, img):
    import skimage.io
    skimage.io.imsave(str(path), img, check_contrast=False)


def test_hair_shading_matches_numpy_with_maps_and_two_lights(gl, tmp_path):
    rng = np.random.default_rng(RNG_SEED + 10)
    _write_png(tmp_path / "colour.png", rng.integers(0, 256, (8, 16, 3), dtype=np.uint8))
    _write_png(tmp_path / "ks.png", rng.integers(0, 256, (8, 8), dtype=np.uint8))
    _write_png(tmp_path / "shift.png", rng.integers(0, 256, (4, 4), dtype=np.uint8))
    sh = Shading.from_table({"colour_map": "colour.png", "ks_map": "ks.png", "shift_map": "shift.png",
                                     "secondary_tint": [1.0, 0.8, 0.6], "ks": 0.5, "noise_seed": 11,
                                     "primary_exponent": 40.0, "secondary_exponent": 8.0}, base=tmp_path)
    images = uniforms.load_maps(sh)
    lights = [_light("key", colour=(1.0, 0.9, 0.8), intensity=1.5),
              _light("rim", "spot", direction=(0.2, -1, 0.1), position=(0, 1.5, 0), cone=80, penumbra=20)]
    camera = Camera(np.array([0.3, 0.5, 4.0]), np.zeros(3), np.array([0, 1.0, 0]), 35.0, (64, 64))
    n = 2048
    d = _samples(rng, n)
    idx = np.arange(n) % 2
    with uniforms.ShadingMaps(gl, images) as maps:
        out = _shade_gpu(gl, d, idx, sh, lights, camera, maps)
    E = d["P"] * 0 + camera.position.astype(np.float32) - d["P"]
    E = (E / np.linalg.norm(E, axis=1, keepdims=True)).astype(np.float32)
    np.testing.assert_allclose(out[:, 3, :3], E, atol=1e-6)
    s = shading.HairSample(E=E, **d)
    colour = shading.hair_colour(s, sh, images)
    # the maps go through the GL texture filter (8-bit weights on some GPUs): 2e-3 on colour;
    # the specular's shift map moves a power-40 lobe: 5e-3 absolute
    np.testing.assert_allclose(out[:, 0, :3], colour, atol=2e-3)
    for i, l in enumerate(lights):
        m = idx == i
        sub = shading.HairSample(**{k: getattr(s, k)[m] for k in s.__dataclass_fields__})
        diffuse, spec = shading.shade_hair(sub, l, sh, images)
        np.testing.assert_allclose(out[m, 1, :3], diffuse, atol=1e-4)
        np.testing.assert_allclose(out[m, 2, :3], spec, atol=5e-3)
    assert out[:, 2, :3].max() > 0.1          # the samples did hit highlights


def test_per_hair_shares_the_uv_work_of_root_and_tip_and_changes_no_bit(tmp_path):
    """The host's per-hair colours compute the noise and the colour map once for a hair's root and tip
    (the same uv): each is, bit for bit, ``hair_colour`` of that end computed alone."""
    rng = np.random.default_rng(RNG_SEED + 11)
    _write_png(tmp_path / "colour.png", rng.integers(0, 256, (8, 16, 3), dtype=np.uint8))
    sh = Shading.from_table({"colour_map": "colour.png", "noise_seed": 5, "noise_low_weight": 0.4,
                             "noise_high_weight": 0.3, "random_colour": 0.2}, base=tmp_path)
    images = uniforms.load_maps(sh)
    n = 5000
    colour = rng.uniform(0, 1, (n, 2, 3)).astype(np.float32)
    uv, rand = rng.uniform(0, 1, (n, 2)).astype(np.float32), rng.uniform(0, 1, n).astype(np.float32)
    ph = shading.per_hair(colour, uv, rand, sh, images)
    z = np.zeros((n, 3), np.float32)
    for v, got in ((0.0, ph.root_colour), (1.0, ph.tip_colour)):
        alone = shading.hair_colour(shading.HairSample(z, z, z, z, np.full(n, v, np.float32), uv, rand,
                                                       colour[:, 0], colour[:, 1]), sh, images)
        assert np.array_equal(got, alone)


def test_primary_toward_root_secondary_toward_tip_in_the_full_shader(gl):
    """Through hp_shade_hair with the default shifts: primary peak < mirror angle < secondary peak."""
    T = np.array([0.0, 1.0, 0.0], np.float32)
    k = 561
    theta_r = np.linspace(-1.4, 1.4, k).astype(np.float32)
    dist = 10.0
    theta_i = 0.3
    L = np.array([0.0, np.sin(theta_i), np.cos(theta_i)])
    light = _light("key", direction=-L)
    base = dict(v=np.full(k, 0.5, np.float32), uv=np.full((k, 2), 0.5, np.float32),
                rand=np.full(k, 0.5, np.float32), S=np.tile([0.0, 0.0, 1.0], (k, 1)).astype(np.float32),
                T=np.tile(T, (k, 1)), root_colour=np.full((k, 3), 0.5, np.float32),
                tip_colour=np.full((k, 3), 0.5, np.float32))
    peaks = {}
    for lobe, table in {"primary": {"secondary_ks": 0.0, "random_shift": 0.0},
                        "secondary": {"ks": 0.0, "random_shift": 0.0}}.items():
        sh = Shading.from_table(table)
        # the eye at the origin, the points on a circle round it: E = normalize(eye − P) sweeps θr
        Pj = (-dist * np.stack([np.zeros(k), np.sin(theta_r), np.cos(theta_r)], 1)).astype(np.float32)
        camera = Camera(np.zeros(3), np.array([0, 0, -1.0]), np.array([0, 1.0, 0]), 35.0, (8, 8))
        d = dict(base, P=Pj)
        out = _shade_gpu(gl, d, np.zeros(k), sh, [light], camera, None)
        peaks[lobe] = theta_r[np.argmax(out[:, 2, 0])]
    mirror = -theta_i
    step = theta_r[1] - theta_r[0]
    d1 = Shading().primary_shift
    d2 = Shading().secondary_shift
    assert peaks["primary"] < mirror < peaks["secondary"]
    assert abs(peaks["primary"] - (mirror - 2 * np.arctan(d1))) <= 2 * step
    assert abs(peaks["secondary"] - (mirror - 2 * np.arctan(d2))) <= 2 * step


def test_light_colour_and_intensity_scale_both_passes(gl):
    rng = np.random.default_rng(RNG_SEED + 11)
    d = _samples(rng, 512)
    camera = Camera(np.array([0.0, 0.0, 3.0]), np.zeros(3), np.array([0, 1.0, 0]), 35.0, (8, 8))
    a = _shade_gpu(gl, d, np.zeros(512), None, [_light("k", intensity=1.0)], camera, None)
    b = _shade_gpu(gl, d, np.zeros(512), None, [_light("k", intensity=2.0, colour=(1.0, 0.5, 0.25))], camera, None)
    scale = np.array([2.0, 1.0, 0.5], np.float32)
    np.testing.assert_allclose(b[:, 1, :3], a[:, 1, :3] * scale, rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(b[:, 2, :3], a[:, 2, :3] * scale, rtol=1e-5, atol=1e-7)
    np.testing.assert_array_equal(b[:, 0], a[:, 0])                  # the colour pass has no light in it


def test_skin_shading_colour_and_texture(gl, tmp_path):
    rng = np.random.default_rng(RNG_SEED + 12)
    _write_png(tmp_path / "skin.png", rng.integers(0, 256, (16, 16, 3), dtype=np.uint8))
    lights = [_light("key", intensity=1.5), _light("s", "spot", direction=(0, -1, 0), position=(0, 2, 0), cone=60)]
    n = 1024
    P = rng.uniform(-0.5, 0.5, (n, 3)).astype(np.float32)
    N = unit(rng, n)
    uv = rng.uniform(0, 1, (n, 2)).astype(np.float32)
    idx = np.arange(n) % 2
    rows = np.stack([w4(P, idx), w4(N), w4(np.concatenate([uv, np.zeros((n, 1), np.float32)], 1))], 1)
    skin = Skin(obj="in-memory", colour=(0.6, 0.4, 0.3))
    out = run_harness(gl, "skin_shading", rows, 2, lambda cs: uniforms.set_shading(cs, None, lights, skin=skin))
    np.testing.assert_allclose(out[:, 1, :3], np.broadcast_to([0.6, 0.4, 0.3], (n, 3)), atol=1e-6)
    for i, l in enumerate(lights):
        m = idx == i
        np.testing.assert_allclose(out[m, 0, :3], shading.shade_skin(P[m], N[m], uv[m], l, skin), atol=1e-4)
    skin_t = Skin(obj="in-memory", colour=(0.6, 0.4, 0.3), texture=str(tmp_path / "skin.png"))
    images = uniforms.load_maps(None, skin_t)
    with uniforms.ShadingMaps(gl, images) as maps:
        out = run_harness(gl, "skin_shading", rows, 2,
                          lambda cs: uniforms.set_shading(cs, None, lights, maps=maps, skin=skin_t))
    np.testing.assert_allclose(out[:, 1, :3], shading.skin_albedo(uv, skin_t, images), atol=2e-3)
    for i, l in enumerate(lights):
        m = idx == i
        np.testing.assert_allclose(out[m, 0, :3], shading.shade_skin(P[m], N[m], uv[m], l, skin_t, images),
                                   atol=3e-3)


def test_on_a_curved_sheet_the_primary_band_sits_tipward_the_secondary_rootward():
    """The consequence for a picture (Scheuermann's slides describe it so): a lobe swung toward the root
    lights hair whose tangent is turned further toward the eye, which on hair combed over a curve is
    further toward the tips. Hair over a cylinder, roots at the top, eye and light in front."""
    a = np.linspace(-1.2, 1.2, 2401).astype(np.float32)            # angle on the cylinder, root side > 0
    n = len(a)
    T = np.stack([np.zeros(n), -np.cos(a), np.sin(a)], 1).astype(np.float32)   # root (top) → tip
    E = np.tile(np.array([0, 0, 1], np.float32), (n, 1))
    L = np.tile(np.array([0, 0.35, 1], np.float32) / np.float32(np.hypot(0.35, 1)), (n, 1))
    N = (E - np.sum(E * T, 1, keepdims=True) * T)
    N = N / np.linalg.norm(N, axis=1, keepdims=True)
    band = {s: a[np.argmax(shading.kk_specular(shading.shift_tangent(T, N, np.float32(s)), L, E, 200.0))]
            for s in (0.0, 0.1, -0.15)}
    assert band[0.1] < band[0.0] < band[-0.15]       # primary nearer the tips, secondary nearer the roots


def test_value_noise_is_the_blend_of_its_four_cells_bit_for_bit():
    """The noise shares each row's inner hash between its two corners: the same bits as blending
    ``cell_value`` of the four cells round each point (seeds past 2^31 and negative cells included)."""
    rng = np.random.default_rng(RNG_SEED + 12)
    p = rng.uniform(-300.0, 300.0, (20000, 2)).astype(np.float32)
    for seed in (0, 7, 2 ** 31 + 5, 2 ** 32 - 1):
        i = np.floor(p)
        f = (p - i).astype(np.float32)
        c = i.astype(np.int32)
        u = (f * f * f * (f * (f * np.float32(6) - np.float32(15)) + np.float32(10))).astype(np.float32)
        x, y = c[:, 0], c[:, 1]
        a, b = shading.cell_value(x, y, seed), shading.cell_value(x + 1, y, seed)
        d, e = shading.cell_value(x, y + 1, seed), shading.cell_value(x + 1, y + 1, seed)
        lo, hi = a + (b - a) * u[:, 0], d + (e - d) * u[:, 0]
        assert np.array_equal(shading.value_noise(p, seed), (lo + (hi - lo) * u[:, 1]).astype(np.float32))
