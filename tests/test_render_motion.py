"""The motion layer (pixels to the next frame, x right, y up: what Nuke's VectorBlur reads) and true
motion blur ([render] motion_samples) on a moving shot: the same hairs on neighbouring frames."""

from dataclasses import replace

import numpy as np
import pytest

from hairpass import scene as scene_mod
from hairpass.errors import InputError
from hairpass.model import Hairs, Mesh
from hairpass.render import render_frame
from hairpass.render.camera import make_view
from hairpass.scene import Skin

RES = (96, 64)


def make_scene(**render):
    return scene_mod.from_dict({
        "camera": {"position": [0.0, 0.0, 4.0], "look_at": [0.0, 0.0, 0.0], "fov": 30.0, "resolution": list(RES)},
        "light": [{"name": "key", "direction": [0.2, -0.3, -1.0], "shadow": "none"}],
        "hair": [{"name": "tuft", "curves": ["t.hair"]}, {"name": "whisker", "curves": ["w.hair"]}],
        "render": render})


def px_world(sc) -> float:
    """One pixel at the origin's distance, world units."""
    return 4.0 / make_view(sc.camera).focal_px


def straight(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return [a + (b - a) * k / 3 for k in range(4)]


def shot(sc, last=None):
    """A loader: frame f's two groups — a tuft of five crossing hairs moving right and up, a whisker
    turning about its root — the same hairs on every frame; no frames after ``last``."""
    px = px_world(sc)

    def load(scene, frame):
        if last is not None and frame > last:
            raise InputError(f"no such file for frame {frame}")
        t = float(frame or 0)
        c = np.array([-0.6 + 3.0 * px * t, -0.2 + 1.5 * px * t, 0.1 * t * px])
        tuft = [straight(c + [-0.15, -0.15 + 0.06 * k, 0.0], c + [0.15, 0.15 - 0.06 * k, 0.0]) for k in range(5)]
        a = np.radians(10.0 + 4.0 * t)
        root = np.array([0.3, 0.0, 0.0])
        whisker = [straight(root, root + 0.7 * np.array([np.cos(a), np.sin(a), 0.0]))]
        mk = lambda P, w: Hairs.from_arrays(np.array(P, np.float32), width=[w, w], opacity=[1.0, 1.0])
        return [mk(tuft, 0.03), mk(whisker, 0.05)]
    return load


def centroid(A, mask):
    """Coverage-weighted centre, (x, y) pixels with y up (row 0 the top)."""
    rows, cols = np.nonzero(mask)
    w = A[rows, cols]
    H = A.shape[0]
    return np.array([(w * (cols + 0.5)).sum(), (w * (H - rows - 0.5)).sum()]) / w.sum()


def test_the_motion_layer_moves_each_feature_to_where_it_is_next_frame(gl):
    sc = make_scene(layers=["motion"])
    load = shot(sc)
    now, nxt = (render_frame(sc, f, gl, loader=load) for f in (1, 2))
    A0, A1 = now.layers[""][..., 3], nxt.layers[""][..., 3]
    m = now.layers["motion"]
    assert m.shape == RES[::-1] + (2,)
    cols = np.arange(RES[0])[None, :]
    for name, side in (("tuft", cols < 45), ("whisker", cols >= 50)):
        here, there = (A0 > 0.02) & side, (A1 > 0.02) & side
        moved = centroid(A0, here) + (A0[here][:, None] * m[here]).sum(0) / A0[here].sum()
        err = np.abs(moved - centroid(A1, there)).max()
        assert err < 0.25, (name, moved, centroid(A1, there), err)
    tuft = (A0 > 0.02) & (cols < 45)
    mean = (A0[tuft][:, None] * m[tuft]).sum(0) / A0[tuft].sum()
    assert mean[0] == pytest.approx(3.0, abs=0.1) and mean[1] == pytest.approx(1.5, abs=0.1)   # x right, y up
    assert np.all(m[A0 == 0] == 0)                                   # no hair, no motion


def test_the_last_frame_carries_the_step_from_the_one_before(gl):
    sc = make_scene(layers=["motion"])
    a = render_frame(sc, 2, gl, loader=shot(sc)).layers["motion"]
    b = render_frame(sc, 2, gl, loader=shot(sc, last=2)).layers["motion"]
    tuft = np.zeros(a.shape[:2], bool)
    tuft[:, :45] = True
    assert np.abs(a - b)[tuft].max() < 1e-3   # constant velocity: the backward step is the forward one
    still = render_frame(sc, None, gl, loader=shot(sc)).layers["motion"]
    assert np.all(still == 0)


def test_hair_counts_that_change_between_frames_are_an_error(gl):
    sc = make_scene(layers=["motion"])
    load = shot(sc)
    fewer = lambda scene, f: [h.take(slice(0, 3 if f == 2 else None)) for h in load(scene, f)]
    with pytest.raises(InputError, match="differs in count"):
        render_frame(sc, 1, gl, loader=fewer)


def skin_quad(x0):
    P = np.array([[x0, -2, -0.5], [x0 + 3, -2, -0.5], [x0 + 3, 2, -0.5], [x0, 2, -0.5]], np.float32)
    tri = np.array([[0, 1, 2], [0, 2, 3]], np.int32)
    return Mesh(P, np.tile(np.float32([0, 0, 1]), (4, 1)), tri, np.zeros((2, 3, 2), np.float32)).validate()


def test_motion_blur_spreads_a_moving_hair_over_its_path_and_keeps_its_coverage(gl, monkeypatch):
    n = 8.0   # pixels a frame
    sc = replace(make_scene(motion_samples=16, shutter=[0.0, 1.0]), skin=Skin(obj="skin.####.obj"))
    px = px_world(sc)
    vertical = lambda f: [Hairs.from_arrays(np.array([straight([-0.2 + n * px * f, -0.5, 0.0],
                                                               [-0.2 + n * px * f, 0.5, 0.0])], np.float32),
                                            width=[0.02, 0.02], opacity=[1.0, 1.0]), Hairs.empty()]
    load = lambda scene, f: vertical(f)
    skins = {f: skin_quad(0.6 + n * px * f * 1.25) for f in range(1, 4)}   # the skin moves 10 px a frame
    from hairpass.render import sources
    monkeypatch.setattr(sources, "load_skin", lambda scene, f=None: skins[f])
    still = render_frame(replace(sc, render=replace(sc.render, motion_samples=1)), 2, gl, loader=load)
    blur = render_frame(sc, 2, gl, loader=load)
    a0, a1 = (img.layers[""][..., 3].sum(0) for img in (still, blur))   # coverage per column
    assert a1.sum() == pytest.approx(a0.sum(), rel=0.01)               # the total kept
    x = np.arange(RES[0]) + 0.5
    mean = lambda a: (a * x).sum() / a.sum()
    std = lambda a: np.sqrt((a * (x - mean(a)) ** 2).sum() / a.sum())
    assert mean(a1) - mean(a0) == pytest.approx(n / 2, abs=0.3)        # from the frame to the next
    assert std(a1) == pytest.approx(np.sqrt(std(a0) ** 2 + n * n / 12), rel=0.1)   # spread evenly over n
    span = np.nonzero(a1 > 0.02 * a1.max())[0]
    assert span[-1] - span[0] + 1 == pytest.approx(n + (a0 > 0.02 * a0.max()).sum(), abs=2)
    # the skin moved too: its edge spread over its 10 pixels
    edge0, edge1 = (img.layers["skin"][..., 3][RES[1] // 2] for img in (still, blur))
    ramp = lambda e: int(((e > 0.02) & (e < 0.98)).sum())
    assert ramp(edge0) <= 2 and ramp(edge1) == pytest.approx(10, abs=2)
    assert blur.meta["motionSamples"] == 16


def test_the_skin_moves_in_the_motion_layer_and_blends_with_the_hair_by_coverage(gl, monkeypatch):
    """The skin's motion where it shows: a plane parallel to the image at distance 4.5 moved by
    ΔX world units a frame moves f·ΔX/4.5 pixels (f the focal length in pixels); where hair covers a
    part A of the pixel, the layer is A·hair + (1 − A)·skin; a still, 0; the last frame, the step before."""
    n = 8.0
    sc = replace(make_scene(layers=["motion"]), skin=Skin(obj="skin.####.obj"))
    px = px_world(sc)
    vertical = lambda f: [Hairs.from_arrays(np.array([straight([-0.2 + n * px * f, -0.5, 0.0],
                                                               [-0.2 + n * px * f, 0.5, 0.0])], np.float32),
                                            width=[0.05, 0.05], opacity=[1.0, 1.0]), Hairs.empty()]
    load = lambda scene, f: vertical(f)
    dX = 10.0 * px                                        # world units a frame, the plane at z = -0.5
    skins = {f: skin_quad(-1.5 + dX * f) for f in range(1, 4)}
    from hairpass.render import sources
    monkeypatch.setattr(sources, "load_skin", lambda scene, f=None: skins[f] if f in skins else
                        (_ for _ in ()).throw(InputError(f"no skin for frame {f}")))
    img = render_frame(sc, 2, gl, loader=load)
    m, A, skin_a = img.layers["motion"], img.layers[""][..., 3], img.layers["skin"][..., 3]
    expect = make_view(sc.camera).focal_px * dX / 4.5   # ~8.9 px: farther than the hair, less than 10
    only_skin = (A == 0) & (skin_a > 0.999)
    assert only_skin.sum() > 500
    assert np.abs(m[only_skin][:, 0] - expect).max() < 1e-3 and np.abs(m[only_skin][:, 1]).max() < 1e-3
    hair_px = n                                        # the hair, at the origin's distance
    part = (A > 0.05) & (skin_a > 0.999)
    assert part.sum() >= 40 and A[part].max() > 0.7    # the hair's pixels, 1.5 px wide over 2 columns
    blend = A[part] * hair_px + (1 - A[part]) * expect
    assert np.abs(m[part][:, 0] - blend).max() < 0.05
    assert np.all(m[(A == 0) & (skin_a == 0)] == 0)    # nothing there, no motion
    last = render_frame(sc, 3, gl, loader=load).layers   # no skin for frame 4: the step before
    there = (last[""][..., 3] == 0) & (last["skin"][..., 3] > 0.999)
    assert there.sum() > 500 and np.abs(last["motion"][there][:, 0] - expect).max() < 1e-3
    blurred = render_frame(replace(sc, render=replace(sc.render, motion_samples=4)), 2, gl, loader=load).layers
    inside = (blurred[""][..., 3] == 0) & (blurred["skin"][..., 3] > 0.999)   # motion blur: the same velocity
    assert inside.sum() > 500 and np.abs(blurred["motion"][inside][:, 0] - expect).max() < 1e-3
    monkeypatch.setattr(sources, "load_skin", lambda scene, f=None: skins[2])   # a still: no neighbours
    still = render_frame(sc, None, gl, loader=lambda scene, f: vertical(2)).layers["motion"]
    assert np.all(still == 0)


def test_a_skin_whose_mesh_changes_between_frames_is_an_error_for_the_motion_layer(gl, monkeypatch):
    sc = replace(make_scene(layers=["motion"]), skin=Skin(obj="skin.####.obj"))
    quad = skin_quad(-1.5)
    tri = Mesh(quad.P[:3], quad.N[:3], quad.triangles[:1], quad.uv[:1]).validate()
    from hairpass.render import sources
    monkeypatch.setattr(sources, "load_skin", lambda scene, f=None: quad if f == 1 else tri)
    with pytest.raises(InputError, match="skin of frames 1 and 2 differs"):
        render_frame(sc, 1, gl, loader=shot(sc))
