"""The Shake preset (thesis §6.5): with default values it reproduces the renderer's beauty."""

import numpy as np
import pytest

from comp import presets
from comp.synthetic import expected, passes
from hairpass import exr

LIGHTS = ("key", "fill")


def skin_passes(skin: str, fragments: int, seed: int) -> dict:
    """Synthetic passes with the skin as a file has it: per light (``lights``), only lit (``mean``), none."""
    L = passes(24, 32, LIGHTS, fragments=fragments, seed=seed)
    if skin != "lights":
        for l in LIGHTS:
            L.pop(f"skin_{l}")
    if skin == "none":
        for k in ["skin"] + [f"skin_shadow_{l}" for l in LIGHTS]:
            L.pop(k)
    return L


@pytest.mark.parametrize("skin", ["lights", "mean", "none"])
def test_exact_for_one_fragment_per_pixel(tmp_path, skin):
    L = skin_passes(skin, fragments=1, seed=3)
    exr.write(tmp_path / "p.0001.exr", L)
    g = presets.shake(tmp_path / "p.####.exr")
    out = g.evaluate(frame=1).rgba
    if skin == "none":
        assert g.output == "hair"
        np.testing.assert_allclose(out, L[""], atol=1e-6)
    else:
        np.testing.assert_allclose(out, expected(L, LIGHTS, skin), atol=1e-6)
        np.testing.assert_allclose(g.evaluate("hair", frame=1).rgba, L[""], atol=1e-6)


def test_lights_come_from_the_layer_names(tmp_path):
    exr.write(tmp_path / "p.0004.exr", passes(4, 4, ("rim", "key", "bounce")))
    assert presets.discover(tmp_path / "p.0004.exr") == (["bounce", "key", "rim"], "lights")
    g = presets.shake(str(tmp_path / "p.####.exr"))
    assert {"bright_bounce", "bright_key", "bright_rim"} <= set(g.nodes)
    with pytest.raises(Exception, match="no file matches"):
        presets.shake(str(tmp_path / "q.####.exr"))


def test_brightness_of_a_shadow_changes_only_that_light(tmp_path):
    L = passes(16, 16, LIGHTS, fragments=1, seed=4)
    exr.write(tmp_path / "p.exr", L)
    g = presets.shake(tmp_path / "p.exr")
    g["bright_key"].set(value=1.0)  # the key light's shadow switched off
    out = g.evaluate("hair").rgba
    A = L[""][..., 3:]
    un = {k: np.divide(L[k], A, out=np.zeros_like(L[k]), where=A > 0) for k in L if k}
    key = un["diffuse_key"] * un["colour"] + un["specular_key"]
    fill = (un["diffuse_fill"] * un["colour"] + un["specular_fill"]) * (1 - un["shadow_fill"])
    np.testing.assert_allclose(out[..., :3], (key + fill) * A, atol=1e-5)


# Measured on the scene below (64×48, two lights, ~1300 hairs on a sphere, llvmpipe): where several
# fragments blend in a pixel the comp only has their weighted means, so (Σw d)(Σw c)(1 − Σw(1−V))/A²
# differs from Σ w d c V. Measured: max |Δ| 0.067 of a beauty peaking at 1.2, mean 1.4e-3 (with
# deep shadows); exact (< 1e-6) for one fragment per pixel (the synthetic tests above).
TOL_MAX, TOL_MEAN = 0.1, 3e-3


def _render(gl, tmp_path, layers=None):
    from hairpass import obj, scene as sc
    from hairpass.interpolate import interpolate, synthetic
    from hairpass.model import Mesh
    from hairpass.render import render_frame

    P, tri = synthetic.icosphere(2, 0.6)
    P = P.astype(np.float32)
    skin = Mesh(P=P, N=obj.vertex_normals(P, tri), triangles=tri, uv=np.zeros((len(tri), 3, 2), np.float32)).validate()
    hairs = interpolate(synthetic.from_mesh(P, tri, density=300.0, length=0.25, bend=0.3, root_width=0.01,
                                            tip_width=0.004))
    s = sc.from_dict({"camera": {"position": [0.0, 0.2, 3.2], "look_at": [0, 0, 0], "fov": 35.0,
                                 "resolution": [64, 48]},
                      "light": [{"name": "key", "direction": [-0.4, -1.0, -0.3]},
                                {"name": "rim", "direction": [0.6, -0.2, 0.8], "intensity": 0.7}],
                      "skin": {"obj": "x.obj"}, "hair": {"curves": ["x.hair"]},
                      **({"render": {"layers": layers}} if layers else {})})
    img = render_frame(s, None, gl, hairs=hairs, skin=skin)
    exr.write(tmp_path / "r.exr", img.layers, img.meta)
    return img.layers


