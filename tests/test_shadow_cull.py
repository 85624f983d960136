"""The deep build's culling behind the skin: hair fragments hidden by the skin are removed by the depth
test before they are stored, and the map is the same, node for node, as without it (distant and spot
lights); a scratch pool guessed too small is grown without rerunning the whole resolve, same nodes."""

import numpy as np
import pytest

from hairpass import scene as sc
from hairpass import shadow
from hairpass.model import Hairs
from hairpass.shadow import deep

from test_shadow_skin import sphere


def fur(n=3000, r=0.5, length=0.06, seed=4):
    """Bent fur all round a sphere: about half of it behind the sphere from any light."""
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(n, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    comb = np.cross(v, [0.0, 1.0, 0.0]) + 1e-3
    comb /= np.linalg.norm(comb, axis=1, keepdims=True)
    root = v * r * 0.995
    P = np.stack([root, root + v * length / 3, root + (v * 0.55 + comb * 0.25) * length,
                  root + (v * 0.6 + comb * 0.7) * length], 1)
    return Hairs.from_arrays(P, width=[0.003, 0.001], opacity=[0.8, 0.5], surface_normal=v)


LIGHTS = {
    "distant": {"name": "key", "type": "distant", "direction": [-0.4, -1.0, -0.3]},
    "spot": {"name": "fill", "type": "spot", "position": [0.9, 1.4, 0.6], "direction": [-0.9, -1.4, -0.6],
             "cone_angle": 50.0, "penumbra": 5.0},
}


@pytest.fixture(scope="module")
def geometry():
    return fur(), sphere()


def without_and_with(gl, geometry, light, eps, rasteriser="compute", **off):
    """The 160² deep map of ``light`` built with ``off`` (a cull turned off) and as by default."""
    hairs, skin = geometry
    s = sc.from_dict({"light": [{**LIGHTS[light], "shadow": "deep", "shadow_resolution": 160,
                                 "shadow_error": eps}]})
    return (shadow.build_light(gl, s.lights[0], hairs, skin, rasteriser=rasteriser, **off),
            shadow.build_light(gl, s.lights[0], hairs, skin, rasteriser=rasteriser))


@pytest.mark.parametrize("rasteriser", ["compute", "gl"])
@pytest.mark.parametrize("light", ["distant", "spot"])
@pytest.mark.parametrize("eps", [0.0, 0.01])
def test_culled_build_has_the_same_nodes(gl, geometry, light, eps, rasteriser):
    full, culled = without_and_with(gl, geometry, light, eps, rasteriser, cull=False)
    assert np.array_equal(culled.index, full.index)
    assert np.array_equal(culled.pool, full.pool)
    # the far side's fur is gone before the lists: far fewer fragments, yet every node kept
    assert culled.stats["fragments"] < 0.75 * full.stats["fragments"]


def test_without_skin_nothing_is_culled(gl, geometry):
    hairs, _ = geometry
    s = sc.from_dict({"light": [{**LIGHTS["distant"], "shadow": "deep", "shadow_resolution": 96}]})
    full = shadow.build_light(gl, s.lights[0], hairs, None, cull=False)
    culled = shadow.build_light(gl, s.lights[0], hairs, None, cull=True)
    assert culled.stats["fragments"] == full.stats["fragments"]
    assert np.array_equal(culled.index, full.index) and np.array_equal(culled.pool, full.pool)


@pytest.mark.parametrize("guess", [0, 5000])
@pytest.mark.parametrize("room", ["grown", "resolved again"])
def test_a_short_pool_is_grown_with_the_same_nodes(gl, geometry, monkeypatch, caplog, guess, room):
    """The scratch pool's first size too small: the texels that did not fit are resolved again into a
    grown pool (what fitted is kept), or, where the grown pool would pass the buffer limit, the band
    is resolved again with its exact count; the same nodes as a pool large enough at once."""
    hairs, skin = geometry
    s = sc.from_dict({"light": [{**LIGHTS["spot"], "shadow": "deep", "shadow_resolution": 128}]})
    ref = shadow.build_light(gl, s.lights[0], hairs, skin)
    nodes = ref.stats["nodes"]
    assert nodes > 5000 + 1024   # the small guesses are short
    monkeypatch.setattr(deep, "pool_guess", lambda n_frag, n: guess)
    if room == "resolved again":   # a limit the exact pool fits, the grown one (twice as large) not
        monkeypatch.setattr(deep, "MAX_POOL_BYTES", 4 * int(nodes * 1.2))
    deep.release_buffers(gl)   # else the pool kept from the last build is used, large enough
    caplog.set_level("DEBUG", logger="hairpass.shadow")
    short = shadow.build_light(gl, s.lights[0], hairs, skin)
    assert f"short: {room}" in caplog.text or f"short, {nodes} nodes: {room}" in caplog.text
    assert np.array_equal(short.index, ref.index) and np.array_equal(short.pool, ref.pool)


@pytest.mark.parametrize("light", ["distant", "spot"])
@pytest.mark.parametrize("eps", [0.0, 0.01])
def test_whole_hairs_culled_give_the_same_nodes(gl, geometry, light, eps):
    """Hairs left out of the draw (wholly behind the skin by the host's bound) change no node."""
    every, some = without_and_with(gl, geometry, light, eps, hair_cull=False)
    hairs = geometry[0]
    assert np.array_equal(some.index, every.index)
    assert np.array_equal(some.pool, every.pool)
    assert some.stats["fragments"] == every.stats["fragments"]
    assert every.stats["hairs_drawn"] == len(hairs)
    assert some.stats["hairs_drawn"] < 0.8 * len(hairs)   # a good part of the far side is left out


def host_cull(gl, scene, hairs, skin):
    """The deep build's own host cull of ``scene``'s first light -> (frame, skin depth, margin, kept rows)."""
    from hairpass.shadow import cull, lightspace, raster

    pts, pad = shadow._points(hairs, skin)
    frame = lightspace.fit(scene.lights[0], pts, pad)
    geom = raster.Geometry(gl, hairs, skin)
    tex = raster.nearest_depth(gl, geom, frame, "skin")
    d, margin = raster.read_r32f(tex), deep.CULL_MARGIN * (frame.zmax - frame.zmin)
    keep = cull.kept(geom.hair_inst, frame, d, margin)
    rows = geom.hair_inst[keep]
    tex.release()
    geom.release()
    return frame, d, margin, keep, rows


@pytest.mark.parametrize("light", ["distant", "spot"])
def test_culled_hairs_alone_make_no_kept_fragment(gl, geometry, light):
    """The hairs the host culls, drawn alone with every one of them, leave no fragment past the depth
    test: the bound is conservative (and the hairs it keeps do leave some)."""
    hairs, skin = geometry
    s = sc.from_dict({"light": [{**LIGHTS[light], "shadow": "deep", "shadow_resolution": 160}]})
    keep = host_cull(gl, s, hairs, skin)[3]
    assert 0 < (~keep).sum() < len(keep)
    for sel, none in ((~keep, True), (keep, False)):
        part = Hairs.from_arrays(hairs.P[sel], width=hairs.width[sel], opacity=hairs.opacity[sel])
        m = shadow.build_light(gl, s.lights[0], part, skin, hair_cull=False)
        assert (m.stats["fragments"] == 0) == none


def test_rect_max_covers_the_rectangle():
    """The pyramid's answer is at least the max over the rectangle's texels, at most that of a
    rectangle twice as wide each way (2 x 2 cells of the level where it spans no more)."""
    from hairpass.shadow import cull

    rng = np.random.default_rng(3)
    d = rng.random((37, 37)).astype(np.float32)
    levels = cull.pyramid(d)
    x0, y0 = rng.integers(0, 37, 300), rng.integers(0, 37, 300)
    x1 = np.minimum(x0 + rng.integers(0, 20, 300), 36)
    y1 = np.minimum(y0 + rng.integers(0, 20, 300), 36)
    got = cull.rect_max(levels, x0, y0, x1, y1)
    for k in range(300):
        exact = d[y0[k]:y1[k] + 1, x0[k]:x1[k] + 1].max()
        w = max(x1[k] - x0[k], y1[k] - y0[k]) + 1
        wide = d[max(y0[k] - 2 * w, 0):y1[k] + 2 * w + 1, max(x0[k] - 2 * w, 0):x1[k] + 2 * w + 1].max()
        assert exact <= got[k] <= wide


@pytest.mark.parametrize("light", ["distant", "spot"])
def test_first_guess_counts_only_what_is_seen(gl, geometry, light):
    """The first build's guess of its fragments (no count from a previous build) is made from the hairs
    drawn and the part of them in front of the skin: near the count, where the guess over every hair
    is far above it."""
    from hairpass.shadow import cull

    hairs, skin = geometry
    s = sc.from_dict({"light": [{**LIGHTS[light], "shadow": "deep", "shadow_resolution": 160}]})
    m = shadow.build_light(gl, s.lights[0], hairs, skin)
    frame, d, margin, _, rows = host_cull(gl, s, hairs, skin)
    guess = cull.estimate_fragments(rows, frame, d, margin)
    count = m.stats["fragments"]
    assert 0.8 * count < guess < 1.4 * count
    assert deep.estimate_fragments(hairs, frame) > 1.5 * count


@pytest.mark.parametrize("light", ["distant", "spot"])
def test_the_cull_in_chunks_and_the_guess_from_a_sample(gl, geometry, light, monkeypatch):
    """A large groom's hairs are bounded a chunk at a time — the same hairs kept as all at once (each
    hair's answer is its own; the whole pyramid answers as the levels a chunk needs) — and its first
    guess is made from evenly spaced hairs: within a few % of the guess from all of them."""
    from hairpass.shadow import cull

    hairs, skin = geometry
    s = sc.from_dict({"light": [{**LIGHTS[light], "shadow": "deep", "shadow_resolution": 160}]})
    frame, d, margin, keep, rows = host_cull(gl, s, hairs, skin)
    full_guess = cull.estimate_fragments(rows, frame, d, margin)
    inst = raster_rows(gl, hairs, skin)
    monkeypatch.setattr(cull, "CHUNK", 256)
    monkeypatch.setattr(cull, "SAMPLE", 400)
    np.testing.assert_array_equal(cull.kept(inst, frame, d, margin), keep)
    assert len(rows) > 3 * 400 and abs(cull.estimate_fragments(rows, frame, d, margin) / full_guess - 1) < 0.05


def raster_rows(gl, hairs, skin):
    from hairpass.shadow import raster

    geom = raster.Geometry(gl, hairs, skin)
    try:
        return geom.hair_inst.copy()
    finally:
        geom.release()


@pytest.mark.parametrize("light", ["distant", "spot"])
def test_the_compute_raster_and_the_gpus_give_the_same_map(gl, geometry, light):
    """The deep pass's ribbons filled by the compute pass (shadow_deep_raster.comp.glsl, the default) and
    by llvmpipe's rasteriser: the same texels and, to the rasteriser's rounding, the same fragments and
    visibility (looked up on the CPU, hairpass.shadow.lookup, at points through the fur)."""
    from hairpass.shadow import lookup

    hairs, skin = geometry
    s = sc.from_dict({"light": [{**LIGHTS[light], "shadow": "deep", "shadow_resolution": 160}]})
    maps = {r: shadow.build_light(gl, s.lights[0], hairs, skin, rasteriser=r) for r in ("compute", "gl")}
    a, b = maps["compute"], maps["gl"]
    assert a.stats["fragments"] == pytest.approx(b.stats["fragments"], rel=0.01)
    assert np.mean(a.index[..., 1] > 0) == pytest.approx(np.mean(b.index[..., 1] > 0), abs=0.002)
    rng = np.random.default_rng(2)
    P = hairs.P[rng.integers(0, len(hairs), 4000), rng.integers(0, 4, 4000)].astype(np.float64)
    va, vb = lookup.visibility(a, P), lookup.visibility(b, P)
    assert 0.05 < vb.mean() < 0.95                      # points in light and in shadow
    assert np.abs(va - vb).mean() < 1e-3 and np.abs(va - vb).max() < 0.15   # seen: 3e-5, 0.105
