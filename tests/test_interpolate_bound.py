"""RunProgram's bound (RenderMan's procedural box) holds every hair of every interpolation mode,
widths included: ``interpolate.bound(ch, options)``, what ``hairpass rib`` writes beside RunProgram."""

import dataclasses

import numpy as np
import pytest
from test_groom_helpers import bumpy

from hairpass.groom import groom
from hairpass.interpolate import InterpolateOptions, bound, interpolate, synthetic
from hairpass.scene import Camera


def dome():
    """A coarse cap of the unit sphere with short hair: its smooth roots bulge above every corner."""
    ring = lambda polar, n, turn: [(np.sin(polar) * np.cos(a), np.cos(polar), np.sin(polar) * np.sin(a))
                                   for a in np.radians(turn + 360.0 * np.arange(n) / n)]
    P = np.array(ring(np.radians(35), 3, 0) + ring(np.radians(75), 6, 0))
    F = [[0, 2, 1], [0, 1, 4], [0, 4, 3], [1, 2, 6], [1, 6, 5], [1, 5, 4], [2, 0, 8], [2, 8, 7],
         [2, 7, 6], [0, 3, 8]]
    return synthetic.from_mesh(P, F, density=3000.0, length=0.005, bend=0.3)


def outside(hairs, box) -> int:
    """Hairs reaching out of the box: a control point ± half its widest width (the ribbon's reach;
    the Bezier curve lies in its control points' hull)."""
    r = 0.5 * hairs.width.max(axis=1)[:, None, None]
    return int(np.any((hairs.P - r < box[0]) | (hairs.P + r > box[1]), axis=(1, 2)).sum())


CAMERA = Camera(np.array([0.0, 3.0, 0.0]), np.zeros(3), np.array([0.0, 0.0, 1.0]), 30.0, (64, 64))
MODES = {
    "plain": {},
    "pn": {"smooth_roots": "pn"},
    "phong": {"smooth_roots": "phong", "phong_alpha": 1.0},
    "clump": {"clump": 1.0, "clump_noise": 0.0, "clump_size": 0.05},
    "lod": {"lod_fraction": 0.05},
    "lod camera": {"lod_hairs_per_pixel": 0.02, "lod_camera": CAMERA},
    "lod detail": {"lod_hairs_per_pixel": 1.0, "lod_detail": 400.0},
    "all": {"smooth_roots": "pn", "clump": 0.8, "clump_size": 0.05, "lod_fraction": 0.3},
}


@pytest.mark.parametrize("mode", sorted(MODES))
def test_bound_holds_every_hair_of_every_mode(mode):
    ch = dome()
    o = InterpolateOptions(**MODES[mode])
    h = interpolate(ch, o)
    assert len(h) > 100
    assert outside(h, bound(ch, o)) == 0
    if mode not in ("plain", "clump"):   # what the control file's own bound missed: the roots moved, the widths widened
        assert outside(h, ch.bound()) > 0
    else:
        assert outside(h, ch.bound()) == 0
    if mode == "plain":   # and it is no looser than it needs to be where nothing moves the hair
        assert np.allclose(bound(ch, o), ch.bound(), atol=1e-5)


@pytest.fixture(scope="module")
def grown():
    return groom(bumpy(), {"groom": {"save_params": True, "density": 3000.0, "twist": 1.5, "bend": 1.5,
                                     "orientation_random": 180.0, "length": 0.05}})


@pytest.mark.parametrize("mode", ["params", "params pn", "params lod clump"])
def test_bound_holds_every_hair_grown_in_parameter_space(grown, mode):
    extra = {"params": {}, "params pn": {"smooth_roots": "pn"},
             "params lod clump": {"lod_fraction": 0.1, "clump": 1.0, "clump_size": 0.1}}[mode]
    o = InterpolateOptions(params=True, **extra)
    h = interpolate(grown, o)
    assert len(h) > 100 and outside(h, bound(grown, o)) == 0
    assert outside(h, bound(grown, dataclasses.replace(o, guard=False))) <= len(grown.guard)


def test_bound_of_a_bare_file_and_of_guard_hairs_alone():
    ch = dome()
    empty = dataclasses.replace(ch, triangle_id=ch.triangle_id[:0], triangles=ch.triangles[:0],
                                density=ch.density[:0], rest_area=ch.rest_area[:0])
    assert np.array_equal(bound(empty), np.zeros((2, 3), np.float32))
