"""The lookup every mode shares: the GPU's (glsl/shadow_lookup.glsl, the renderer's own include) equals
the CPU's; several lights in one atlas; spot lights; saving and loading; the cache; a pool too small
is grown or split into bands, never truncated; the scene keys."""

import numpy as np
import pytest

from hairpass import scene as sc
from hairpass import shadow
from hairpass.errors import InputError
from hairpass.model import Hairs, Mesh
from hairpass.shadow import deep, probe


def ground(y=0.0, r=1.0):
    P = np.array([[-r, y, -r], [r, y, -r], [r, y, r], [-r, y, r]], np.float32)
    return Mesh(P=P, N=np.tile(np.float32([0, 1, 0]), (4, 1)), triangles=np.array([[0, 1, 2], [0, 2, 3]], np.int32),
                uv=np.zeros((2, 3, 2), np.float32))


def tuft(n=300, seed=5):
    rng = np.random.default_rng(seed)
    root = np.c_[rng.uniform(-0.3, 0.3, n), np.full(n, 0.05), rng.uniform(-0.3, 0.3, n)]
    bend = np.c_[rng.normal(0, 0.05, n), np.zeros(n), rng.normal(0, 0.05, n)]
    P = np.stack([root, root + [0, 0.08, 0], root + [0, 0.16, 0] + bend, root + [0, 0.2, 0] + 2 * bend], 1)
    return Hairs.from_arrays(P, width=[0.006, 0.002], opacity=[0.7, 0.5])


LIGHTS = [
    {"name": "key", "type": "distant", "direction": [-0.4, -1.0, -0.3], "shadow": "deep", "shadow_resolution": 96},
    {"name": "fill", "type": "spot", "position": [1.5, 2.0, 0.5], "direction": [-1.5, -2.0, -0.5],
     "cone_angle": 40.0, "penumbra": 5.0, "shadow": "deep", "shadow_resolution": 64},
    {"name": "rim", "type": "distant", "direction": [0.5, -1.0, 0.2], "shadow": "depth", "shadow_resolution": 80},
    {"name": "top", "type": "distant", "direction": [0.0, -1.0, 0.0], "shadow": "opacity", "shadow_resolution": 72},
    {"name": "bounce", "type": "distant", "direction": [0.0, 1.0, 0.0], "shadow": "none"},
]


@pytest.fixture(scope="module")
def built(gl_session):
    s = sc.from_dict({"light": LIGHTS})
    hairs, skin = tuft(), ground()
    return s, hairs, skin, shadow.build(gl_session, s, hairs, skin)


def probe_points(n=3000, seed=9):
    rng = np.random.default_rng(seed)
    return np.c_[rng.uniform(-0.5, 0.5, n), rng.uniform(-0.01, 0.3, n), rng.uniform(-0.5, 0.5, n)]


@pytest.mark.parametrize("light", [0, 1, 2, 3, 4])
@pytest.mark.parametrize("is_hair", [True, False])
def test_gpu_lookup_equals_cpu_lookup(gl, built, light, is_hair):
    *_, maps = built
    P = probe_points()
    cpu = maps.visibility(light, P, is_hair)
    gpu = probe.visibility(gl, maps, light, P, is_hair)
    assert np.abs(cpu - gpu).max() < 2e-4
    assert 0.0 <= cpu.min() and cpu.max() <= 1.0
    if LIGHTS[light]["shadow"] == "none":
        assert np.all(cpu == 1.0)
    else:
        assert cpu.min() < 0.8, "the tuft shadows something from every shadowed light"


@pytest.mark.parametrize("light", [0, 1, 3])
def test_gpu_footprint_lookup_equals_cpu_lookup(gl, built, light):
    """Receivers of 0 to 6 texels across: the same widened tent on both sides."""
    *_, maps = built
    P = probe_points()
    texel = maps.light(light).frame.texel(maps.light(light).frame.project(P)[2])
    size = np.random.default_rng(5).uniform(0.0, 6.0, len(P)) * texel
    cpu = maps.visibility(light, P, False, size)
    gpu = probe.visibility(gl, maps, light, P, False, size)
    assert np.abs(cpu - gpu).max() < 2e-4
    assert np.abs(cpu - maps.visibility(light, P, False)).max() > 0.02   # the footprint matters


