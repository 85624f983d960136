"""The pass renderer on the real EGL context (llvmpipe here): coverage, stability, order independence,
holdout, pass recombination, tiling, output. Small images, few hairs."""

from dataclasses import replace

import numpy as np
import pytest

from hairpass import exr
from hairpass import scene as scene_mod
from hairpass.errors import InputError
from hairpass.model import Hairs, Mesh
from hairpass.render import RenderSettings, load_hairs, render_frame, write_frame
from hairpass.render.camera import make_view
from hairpass.scene import Skin

FLAT_SHADING = {"noise_low_weight": 0.0, "noise_high_weight": 0.0, "random_colour": 0.0}


def make_scene(res=(128, 96), lights=1, skin=None, shadow="none", **sections):
    raw = {"camera": {"position": [0.0, 0.0, 4.0], "look_at": [0.0, 0.0, 0.0], "fov": 30.0,
                      "resolution": list(res)},
           "light": [{"name": f"l{i}", "direction": [-0.3 + 0.6 * i, -0.5, -1.0], "intensity": 1.0 + i,
                       "shadow": shadow}
                     for i in range(lights)]}
    raw.update(sections)
    sc = scene_mod.from_dict(raw)
    if skin is not None:
        sc = replace(sc, skin=Skin(obj="in-memory", colour=(0.5, 0.4, 0.3)))
    return sc


