"""A rigid motion of the whole shot — skin, hair (groomed on the moved skin), camera and light moved
together — changes no pass beyond float noise (issue 13): the hair is lit with each pose's own normals,
the shadow maps' texel grid turns with the camera, and the shadow lookups filter over what a pixel
sees. And a camera move of a tenth of a pixel changes the total coverage by well under 0.5%."""

from dataclasses import replace

import numpy as np
import pytest

from hairpass import creature, groom as groom_mod
from hairpass import scene as scene_mod
from hairpass.interpolate import interpolate
from hairpass.model import Mesh
from hairpass.render import render_frame
from hairpass.scene import Skin

GROOM = {"groom": {"density": 9000.0, "length": 0.06, "root_width": 0.004, "tip_width": 0.001}}
R_AXIS, R_ANGLE, T = np.array([0.3, 1.0, -0.4]), 63.0, np.array([0.7, -1.2, 2.5])


def rotation(axis, degrees):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    t = np.radians(degrees)
    return np.eye(3) + np.sin(t) * K + (1 - np.cos(t)) * K @ K


def shot(rest, R=np.eye(3), t=np.zeros(3), res=(160, 120), eye=(1.5, 1.0, 1.9)):
    move = lambda p: R @ np.asarray(p, float) + t
    skin = Mesh(P=(rest.P.astype(np.float64) @ R.T + t).astype(np.float32),
                N=(rest.N.astype(np.float64) @ R.T).astype(np.float32), triangles=rest.triangles, uv=rest.uv,
                path="moved.obj")   # as an OBJ of the moved skin would be, its (combing) vn turned too
    hairs = interpolate(groom_mod.groom(rest, GROOM, skin))
    raw = {"camera": {"position": move(eye).tolist(), "look_at": move([0.1, 0.55, 0.0]).tolist(),
                      "up": (R @ [0.0, 1.0, 0.0]).tolist(), "fov": 34.0, "resolution": list(res)},
           "light": [{"name": "key", "type": "distant", "direction": (R @ [-0.5, -1.0, -0.35]).tolist(),
                      "shadow": "deep", "shadow_resolution": 512},
                     {"name": "rim", "type": "spot", "position": move([-2.0, 2.5, -1.5]).tolist(),
                      "direction": (R @ [2.0, -2.0, 1.5]).tolist(), "cone_angle": 50.0, "shadow": "deep",
                      "shadow_resolution": 512}]}
    sc = replace(scene_mod.from_dict(raw), skin=Skin(obj="in-memory", colour=(0.5, 0.4, 0.3)))
    return sc, hairs, skin


@pytest.fixture(scope="module")
def rest():
    return creature.pose(creature.make(resolution=40), 1)


def test_a_rigid_motion_of_the_whole_shot_changes_no_pass(gl_session, rest):
    R = rotation(R_AXIS, R_ANGLE)
    a = render_frame(*shot(rest)[:1], ctx=gl_session, hairs=shot(rest)[1], skin=shot(rest)[2])
    sc, hairs, skin = shot(rest, R, T)
    b = render_frame(sc, ctx=gl_session, hairs=hairs, skin=skin)
    A = a.layers[""][..., 3]
    assert A.mean() > 0.1 and (a.layers["skin"][..., 3] > 0).mean() > 0.2   # the shot sees hair and skin
    back = {"tangent": lambda x, A: x @ R, "normal": lambda x, A: x @ R,
            "position": lambda x, A: (x - A[..., None] * T) @ R}   # world-space layers, moved back
    changes = {}
    for name, la in a.layers.items():
        lb = b.layers[name]
        if name in back:
            lb = back[name](lb.astype(np.float64), b.layers[""][..., 3])
        changes[name] = float(np.abs(lb - la).mean() / max(np.abs(la).mean(), 1e-12))
    print({k: f"{v:.2e}" for k, v in changes.items()})
    for name, c in changes.items():
        assert c <= (0.01 if "shadow" in name else 0.002), f"{name} changed by {100 * c:.3f}% (mean relative)"


def test_a_tenth_of_a_pixel_camera_move_keeps_total_coverage(gl_session, rest):
    sc, hairs, skin = shot(rest)
    cam = sc.camera
    right = np.cross(cam.look_at - cam.position, cam.up)
    right /= np.linalg.norm(right)
    px = np.linalg.norm(cam.look_at - cam.position) * 2 * np.tan(np.radians(cam.fov) / 2) / cam.resolution[1]
    moved = replace(sc, camera=replace(cam, position=cam.position + 0.1 * px * right,
                                        look_at=cam.look_at + 0.1 * px * right))
    total = [float(render_frame(s, ctx=gl_session, hairs=hairs, skin=skin).layers[""][..., 3].sum())
             for s in (sc, moved)]
    assert abs(total[1] - total[0]) / total[0] < 0.005