def test_a_footprint_averages_what_it_covers(built):
    """Over a receiver 4 texels across, the lookup is near the mean of point lookups over its square, and
    it hardly moves when the receiver slides by a fraction of a texel (the grid does not show)."""
    s, hairs, skin, maps = built
    m = maps.light("key")
    pts = np.array([[x, 0.0, z] for x in np.linspace(-0.12, 0.12, 5) for z in np.linspace(-0.12, 0.12, 5)])
    t = float(np.median(m.frame.texel(m.frame.project(pts)[2])))
    size = 4 * t
    k = (np.arange(16) + 0.5) / 16 - 0.5
    u = m.frame.M[0, :3] / np.linalg.norm(m.frame.M[0, :3])
    v = m.frame.M[1, :3] / np.linalg.norm(m.frame.M[1, :3])
    box = np.array([[maps.visibility("key", p + size * (a * u + b * v)[None], False)[0] for a in k for b in k]
                    for p in pts]).mean(axis=1)
    wide = maps.visibility("key", pts, False, size)
    assert np.abs(wide - box).mean() < 0.03
    slid = [maps.visibility("key", pts + d * t * u, False, size) for d in (0.0, 0.25, 0.5)]
    point = [maps.visibility("key", pts + d * t * u, False) for d in (0.0, 0.25, 0.5)]
    assert np.std(slid, axis=0).mean() < 0.5 * np.std(point, axis=0).mean()


def test_spot_outside_its_map_is_lit(gl, built):
    *_, maps = built
    m = maps.light("fill")
    assert m.frame.kind == "spot" and m.frame.texel1 > 0
    behind = np.array([[3.0, 4.0, 1.0], [1.5, 2.5, 0.5]])   # behind the spot, and beside it
    assert np.all(maps.visibility("fill", behind) == 1.0)
    assert np.all(probe.visibility(gl, maps, "fill", behind) == 1.0)


def test_ground_under_the_tuft_is_shadowed_tips_lit(built):
    s, hairs, skin, maps = built
    ground_pts = np.array([[x, 0.0, z] for x in (-0.1, 0.0, 0.1) for z in (-0.1, 0.0, 0.1)])
    tips = hairs.P[:, 3].astype(np.float64) + [0, 0.005, 0]
    for light in ("key", "fill", "top"):
        assert maps.visibility(light, ground_pts, is_hair=False).mean() < 0.9
    assert np.median(maps.visibility("top", tips, True)) > 0.9
    # under the ground plane (further than the skin's bias, 3 texels of these small maps), all is dark
    for light in range(4):
        assert np.all(maps.visibility(light, ground_pts - [0, 0.3, 0], is_hair=False) == 0.0)


def test_save_load_roundtrip(gl, built, tmp_path):
    *_, maps = built
    path = tmp_path / "shadows.exr"
    maps.save(path, key="abc")
    back = shadow.load(path, gl, key="abc")
    assert [m.name for m in back.lights] == [m.name for m in maps.lights]
    for a, b in zip(maps.lights, back.lights):
        assert a.mode == b.mode
        if a.index is None:
            continue
        assert np.array_equal(a.index, b.index) and np.array_equal(a.pool, b.pool)
        np.testing.assert_allclose(a.frame.M, b.frame.M)
    P = probe_points(500)
    for i in range(len(LIGHTS)):
        assert np.array_equal(maps.visibility(i, P), back.visibility(i, P))
        assert np.abs(probe.visibility(gl, back, i, P) - maps.visibility(i, P)).max() < 2e-4
    with pytest.raises(InputError, match="key differs"):
        shadow.load(path, gl, key="other")


def test_deep_samples_layout_loads_the_same_maps(gl, built, tmp_path):
    *_, maps = built
    maps.save(tmp_path / "flat.exr", key="k")
    maps.save(tmp_path / "deep.exr", key="k", samples=True)
    flat, deep_ = shadow.load(tmp_path / "flat.exr", gl, "k"), shadow.load(tmp_path / "deep.exr", gl, "k")
    for a, b, c in zip(maps.lights, flat.lights, deep_.lights):
        assert a.mode == b.mode == c.mode
        if a.mode == "deep":
            assert np.array_equal(a.index, b.index) and np.array_equal(a.index, c.index)
            assert np.array_equal(a.pool, b.pool) and np.array_equal(a.pool, c.pool)