def straight(a, b, n=1):
    """(n, 4, 3) straight Bezier hairs from a to b (control points at thirds)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return np.array([[a + (b - a) * k / 3 for k in range(4)]] * n, np.float32)


def projected_area(scene, P, w0, w1, steps=20001):
    """∫ width_px(t) |ds/dt| dt along the projected curve, by numpy."""
    v = make_view(scene.camera)
    t = np.linspace(0, 1, steps)[:, None]
    p = np.asarray(P, float)
    B = (1 - t) ** 3 * p[0] + 3 * (1 - t) ** 2 * t * p[1] + 3 * (1 - t) * t ** 2 * p[2] + t ** 3 * p[3]
    c = np.c_[B, np.ones(len(B))] @ v.view_proj.T
    s = c[:, :2] / c[:, 3:] * 0.5 * np.array(v.resolution)
    seg = np.linalg.norm(np.diff(s, axis=0), axis=1)
    w = (w0 + (w1 - w0) * t[:, 0]) * v.focal_px / c[:, 3]
    return float(np.sum(seg * (w[1:] + w[:-1]) / 2))


def alpha(img):
    return img.layers[""][..., 3]


RASTERISERS = ("compute", "gl")   # [render] rasteriser: the compute pass (default) and the GPU's rasteriser


@pytest.mark.parametrize("rasteriser", RASTERISERS)
@pytest.mark.parametrize("angle,width", [(0.0, 0.03), (27.0, 0.03), (45.0, 0.01), (71.0, 0.004)])
def test_sum_alpha_is_projected_area(gl, angle, width, rasteriser):
    # 0.004 world units is 0.18 px here: drawn 1 px wide, opacity lowered by the same factor
    sc = make_scene(render={"rasteriser": rasteriser})
    d = np.array([np.cos(np.radians(angle)), np.sin(np.radians(angle)), 0.0])
    P = straight(-0.6 * d + [0.03, 0.01, 0], 0.6 * d + [0.03, 0.01, 0])
    img = render_frame(sc, ctx=gl, hairs=Hairs.from_arrays(P, width=[width, width]))
    want = projected_area(sc, P[0], width, width)
    assert alpha(img).sum() == pytest.approx(want, rel=0.02)
    assert alpha(img).max() <= 1.0


@pytest.mark.parametrize("rasteriser", RASTERISERS)
def test_sum_alpha_of_a_curved_tapered_hair(gl, rasteriser):
    sc = make_scene(render={"rasteriser": rasteriser})
    P = np.array([[[-0.5, -0.2, 0.1], [-0.2, 0.1, 0.0], [0.2, 0.0, -0.1], [0.5, 0.3, 0.0]]], np.float32)
    img = render_frame(sc, ctx=gl, hairs=Hairs.from_arrays(P, width=[0.03, 0.005]))
    assert alpha(img).sum() == pytest.approx(projected_area(sc, P[0], 0.03, 0.005), rel=0.02)


@pytest.mark.parametrize("rasteriser", RASTERISERS)
def test_hair_moving_a_tenth_of_a_pixel_keeps_its_coverage(gl, rasteriser):
    sc = make_scene(render={"rasteriser": rasteriser})
    px = 1.0 / make_view(sc.camera).focal_px * 4.0        # one pixel at the hair's distance, world units
    base = straight([-0.5, -0.1, 0.0], [0.45, 0.12, 0.0])
    sums = []
    for f in range(12):
        P = base + np.array([0.1 * px * f, 0.1 * px * f * 0.7, 0.0], np.float32)
        img = render_frame(sc, ctx=gl, hairs=Hairs.from_arrays(P, width=[0.3 * px, 0.2 * px]))
        sums.append(alpha(img).sum())
    sums = np.array(sums)
    assert np.all(np.abs(np.diff(sums)) / sums[:-1] < 0.02), sums
    assert np.ptp(sums) / sums.mean() < 0.02


def random_hairs(n, seed=3, opacity=0.6):
    rng = np.random.default_rng(seed)
    root = rng.uniform([-0.8, -0.6, -0.3], [0.8, 0.6, 0.3], (n, 3))
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    bend = rng.normal(scale=0.05, size=(n, 3))
    P = np.stack([root, root + d * 0.1, root + d * 0.2 + bend, root + d * 0.3 + bend], axis=1)
    colour = rng.uniform(0.1, 0.9, (n, 2, 3))
    return Hairs.from_arrays(P, width=rng.uniform(0.004, 0.02, (n, 2)), colour=colour,
                             opacity=[opacity, opacity * 0.5], rand=rng.uniform(0, 1, n))


def test_the_compute_rasteriser_and_the_gpus_agree(gl):
    """[render] rasteriser: the compute pass that walks each ribbon's pixels and llvmpipe's own
    rasteriser (the geometry shader's strips) fill the same ribbons — the same pixels and, to the
    rasteriser's rounding, the same values: every layer's total within 0.5 %, few pixels apart."""
    hairs = random_hairs(400)
    out = {}
    for r in RASTERISERS:
        st = {}
        out[r] = render_frame(make_scene(lights=2, render={"rasteriser": r}), ctx=gl, hairs=hairs, stats=st)
        out[r].fragments = st["fragments"]
    a, b = out["compute"], out["gl"]
    assert alpha(b).max() > 0.5 and a.fragments == pytest.approx(b.fragments, rel=0.01)
    for name in a.layers:
        x, y = a.layers[name].astype(np.float64), b.layers[name].astype(np.float64)
        assert np.abs(x.sum() - y.sum()) <= 5e-3 * np.abs(y).sum() + 1e-6, name
    apart = np.abs(alpha(a) - alpha(b)) > 0.05
    assert apart.sum() <= 0.01 * (alpha(b) > 0).sum()


def test_shuffled_hair_order_changes_no_pixel(gl):
    sc = make_scene(lights=2)
    hairs = random_hairs(400)
    a = render_frame(sc, ctx=gl, hairs=hairs)
    perm = np.random.default_rng(7).permutation(len(hairs))
    b = render_frame(sc, ctx=gl, hairs=hairs.take(perm))
    assert alpha(a).max() > 0.5           # the hairs overlap: the order matters
    for name in a.layers:
        diff = np.abs(a.layers[name] - b.layers[name]).max()
        assert diff <= 1e-4, f"layer {name!r}: {diff}"
    c = render_frame(sc, ctx=gl, hairs=hairs)
    for name in a.layers:                 # same inputs, same pixels
        assert np.array_equal(a.layers[name], c.layers[name]), name


def test_tiles_split_on_overflow_and_deep_lists_give_the_same_pixels(gl, monkeypatch):
    from hairpass.render import ribbons

    sc = make_scene(lights=1)
    hairs = random_hairs(300, seed=5)
    st_full, st_small, st_redo = {}, {}, {}
    full = render_frame(sc, ctx=gl, hairs=hairs, stats=st_full)
    # a pool of 2048 fragments cannot hold the frame's ~13,000: the tiles are planned from the host's
    # estimate so that none overflows; and a resolve that sorts few fragments a pass walks deep lists
    # in many passes
    small_settings = replace(RenderSettings(), pool_mb=2048 * 16 / 2 ** 20, batch=2)
    small = render_frame(sc, ctx=gl, hairs=hairs, stats=st_small, settings=small_settings)
    assert st_full["tiles_redone"] == 0 and st_small["tiles"] > 1 and st_small["tiles_redone"] == 0
    assert st_small["estimated_fragments"] == pytest.approx(st_full["fragments"], rel=0.1)
    # the default pool is sized to the frame (its estimate, with a margin), not to pool_mb's 128 MiB
    from hairpass.render import oit
    assert st_full["fragments"] <= st_full["capacity"] < oit.pool_capacity(gl, RenderSettings().pool_mb)
    assert st_full["capacity"] == max(oit.MIN_POOL, int(np.ceil(st_full["estimated_fragments"] * oit.POOL_MARGIN)))
    # an estimate far too low (none at all): the tiles overflow, are split and rendered again
    real = ribbons.footprint
    monkeypatch.setattr(ribbons, "footprint", lambda *a, **k: (real(*a, **k)[0], np.zeros(len(hairs), np.float32)))
    redo = render_frame(sc, ctx=gl, hairs=hairs, stats=st_redo, settings=small_settings)
    assert st_redo["tiles_redone"] > 0
    assert st_full["fragments"] > st_small["capacity"]
    for st, img in ((st_small, small), (st_redo, redo)):
        assert st["fragments"] == st_full["fragments"]   # every fragment resolved, none dropped
        for name in full.layers:
            assert np.abs(full.layers[name] - img.layers[name]).max() <= 1e-5, name


def test_only_the_hairs_region_is_resolved_and_the_picture_is_the_same(gl, monkeypatch):
    """Tiles cover only the rectangle the hairs' ribbons can reach (oit.hair_region); every channel is
    0 outside it; the picture equals the one resolved over the whole frame, bit for bit."""
    from hairpass.render import oit

    sc = make_scene(res=(160, 120), lights=2)
    rng = np.random.default_rng(4)
    root = rng.uniform([0.2, 0.15, -0.1], [0.6, 0.45, 0.1], (150, 3))   # the upper right of the frame
    P = np.stack([root, root + [0.05, 0.08, 0.0], root + [0.1, 0.12, 0.02], root + [0.15, 0.18, 0.02]], 1)
    hairs = Hairs.from_arrays(P, width=[0.006, 0.003])
    seen = []
    real = oit.render_tiles
    monkeypatch.setattr(oit, "render_tiles", lambda *a: (seen.append(a[7]), real(*a))[1])
    st = {}
    part = render_frame(sc, ctx=gl, hairs=hairs, stats=st)
    region_tiles = list(seen[-1])
    monkeypatch.setattr(oit, "hair_region", lambda bounds, W, H: (0, 0, W, H))
    whole = render_frame(sc, ctx=gl, hairs=hairs)
    x0 = min(t[0] for t in region_tiles)
    y0 = min(t[1] for t in region_tiles)
    x1 = max(t[0] + t[2] for t in region_tiles)
    y1 = max(t[1] + t[3] for t in region_tiles)
    assert (x1 - x0) * (y1 - y0) < 0.5 * 160 * 120                    # the region, not the frame
    A = alpha(whole)
    ys, xs = np.nonzero(A[::-1] > 0)                                  # GL rows (y up)
    assert x0 <= xs.min() and xs.max() < x1 and y0 <= ys.min() and ys.max() < y1
    for name in whole.layers:
        assert np.array_equal(part.layers[name], whole.layers[name]), name


def test_resolve_row_order_is_a_spread_permutation_and_changes_no_pixel(gl, monkeypatch):
    """The resolve visits a tile's rows of pixel groups in the order r * step mod rows (oit.row_step):
    every row once, any half of the dispatch spread over the tile's height (llvmpipe gives each thread
    one contiguous run of groups), and the picture the same, bit for bit, as in row order."""
    from hairpass.render import oit

    for rows in (1, 2, 3, 8, 45, 64, 135, 1000):
        step = oit.row_step(rows)
        order = [(r * step) % rows for r in range(rows)]
        assert sorted(order) == list(range(rows)), rows
        if rows >= 8:
            for half in (order[:rows // 2], order[rows // 2:]):   # two threads' runs
                low = sum(1 for r in half if r < rows / 2) / len(half)
                assert 0.3 <= low <= 0.7, (rows, low)
    sc = make_scene(lights=2)
    hairs = random_hairs(400)
    spread = render_frame(sc, ctx=gl, hairs=hairs)
    monkeypatch.setattr(oit, "row_step", lambda rows: 1)
    in_order = render_frame(sc, ctx=gl, hairs=hairs)
    assert alpha(spread).max() > 0.5
    for name in spread.layers:
        assert np.array_equal(spread.layers[name], in_order.layers[name]), name


def test_hair_region_bounds():
    from hairpass.render.oit import hair_region

    b = np.array([[10.2, 5.5, 30.1, 20.9], [-5, -5, 3.5, 2.0], [1, 1, -1, -1], [500, 500, 600, 600]], np.float32)
    assert hair_region(b, 100, 80) == (0, 0, 31, 21)      # clipped at 0, the empty and the outside one left out
    assert hair_region(b[2:], 100, 80) == (0, 0, 1, 1)    # no hair in the frame: one pixel
    assert hair_region(np.zeros((0, 4), np.float32), 100, 80) == (0, 0, 1, 1)


def plane(z, x0=-1.5, x1=0.0, y0=-1.5, y1=1.5) -> Mesh:
    P = np.array([[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]], np.float32)
    N = np.tile(np.array([[0, 0, 1]], np.float32), (4, 1))
    tri = np.array([[0, 1, 2], [0, 2, 3]], np.int32)
    uv = np.zeros((2, 3, 2), np.float32)
    return Mesh(P, N, tri, uv).validate()


@pytest.mark.parametrize("rasteriser", RASTERISERS)
def test_skin_holds_hair_out(gl, rasteriser):
    sc = make_scene(skin=True, render={"rasteriser": rasteriser})
    W, H = sc.camera.resolution
    # the skin covers the left half of the picture at z = 0; one hair behind it, one in front,
    # one lying on it (its roots must not be hidden: the depth bias)
    behind = straight([-0.6, 0.3, -0.2], [0.6, 0.3, -0.2])
    front = straight([-0.6, -0.3, 0.2], [0.6, -0.3, 0.2])
    on = straight([-0.6, 0.0, 0.0], [-0.2, 0.0, 0.0])
    hairs = Hairs.from_arrays(np.concatenate([behind, front, on]), width=[0.02, 0.02])
    img = render_frame(sc, ctx=gl, hairs=hairs, skin=plane(0.0))
    A, skin = alpha(img), img.layers["skin"]
    covered = skin[..., 3] > 0.5
    assert covered[:, : W // 2 - 2].all() and not covered[:, W // 2 + 2:].any()
    v = make_view(sc.camera)

    def rows(y, z):   # the picture rows round world height y at depth z (row 0 is the top)
        c = v.view_proj @ [0.0, y, z, 1.0]
        r = int(round((1 - (c[1] / c[3] * 0.5 + 0.5)) * H))
        return slice(r - 3, r + 4)

    rows_behind = rows(0.3, -0.2)
    assert A[rows_behind][covered[rows_behind]].max() == 0.0
    assert A[rows_behind][~covered[rows_behind]].sum() > 5.0
    rows_front = rows(-0.3, 0.2)
    on_skin = A[rows_front][:, : W // 2 - 2].sum()
    off_skin = A[rows_front][:, W // 2 + 2:].sum()
    assert on_skin == pytest.approx(off_skin * (W // 2 - 2) / (W - W // 2 - 2), rel=0.1)
    lying = A[rows(0.0, 0.0)].sum()
    assert lying == pytest.approx(projected_area(sc, on[0], 0.02, 0.02), rel=0.05)
    # the skin pass: lit by both nothing but its lights, one layer per light, and no hair shadow (stub)
    assert np.allclose(skin[..., :3], img.layers["skin_l0"], atol=1e-6)
    assert np.all(img.layers["skin_shadow_l0"] == 0.0)


def test_passes_recombine_to_the_beauty(gl):
    sc = make_scene(lights=2, shading=FLAT_SHADING)
    hairs = random_hairs(200, seed=11)
    hairs = replace(hairs, colour=np.tile(np.array([[[0.6, 0.4, 0.2]]], np.float32), (len(hairs), 2, 1)))
    img = render_frame(sc, ctx=gl, hairs=hairs)
    L = img.layers
    A = L[""][..., 3:4]
    some = A[..., 0] > 1e-3
    colour = np.where(A > 0, L["colour"] / np.maximum(A, 1e-12), 0)      # unpremultiplied (constant here)
    assert np.allclose(colour[some], [0.6, 0.4, 0.2], atol=1e-4)
    rebuilt = sum((L[f"diffuse_{n}"] * colour + L[f"specular_{n}"]) for n in ("l0", "l1"))
    assert np.abs(rebuilt - L[""][..., :3]).max() < 1e-4
    assert L["specular_l0"].max() > 0.0 and L["diffuse_l1"].max() > 0.0
    # every pass is premultiplied by the same weights: the v pass over A lies in [0, 1]
    v = L["v"][..., 0][some] / A[..., 0][some]
    assert v.min() >= -1e-6 and v.max() <= 1 + 1e-6


def test_tangent_and_v_layers_of_a_straight_hair(gl):
    sc = make_scene()
    P = straight([-0.5, 0.02, 0.0], [0.5, 0.02, 0.0])
    img = render_frame(sc, ctx=gl, hairs=Hairs.from_arrays(P, width=[0.05, 0.05]))
    A = alpha(img)
    m = A > 0.2
    T = img.layers["tangent"][m] / A[m][:, None]
    assert np.allclose(T, [1.0, 0.0, 0.0], atol=1e-4)
    v = img.layers["v"][..., 0] / np.maximum(A, 1e-12)
    cols = np.nonzero(m.any(0))[0]
    mean_v = [v[:, c][m[:, c]].mean() for c in cols]
    assert np.all(np.diff(mean_v) > 0) and mean_v[0] < 0.05 and mean_v[-1] > 0.95
    depth = img.layers["depth"][..., 0]
    assert np.all(depth[~(A > 0)] == 0.0)
    P = img.layers["position"][m] / A[m][:, None]       # the camera distance of the hair's points
    assert depth[m] == pytest.approx(np.linalg.norm(P - sc.camera.position, axis=1), abs=2e-3)


def test_write_frame_is_lossless_with_metadata(gl, tmp_path):
    sc = make_scene(lights=1, skin=True)
    hairs = random_hairs(50)
    path = tmp_path / "out.0003.exr"
    img = write_frame(sc, 3, path, ctx=gl, hairs=hairs, skin=plane(-0.5))
    assert img.size == tuple(sc.camera.resolution)   # the frame's window, placed in the picture
    img = img.whole()
    back = exr.read(path)
    assert set(back.layers) == set(img.layers)
    assert {"", "colour", "depth", "diffuse_l0", "specular_l0", "shadow_l0", "skin", "skin_l0",
            "skin_shadow_l0", "tangent", "position", "normal", "v"} <= set(back.layers)
    for name, a in img.layers.items():
        assert np.array_equal(back.layers[name], a), name
    m = back.meta
    assert np.allclose(np.asarray(m["worldToCamera"]), sc.camera.view().T, atol=1e-6)
    assert np.allclose(np.asarray(m["worldToNDC"]), (sc.camera.projection() @ sc.camera.view()).T, atol=1e-5)
    assert m["glRenderer"] == gl.info["GL_RENDERER"] and m["sceneHash"] == sc.digest()
    assert m["hairpassVersion"]
    assert not [p for p in tmp_path.iterdir() if p.name != "out.0003.exr"]   # no temporary left


def test_render_settings_are_checked():
    with pytest.raises(InputError, match=r"\[render\] min_width"):
        make_scene(render={"min_width": -1.0})
    with pytest.raises(InputError, match="unknown key 'samples'"):
        make_scene(render={"samples": 4})
    assert make_scene(render={"batch": 8}).render == RenderSettings(batch=8)


def test_hair_opacity_multiplies(tmp_path):
    from hairpass import hairfile

    hairs = random_hairs(5)
    path = tmp_path / "h.hair"
    hairfile.write(path, hairs)
    sc = make_scene(hair={"curves": [str(path)], "opacity": [0.5, 0.25]})
    got = load_hairs(sc)
    ref = hairfile.read(path)
    assert len(got) == len(ref) > 0
    assert np.allclose(got.opacity, ref.opacity * [0.5, 0.25])


def test_shadow_lookup_compiled_out_only_for_unshadowed_lights(gl, monkeypatch):
    # light 0 casts a deep shadow, light 1 none: the resolve compiles light 1's lookup out, which
    # must give exactly what the runtime lookup gives (visibility 1), and light 0's must still shadow
    from hairpass.shadow import ShadowMaps

    sc = make_scene(lights=2)
    lights = list(sc.lights)
    lights[0] = replace(lights[0], shadow="deep")
    sc = replace(sc, lights=lights)
    hairs = random_hairs(400, opacity=0.8)
    seen = []
    real = ShadowMaps.shadowed
    monkeypatch.setattr(ShadowMaps, "shadowed", lambda s: seen.append(real(s)) or seen[-1])
    compiled = render_frame(sc, ctx=gl, hairs=hairs)
    assert seen == [0b01]
    monkeypatch.setattr(ShadowMaps, "shadowed", lambda s: 0xFFFF)   # every lookup at run time
    runtime = render_frame(sc, ctx=gl, hairs=hairs)
    for name in compiled.layers:
        assert np.array_equal(compiled.layers[name], runtime.layers[name]), name
    shadow0, shadow1 = compiled.layers["shadow_l0"], compiled.layers["shadow_l1"]
    assert shadow0.max() > 0.1 and not shadow1.any()


def test_shading_maps_compiled_in_give_the_runtime_flags_pixels(gl, tmp_path, monkeypatch):
    # the resolve compiles the bound maps' flags in (absent maps' lookups vanish); with maps bound it
    # must give exactly what the uniform flags give, and the maps must show
    from hairpass.render import oit

    rng = np.random.default_rng(4)
    exr.write(tmp_path / "colour.exr", {"": rng.uniform(0.2, 1.0, (8, 8, 3)).astype(np.float32)})
    exr.write(tmp_path / "ks.exr", {"Y": rng.uniform(0.0, 1.0, (8, 8, 1)).astype(np.float32)})
    sc = make_scene(shading={"colour_map": str(tmp_path / "colour.exr"), "ks_map": str(tmp_path / "ks.exr")})
    hairs = replace(random_hairs(200), surface_uv=rng.uniform(0, 1, (200, 2)).astype(np.float32))
    compiled = render_frame(sc, ctx=gl, hairs=hairs)
    plain = render_frame(make_scene(), ctx=gl, hairs=hairs)
    real = oit.ResolvePass
    monkeypatch.setattr(oit, "ResolvePass", lambda *a, **k: real(*a, **{**k, "map_flags": None}))
    runtime = render_frame(sc, ctx=gl, hairs=hairs)
    for name in compiled.layers:
        assert np.array_equal(compiled.layers[name], runtime.layers[name]), name
    assert np.abs(compiled.layers["colour"] - plain.layers["colour"]).max() > 0.05
    assert np.abs(compiled.layers["specular_l0"] - plain.layers["specular_l0"]).max() > 0.01


def test_fragments_at_one_distance_blend_in_content_order_whatever_the_append_order(gl, monkeypatch):
    # On a GPU the node index (the append order of the atomics) changes run to run: fragments of one hair
    # at the very same distance must blend in an order set by their content (packed v|alpha), not by the
    # node index. The lists are written by hand here (one pixel, 12 fragments of hair 0 at one distance,
    # two of them identical) in three append orders; batch=2 sorts 8 keys a pass, so the selection of
    # "the smallest keys after the last one" across passes is exercised on these ties too.
    from hairpass.render import oit

    rng = np.random.default_rng(11)
    q16 = lambda x: np.round(np.asarray(x) * 65535) / 65535     # noqa: E731 (unorm16, as packUnorm2x16)
    v, a = q16(rng.uniform(0.0, 1.0, 12)), q16(rng.uniform(0.05, 0.3, 12))
    v[7], a[7] = v[3], a[3]
    z = (np.round(a * 65535).astype(np.uint32) << 16) | np.round(v * 65535).astype(np.uint32)
    d = np.float32(4.0).view(np.uint32)
    W, H, px, py = 16, 16, 3, 5

    def lists_in(order):
        nodes = np.zeros((len(order), 4), np.uint32)
        for k, i in enumerate(order):      # node k (referred to as k + 1) holds fragment i
            nodes[k] = (d, 0, z[i], k)     # next: the node before it (0 ends the list)
        heads = np.zeros(W * H, np.uint32)
        heads[py * W + px] = len(order)
        return heads, nodes

    real = oit.render_tiles
    results = []
    for order in (np.arange(12), np.arange(12)[::-1], rng.permutation(12)):
        heads, nodes = lists_in(order)

        def render_tiles(ctx, fbo, rib, lists, *args, heads=heads, nodes=nodes):
            class Fake:     # draws no ribbon: appends the nodes above instead
                def draw(self, *a):
                    lists.heads.write(heads.tobytes())
                    lists.nodes.write(nodes.tobytes())
                    lists.counter.write(np.uint32(len(nodes)).tobytes())
            return real(ctx, fbo, Fake(), lists, *args)

        monkeypatch.setattr(oit, "render_tiles", render_tiles)
        # the lists above are the whole frame's: one tile of the whole frame, not the hair's region
        monkeypatch.setattr(oit, "hair_region", lambda bounds, W, H: (0, 0, W, H))
        st = {}
        results.append(render_frame(make_scene(res=(W, H)), ctx=gl, stats=st, hairs=Hairs.from_arrays(
            straight([-0.5, 0.0, 0.0], [0.5, 0.0, 0.0]), width=[0.01, 0.01]),
            settings=replace(RenderSettings(), batch=2, min_transmittance=0.0)))
        assert st["tiles"] == 1 and st["fragments"] == 12
    for img in results[1:]:
        for name in results[0].layers:
            assert np.array_equal(results[0].layers[name], img.layers[name]), name
    # front to back in the order of (alpha, v) — z's high and low halves — each fragment exactly once
    s = np.argsort(z, kind="stable")
    w = a[s] * np.cumprod(np.r_[1.0, 1.0 - a[s][:-1]])
    row = H - 1 - py
    assert alpha(results[0])[row, px] == pytest.approx(w.sum(), abs=1e-5)
    assert results[0].layers["v"][row, px, 0] == pytest.approx(np.sum(w * v[s]), abs=1e-5)
    append = np.arange(12)[::-1]           # the list walked from its head: the last appended first
    w_append = a[append] * np.cumprod(np.r_[1.0, 1.0 - a[append][:-1]])
    assert abs(np.sum(w_append * v[append]) - np.sum(w * v[s])) > 1e-3   # the order does matter here


def corner_scene():
    """Hair in the upper right, a skin plane in the lower left: the frame's window is their union, with
    empty pixels inside it and outside."""
    sc = make_scene(res=(160, 120), lights=2, skin=True)
    h = random_hairs(200, seed=4)
    P = h.P * 0.3 + np.array([0.55, 0.35, 0.0], np.float32)
    return sc, replace(h, P=P.astype(np.float32)), plane(-0.5, x0=-1.2, x1=-0.6, y0=-0.8, y1=-0.3)


@pytest.mark.parametrize("case", ["corners", "motion+crypto", "one sample", "behind the eye", "nothing"])
def test_the_frame_window_holds_every_pixel_drawn(gl, case):
    """With ``[render] crop`` the layers are made only for the frame's window (the union of the hair's
    region and the skin's projected box, :func:`content_window`); placed in the picture they are, bit
    for bit, the whole frame's render (``crop = false``). A skin reaching behind the eye makes it the
    whole frame; nothing in view, one pixel."""
    sc, hairs, skin = corner_scene()
    settings = sc.render
    if case == "motion+crypto":
        settings = replace(settings, layers=settings.layers + ("motion", "cryptomatte"))
    if case == "one sample":
        settings = replace(settings, skin_samples=1)
    if case == "behind the eye":   # one corner behind the camera (z = 4)
        skin = Mesh(np.array([[-1, -1, -0.5], [1, -1, -0.5], [0, -1, 6]], np.float32), np.tile([[0, 1, 0]], (3, 1))
                    .astype(np.float32), np.array([[0, 1, 2]], np.int32), np.zeros((1, 3, 2), np.float32)).validate()
    if case == "nothing":
        hairs, skin = replace(hairs, P=(hairs.P + np.array([0, 0, 9], np.float32))), None
        sc = replace(sc, skin=None)
    win = render_frame(sc, ctx=gl, hairs=hairs, skin=skin, settings=settings, windowed=True)
    full = render_frame(sc, ctx=gl, hairs=hairs, skin=skin, settings=replace(settings, crop=False))
    W, H = sc.camera.resolution
    assert win.size == (W, H) and full.shape == (H, W)
    h, w = win.shape
    if case == "behind the eye":
        assert (h, w) == (H, W)
    elif case == "nothing":
        assert (h, w) == (1, 1) and not any(a.any() for a in full.layers.values())
    else:
        assert h * w < 0.6 * H * W   # hair and skin in two corners: the window is a part of the frame
        assert alpha(full).max() > 0.5 and full.layers["skin"][..., 3].max() == 1.0
    placed = win.whole()
    assert placed.layers.keys() == full.layers.keys()
    for name in full.layers:
        np.testing.assert_array_equal(placed.layers[name], full.layers[name], err_msg=name)