def test_matches_the_renderers_beauty_on_a_rendered_frame(gl, tmp_path):
    L = _render(gl, tmp_path)
    g = presets.shake(tmp_path / "r.exr")
    assert [n for n in g.nodes if n.startswith("bright_")] == ["bright_key", "bright_rim"]
    ok = np.isfinite(L[""]).all(-1)  # (a pixel the renderer got wrong is its bug, not the comp's)
    assert ok.mean() > 0.99
    hair = g.evaluate("hair").rgba
    out = g.evaluate().rgba
    e = expected(L, ("key", "rim"))
    with np.errstate(invalid="ignore"):  # the renderer's non-finite pixels, if any, are left out
        d_hair, d_out = np.abs(hair - L[""])[ok], np.abs(out - e)[ok]
    assert d_hair.max() < TOL_MAX and d_hair.mean() < TOL_MEAN, (d_hair.max(), d_hair.mean())
    assert d_out.max() < TOL_MAX and d_out.mean() < TOL_MEAN
    assert (out[..., 3][ok] >= L[""][..., 3][ok] - 1e-6).all()  # the skin fills in under the hair


LOOK_NODES = ("diffuse_gain_", "specular_gain_", "skin_gain")


def _without_look_nodes(g):
    """The graph as the preset was before its look parameters: every Grade gain and the skin gain
    taken out, their readers wired to what they read."""
    from comp import fileformat

    d = fileformat.to_dict(g)
    drop = {n["name"]: next(iter(n["inputs"].values())) for n in d["nodes"] if n["name"].startswith(LOOK_NODES)}
    d["nodes"] = [n for n in d["nodes"] if n["name"] not in drop]
    for n in d["nodes"]:
        n["inputs"] = {k: drop.get(v, v) for k, v in n["inputs"].items()}
    return fileformat.from_dict(d)


@pytest.mark.parametrize("skin", ["lights", "mean", "none"])
def test_look_parameters_at_their_defaults_change_no_float(tmp_path, skin):
    L = skin_passes(skin, fragments=3, seed=5)
    exr.write(tmp_path / "p.exr", L)
    g = presets.shake(tmp_path / "p.exr")
    names = set(g.nodes)
    assert {f"{p}_gain_{l}" for p in ("diffuse", "specular") for l in LIGHTS} <= names
    assert ("skin_gain" in names) == (skin != "none")
    old = _without_look_nodes(g)
    assert len(old.nodes) < len(g.nodes) and old.output == g.output
    np.testing.assert_array_equal(g.evaluate().rgba, old.evaluate().rgba)


def test_look_parameters_do_what_their_table_says(tmp_path):
    L = passes(16, 20, LIGHTS, fragments=1, seed=6)
    exr.write(tmp_path / "p.exr", L)
    g = presets.shake(tmp_path / "p.exr")
    gd, gs, v, u, k = (1.5, 0.8, 0.6), (0.2, 0.4, 2.0), 0.3, 0.7, 1.7
    g["diffuse_gain_key"].set(gain=gd)
    g["specular_gain_fill"].set(gain=gs)
    g["bright_key"].set(value=v)
    g["skin_bright_fill"].set(value=u)
    g["skin_gain"].set(value=k)
    out = g.evaluate().rgba
    A = L[""][..., 3:]
    un = {n: np.divide(L[n], A, out=np.zeros_like(L[n]), where=A > 0) for n in ("colour", "shadow_key", "shadow_fill")}
    key = (L["diffuse_key"] * gd * un["colour"] + L["specular_key"]) * (1 + (v - 1) * un["shadow_key"])
    fill = (L["diffuse_fill"] * un["colour"] + L["specular_fill"] * gs) * (1 - un["shadow_fill"])
    skin = k * (L["skin_key"] * (1 - L["skin_shadow_key"]) + L["skin_fill"] * (1 + (u - 1) * L["skin_shadow_fill"]))
    np.testing.assert_allclose(out[..., :3], key + fill + skin * (1 - A), atol=1e-5)
    np.testing.assert_allclose(out[..., 3:], A + L["skin"][..., 3:] * (1 - A), atol=1e-6)


def test_exact_preset_is_the_beauty_on_a_rendered_frame(gl, tmp_path):
    L = _render(gl, tmp_path, layers=["lit"])
    g = presets.exact(tmp_path / "r.exr")
    assert {"diffuse_gain_key", "specular_gain_rim", "skin_gain", "over"} <= set(g.nodes)
    A = L[""][..., 3]
    assert ((A > 0.05) & (A < 0.95)).sum() > 100 and (L["shadow_key"][..., 0] > 0.05 * A).sum() > 100
    hair = g.evaluate("hair").rgba
    scale = float(np.abs(L[""]).max())
    # float precision: the renderer sums per fragment and light, the comp per light then over lights
    assert np.abs(hair - L[""]).max() <= 2e-6 * scale, np.abs(hair - L[""]).max()
    out = g.evaluate().rgba
    assert np.abs(out - expected(L, ("key", "rim"))).max() <= 2e-6 * scale
    # where the Shake tree, from the per-pixel means, is off by far more on the same frame
    shake = presets.shake(tmp_path / "r.exr").evaluate("hair").rgba
    assert np.abs(shake - L[""]).max() > 100 * np.abs(hair - L[""]).max()


def test_exact_preset_needs_the_lit_layers(tmp_path):
    exr.write(tmp_path / "p.exr", passes(4, 4, LIGHTS))
    with pytest.raises(Exception, match=r"no lit_diffuse_fill.*\"lit\" in \[render\] layers"):
        presets.exact(tmp_path / "p.exr")