def test_a_damaged_flat_map_is_an_input_error(gl, built, tmp_path):
    import OpenEXR

    *_, maps = built
    maps.save(tmp_path / "s.exr")
    f = OpenEXR.File(str(tmp_path / "s.exr"))
    parts = [p for p in f.parts if not p.name().endswith(".nodes")]   # the node pools lost
    OpenEXR.File(parts).write(str(tmp_path / "cut.exr"))
    with pytest.raises(InputError, match="node part"):
        shadow.load(tmp_path / "cut.exr", gl)
    (tmp_path / "junk.exr").write_bytes(b"not an exr")
    with pytest.raises(InputError, match="cannot read"):
        shadow.load(tmp_path / "junk.exr", gl)


def test_deep_exr_is_readable_as_deep_data(built, tmp_path):
    import OpenEXR

    *_, maps = built
    maps.save(tmp_path / "s.exr", samples=True)
    part = OpenEXR.File(str(tmp_path / "s.exr")).parts[0]
    assert part.header["type"] == OpenEXR.deepscanline
    m = maps.lights[0]
    y, x = np.argwhere(m.index[..., 1] > 2)[0]
    Z = part.channels["Z"].pixels[y, x]
    V = part.channels["V"].pixels[y, x]
    zn, vn = deep.decode(m.nodes(x, y), m.frame)
    np.testing.assert_allclose(Z, zn, rtol=1e-6)
    np.testing.assert_allclose(V, vn, atol=1e-7)
    assert np.all(np.diff(V) <= 0) and np.all(np.diff(Z) >= 0)


def test_cache_reuses_maps_for_the_same_key(gl, built, tmp_path, monkeypatch):
    s, hairs, skin, _ = built
    path = tmp_path / "shadow.####.exr"
    first = shadow.build(gl, s, hairs, skin, frame=3, cache=path)
    assert (tmp_path / "shadow.0003.exr").is_file()
    calls = []
    monkeypatch.setattr(shadow, "build_light", lambda *a, **k: calls.append(1))
    again = shadow.build(gl, s, hairs, skin, frame=3, cache=path)
    assert not calls and np.array_equal(again.lights[0].pool, first.lights[0].pool)
    moved = Hairs.from_arrays(hairs.P + np.float32(0.01), hairs.width, opacity=hairs.opacity)
    monkeypatch.undo()
    other = shadow.build(gl, s, moved, skin, frame=3, cache=path)   # different hair: built anew
    assert not np.array_equal(other.lights[0].pool, first.lights[0].pool)


@pytest.mark.parametrize("with_skin", [True, False])
def test_pool_grows_and_bands_never_truncate(gl, built, monkeypatch, with_skin):
    """Grown, split into bands (culled behind the skin or not): the same map, node for node."""
    s, hairs, skin, maps = built
    skin = skin if with_skin else None
    light = s.lights[0]
    deep.forget_counts()
    ref = shadow.build_light(gl, light, hairs, skin)
    # a pool far too small for even one row: grown to the count, then split into bands of rows
    monkeypatch.setattr(deep, "MAX_FRAGMENT_BYTES", 4 * (ref.stats["fragments"] // 5))
    deep.forget_counts()
    banded = shadow.build_light(gl, light, hairs, skin)
    assert banded.stats["passes"] > 5
    assert banded.stats["fragments"] == ref.stats["fragments"]
    assert np.array_equal(banded.index, ref.index) and np.array_equal(banded.pool, ref.pool)


def test_bind_sets_the_lookup_on_any_program(gl, built):
    *_, maps = built
    from hairpass.shadow import raster

    prog = raster.compute_program(gl, "shadow_probe.comp.glsl")
    assert maps.bind(prog, 3) == 5
    assert prog["hp_shadow_index"].value == 3 and prog["hp_shadow_pool"].value == 4
    assert prog["hp_shadow_count"].value == len(LIGHTS)


def test_stub_interface_without_lights(gl):
    s = sc.from_dict({})
    maps = shadow.build(gl, s, tuft(10), None)
    assert maps.n_lights == 0
    from hairpass.shadow import raster

    prog = raster.compute_program(gl, "shadow_probe.comp.glsl")
    assert maps.bind(prog, 0) == 2
    maps.release()


@pytest.mark.parametrize("key,value,match", [("shadow_error", 0.7, "shadow_error"),
                                             ("shadow_bias", -1.0, "shadow_bias"),
                                             ("shadow_resolution", 4, "shadow_resolution")])
def test_bad_keys_name_the_light_and_value(key, value, match):
    """The shadow keys are checked with the light's, when the scene is read (before any map is built)."""
    with pytest.raises(InputError, match=rf"\[\[light\]\] key: {match} = {value}: out of range"):
        sc.from_dict({"light": [{"name": "key", key: value}]})
