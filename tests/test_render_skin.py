"""The skin's antialiased edge (``[render] skin_samples``): the layers' alpha is the skin's pixel
coverage, the colours premultiplied by it, the interior and the hair's holdout as at one sample a
pixel. Small images on the real EGL context (llvmpipe: at most 4 samples)."""

import logging
from dataclasses import replace

import numpy as np
import pytest

from hairpass import scene as scene_mod
from hairpass.errors import InputError
from hairpass.model import Hairs, Mesh
from hairpass.render import RenderSettings, render_frame
from hairpass.render import skin as skin_mod
from hairpass.render.camera import make_view
from hairpass.scene import Skin
from hairpass.scene.render import SKIN_SAMPLES


def make_scene(lights=2, res=(128, 96)):
    raw = {"camera": {"position": [0.0, 0.0, 4.0], "look_at": [0.0, 0.0, 0.0], "fov": 30.0,
                      "resolution": list(res)},
           "light": [{"name": f"l{i}", "direction": [-0.3 + 0.6 * (i % 3), -0.5 + 0.2 * i, -1.0],
                      "intensity": 1.0 + 0.5 * i, "shadow": "none"} for i in range(lights)]}
    sc = scene_mod.from_dict(raw)
    return replace(sc, skin=Skin(obj="in-memory", colour=(0.5, 0.4, 0.3)))


def disc(centre, r, n=512) -> Mesh:
    """A flat fan facing the camera: its picture is a circle (an inscribed 512-gon: 0.0005 px off)."""
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    c = np.asarray(centre, float)
    P = np.r_[[c], np.c_[c[0] + r * np.cos(a), c[1] + r * np.sin(a), np.full(n, c[2])]].astype(np.float32)
    N = np.tile(np.float32([[0, 0, 1]]), (n + 1, 1))
    tri = np.c_[np.zeros(n), 1 + np.arange(n), 1 + (np.arange(n) + 1) % n].astype(np.int32)
    return Mesh(P, N, tri, np.zeros((n, 3, 2), np.float32)).validate()


def sphere(centre, r, nu=40, nv=20) -> Mesh:
    """A UV sphere, smooth normals: triangles a few pixels wide, so many pixels straddle two."""
    th, ph = np.meshgrid(np.linspace(0, np.pi, nv + 1), np.linspace(0, 2 * np.pi, nu, endpoint=False),
                         indexing="ij")
    N = np.c_[(np.sin(th) * np.cos(ph)).ravel(), (np.sin(th) * np.sin(ph)).ravel(), np.cos(th).ravel()]
    tri = []
    for i in range(nv):
        for j in range(nu):
            a, b = i * nu + j, i * nu + (j + 1) % nu
            tri += [[a, a + nu, b + nu], [a, b + nu, b]]
    tri = np.array(tri, np.int32)
    P = (np.asarray(centre) + r * N).astype(np.float32)
    return Mesh(P, N.astype(np.float32), tri, np.zeros((len(tri), 3, 2), np.float32)).validate()


def far_hair():
    """One hair off the picture: the render needs hair, these tests look at the skin."""
    P = np.array([[[5.0 + k / 30, 5.0, 0.0] for k in range(4)]], np.float32)
    return Hairs.from_arrays(P, width=[0.01, 0.01])


def crossing_hairs():
    """Hairs in front of, behind and across the sphere's silhouette (the holdout at the edge)."""
    out = []
    for y in np.linspace(-0.5, 0.4, 7):
        for z in (-0.4, 0.0, 0.45):
            a, b = np.array([-0.2, y, z]), np.array([0.9, y + 0.2, z])
            out.append([a + (b - a) * k / 3 for k in range(4)])
    return Hairs.from_arrays(np.array(out, np.float32), width=[0.015, 0.01])


def render(sc, skin, samples, hairs=None, **kw):
    return render_frame(sc, ctx=kw.pop("ctx"), hairs=hairs or far_hair(), skin=skin,
                        settings=replace(RenderSettings(), skin_samples=samples), **kw).layers


