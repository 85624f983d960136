"""Hairs wholly behind the skin left out of the camera's ribbon pass (hairpass.render.holdout): the
picture is the same bit for bit, and what the bound leaves out, drawn alone through the renderer's own
per-pixel holdout, makes no fragment at all (the bound is conservative; what it keeps does make some)."""

import numpy as np
import pytest

from hairpass.model import Hairs, Mesh
from hairpass.render import frame as frame_mod
from hairpass.render import holdout, oit, render_frame
from hairpass.render.camera import make_view
from hairpass.render.ribbons import footprint

from test_render import FLAT_SHADING, make_scene
from test_shadow_cull import fur
from test_shadow_skin import sphere

RES = (240, 180)


def scene(rasteriser="compute", **render):
    return make_scene(res=RES, skin=True, shading=FLAT_SHADING, render={"rasteriser": rasteriser, **render})


@pytest.fixture(scope="module")
def geometry():
    return fur(n=2500, seed=7), sphere()


def without_cull(monkeypatch):
    monkeypatch.setattr(frame_mod, "behind_skin", lambda p, depth: None)


@pytest.mark.parametrize("rasteriser", ["compute", "gl"])
def test_the_picture_is_the_same_without_the_hairs_behind_the_skin(gl, geometry, monkeypatch, rasteriser):
    hairs, skin = geometry
    monkeypatch.setattr(oit, "MIN_POOL", 1024)   # the pool as the estimate sizes it, not the floor of 64k
    st_cull, st_all = {}, {}
    culled = render_frame(scene(rasteriser), ctx=gl, hairs=hairs, skin=skin, stats=st_cull)
    with monkeypatch.context() as m:
        without_cull(m)
        every = render_frame(scene(rasteriser), ctx=gl, hairs=hairs, skin=skin, stats=st_all)
    assert st_all["held_out"] == 0
    assert st_cull["held_out"] > 0.2 * len(hairs)   # much of the far side of the sphere, from the camera
    assert st_cull["fragments"] == st_all["fragments"]
    # the pool is made for the hairs left (each page is touched as it is made), and they fit it
    assert st_cull["capacity"] < st_all["capacity"] and st_cull["tiles_redone"] == 0
    for k in every.layers:
        np.testing.assert_array_equal(culled.layers[k], every.layers[k], err_msg=k)


def hidden_of(gl, hairs, skin, monkeypatch):
    """The hairs the bound leaves out, found as the renderer finds them (on its own skin depth)."""
    seen = {}
    real = frame_mod.behind_skin

    def spy(p, depth):
        seen["hide"] = real(p, depth)
        return seen["hide"]
    monkeypatch.setattr(frame_mod, "behind_skin", spy)
    render_frame(scene(), ctx=gl, hairs=hairs, skin=skin)
    monkeypatch.setattr(frame_mod, "behind_skin", real)
    return seen["hide"]


def test_the_hairs_left_out_drawn_alone_leave_no_fragment(gl, geometry, monkeypatch):
    hairs, skin = geometry
    hide = hidden_of(gl, hairs, skin, monkeypatch)
    assert 0 < hide.sum() < len(hide)
    without_cull(monkeypatch)
    for sel, none in ((hide, True), (~hide, False)):
        part = Hairs.from_arrays(hairs.P[sel], width=hairs.width[sel], opacity=hairs.opacity[sel])
        st = {}
        render_frame(scene(), ctx=gl, hairs=part, skin=skin, stats=st)
        assert (st["fragments"] == 0) == none


def wall(top=3.0):
    """A square facing the camera at z = 0, filling the picture (up to y = ``top``): the skin's depth is
    the same everywhere it is, so the bound's max over a hair's bounds is exactly the depth there."""
    P = np.array([[-3, -3, 0], [3, -3, 0], [3, top, 0], [-3, top, 0]], np.float32)
    return Mesh(P=P, N=np.tile(np.float32([0, 0, 1]), (4, 1)), triangles=np.array([[0, 1, 2], [0, 2, 3]], np.int32),
                uv=np.zeros((2, 3, 2), np.float32))


def line(z0, z1, width, y=0.05):
    P = np.array([[[-0.1, y, z0], [-0.03, y, z0 + (z1 - z0) / 3], [0.03, y, z0 + 2 * (z1 - z0) / 3],
                   [0.1, y, z1]]], np.float32)
    return Hairs.from_arrays(P, width=[width, width])


@pytest.mark.parametrize("z0, z1, width, hidden", [
    (-0.004, -0.004, 0.02, False),   # behind the wall by less than the depth bias moves it (0.5 x 0.02)
    (-0.0003, -0.01, 0.002, False),  # its near end (and only that) within its bias of the wall (0.5 x 0.002)
    (-0.1, -0.1, 0.002, True),       # wholly behind
    (-0.02, -0.4, 0.004, True),
])
def test_behind_a_wall_by_more_than_the_depth_bias_and_only_then(gl, z0, z1, width, hidden):
    st = {}
    render_frame(scene(depth_bias=0.5), ctx=gl, hairs=line(z0, z1, width), skin=wall(), stats=st)
    assert st["held_out"] == int(hidden)
    assert (st["fragments"] == 0) == hidden


def test_no_skin_or_no_depth_leaves_nothing_out():
    hairs = fur(n=200, seed=3)
    view = make_view(scene().camera)
    bounds, _ = footprint(hairs, view, 1.0)
    empty = np.ones(RES[::-1], np.float32)   # cleared: no skin anywhere
    assert not holdout.hidden(hairs.P, hairs.width, bounds, view, empty, 0.5, 1.0).any()
    near = np.zeros(RES[::-1], np.float32)   # the skin at the near plane everywhere: everything behind it
    assert holdout.hidden(hairs.P, hairs.width, bounds, view, near, 0.5, 1.0).all()


@pytest.mark.parametrize("y, hidden", [(0.15, False), (-0.6, True)])
def test_only_the_skin_where_the_hair_is_counts(gl, y, hidden):
    """A wall over the lower half of the picture only: the hair behind it there is left out, the same
    hair above it (where there is no skin) is drawn — the skin's depth read the right way up."""
    st = {}
    render_frame(scene(), ctx=gl, hairs=line(-0.1, -0.1, 0.002, y), skin=wall(top=0.0), stats=st)
    assert st["held_out"] == int(hidden)
    assert (st["fragments"] == 0) == hidden