def disc_coverage(sc, centre, r, n=16):
    """Each pixel's area inside the disc's picture (row 0 at the top), by n x n points a pixel."""
    v = make_view(sc.camera)
    W, H = v.resolution

    def px(p):
        c = v.view_proj @ [*p, 1.0]
        return (c[0] / c[3] * 0.5 + 0.5) * W, (1 - (c[1] / c[3] * 0.5 + 0.5)) * H

    cx, cy = px(centre)
    rad = px((centre[0] + r, centre[1], centre[2]))[0] - cx
    k = (np.arange(n) + 0.5) / n
    xs, ys = (np.arange(W)[:, None] + k).ravel(), (np.arange(H)[:, None] + k).ravel()
    inside = (xs[None, :] - cx) ** 2 + (ys[:, None] - cy) ** 2 <= rad ** 2
    return inside.reshape(H, n, W, n).mean(axis=(1, 3))


def test_edge_alpha_is_the_coverage(gl):
    sc = make_scene()
    centre, r = (0.113, -0.071, 0.0), 0.5          # off the pixel grid's symmetry
    cov = disc_coverage(sc, centre, r)
    edge = (cov > 0) & (cov < 1)
    assert edge.sum() > 100
    err = {}
    for n in (1, 4):
        A = render(sc, disc(centre, r), n, ctx=gl)["skin"][..., 3]
        assert A.min() >= 0.0 and A.max() <= 1.0
        assert (A[cov == 0] == 0).all()
        err[n] = np.abs(A - cov)[edge].mean()
        if n == 1:
            assert set(np.unique(A)) == {0.0, 1.0}   # one sample: a binary holdout, as before
    # measured on llvmpipe (4 samples, its most): 0.200 at 1 sample, 0.080 at 4
    assert err[4] < 0.5 * err[1] and err[4] < 0.1, err


def test_interior_unchanged_edges_premultiplied_holdout_unchanged(gl):
    sc = make_scene(lights=2)
    m = sphere((0.1, -0.05, 0.0), 0.5)
    hairs = crossing_hairs()
    one, four = render(sc, m, 1, hairs, ctx=gl), render(sc, m, 4, hairs, ctx=gl)
    A1, A4 = one["skin"][..., 3:4], four["skin"][..., 3:4]
    names = ["skin", "skin_l0", "skin_l1", "skin_shadow_l0", "skin_shadow_l1"]
    # the hair is held out by the same one-sample depth: every hair layer identical
    for k in one:
        if k not in names:
            assert np.array_equal(one[k], four[k]), k
    assert A4.min() >= 0 and A4.max() <= 1
    full = (A1 == 1)[..., 0] & (A4 == 1)[..., 0]
    edge = (A4 > 0)[..., 0] & (A4 < 1)[..., 0]
    assert full.sum() > 1000 and edge.sum() > 60
    for k in names:   # the interior: the one-sample values
        np.testing.assert_allclose(four[k][full], one[k][full], atol=1e-5, err_msg=k)
    # an edge pixel whose centre the skin covers: the one-sample colour x the coverage
    centred = edge & (A1 == 1)[..., 0]
    for k in ("skin", "skin_l0", "skin_l1"):
        np.testing.assert_allclose(four[k][..., :3][centred] / A4[centred], one[k][..., :3][centred],
                                   rtol=1e-5, atol=1e-6, err_msg=k)
    # everywhere: premultiplied (RGB <= A x the brightest one-sample colour), skin = sum of the lights
    top = one["skin"][..., :3].max()
    assert (four["skin"][..., :3] <= A4 * top + 1e-6).all()
    np.testing.assert_allclose(four["skin"][..., :3], four["skin_l0"] + four["skin_l1"], atol=1e-5)
    # against an 8 x 8 supersampled render of the crop, box-filtered: the edge is nearer the truth
    W, H = sc.camera.resolution
    ref = render_frame(sc, ctx=gl, hairs=far_hair(), skin=m, window=(0, 0, W, H), scale=8,
                       settings=replace(RenderSettings(), skin_samples=1)).layers["skin"]
    ref = ref.reshape(H, 8, W, 8, 4).mean(axis=(1, 3))
    ref_edge = (ref[..., 3] > 0) & (ref[..., 3] < 1)
    e1 = np.abs(one["skin"] - ref)[ref_edge].mean(axis=0)
    e4 = np.abs(four["skin"] - ref)[ref_edge].mean(axis=0)
    # measured: alpha 0.207 -> 0.087, RGB 0.048 -> 0.033 (mean over R, G, B); the outer half of the
    # outline takes its neighbours' colours (shading it at its own samples gave 0.025, at twice the cost)
    assert e4[3] < 0.5 * e1[3] and e4[:3].mean() < 0.75 * e1[:3].mean(), (e1, e4)


def test_outline_premultiplies_the_inner_half_and_fills_the_outer_from_its_neighbours():
    # one pixel row: [interior, edge with its centre covered, edge with its centre off the skin, outside]
    out = {"skin": np.array([[[0.4, 0.3, 0.2, 1], [0.8, 0.6, 0.4, 1], [0, 0, 0, 0], [0, 0, 0, 0]]], np.float32),
           "skin_k": np.array([[[0.4, 0.3, 0.2], [0.8, 0.6, 0.4], [0, 0, 0], [0, 0, 0]]], np.float32),
           "skin_shadow_k": np.array([[[0.3], [1.0], [0.0], [0.0]]], np.float32)}
    skin_mod._outline(out, np.array([[1.0, 0.5, 0.25, 0.0]], np.float32))
    # inner: colour x coverage, shadow as it was; outer: the mean of its covered 8-neighbours (pixel 1
    # alone here, its own colour, not premultiplied) x its coverage, their mean shadow
    np.testing.assert_allclose(out["skin"][0], [[0.4, 0.3, 0.2, 1], [0.4, 0.3, 0.2, 0.5],
                                                [0.2, 0.15, 0.1, 0.25], [0, 0, 0, 0]], rtol=1e-6)
    np.testing.assert_allclose(out["skin_k"][0], [[0.4, 0.3, 0.2], [0.4, 0.3, 0.2], [0.2, 0.15, 0.1],
                                                  [0, 0, 0]], rtol=1e-6)
    np.testing.assert_allclose(out["skin_shadow_k"][0, :, 0], [0.3, 1.0, 1.0, 0.0])


def test_bands_and_light_groups_give_the_one_band_picture(gl, monkeypatch):
    sc = make_scene(lights=9, res=(64, 48))   # two light groups (7 + 2)
    m = sphere((0.05, 0.0, 0.0), 0.6, 24, 12)
    # the coverage pass: an 8-bit sample a pixel, 4 samples: 1080p in one band of 7.9 MiB
    assert skin_mod.band_rows(1920, 1080, 4) == 1080
    whole = render(sc, m, 4, ctx=gl)
    monkeypatch.setattr(skin_mod, "MSAA_BUDGET", 64 * 4 * skin_mod.COVER_BYTES * 7)   # 7 rows a band: 7 bands
    assert skin_mod.band_rows(64, 48, 4) == 7
    banded = render(sc, m, 4, ctx=gl)
    assert set(whole) == set(banded)
    for k in whole:
        assert np.array_equal(banded[k], whole[k]), k


@pytest.mark.parametrize("bad", [0, 3, 64, -4, 4.0, True, "4"])
def test_bad_skin_samples_is_an_input_error_naming_the_key(bad):
    raw = {"camera": {"resolution": [32, 24]}, "render": {"skin_samples": bad}}
    with pytest.raises(InputError, match="skin_samples"):
        scene_mod.from_dict(raw)
    with pytest.raises(InputError, match="skin_samples"):
        RenderSettings.from_table({"skin_samples": bad})


def test_skin_samples_default_and_values():
    assert RenderSettings().skin_samples == 4
    sc = scene_mod.from_dict({"camera": {"resolution": [32, 24]}})
    assert sc.render.skin_samples == 4
    for n in SKIN_SAMPLES:
        assert RenderSettings.from_table({"skin_samples": n}).skin_samples == n


def test_more_samples_than_the_driver_offers_are_clamped_and_logged_once(gl, caplog):
    most = int(gl.info["GL_MAX_SAMPLES"])
    asked = max(n for n in SKIN_SAMPLES)
    if asked <= most:
        pytest.skip(f"the driver offers {most} samples")
    skin_mod._CLAMPED.discard((asked, most))
    with caplog.at_level(logging.WARNING, logger="hairpass.render"):
        got = [skin_mod.usable_samples(gl, asked) for _ in range(3)]
    assert got == [1 << (most.bit_length() - 1)] * 3 and got[0] <= most
    assert sum("skin_samples" in r.getMessage() for r in caplog.records) == 1
    assert skin_mod.usable_samples(gl, 1) == 1
