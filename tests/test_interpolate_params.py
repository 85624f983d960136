"""Parameter-space interpolation (thesis §5.4, Fig. 5.2): hairs grown from interpolated groom parameters
and their own randomness, against the control-point mode."""

import dataclasses

import numpy as np
import pytest
from scipy import stats
from test_groom_helpers import bumpy, grid, moved, rotation

from hairpass import controlfile
from hairpass.errors import InputError
from hairpass.groom import groom, grow
from hairpass.random import f_r
from hairpass.interpolate import InterpolateOptions, counts, interpolate, params, reference, sampling, synthetic
from hairpass.model import Mesh

CENTRE = 4       # the middle vertex of a 3 x 3 grid
LENGTH = 0.1
PARAMS = InterpolateOptions(params=True)


def hair_bary(ch, seed=0):
    """(corner points (H, 3), bary (H, 3)) of every interpolated hair, in interpolate's order."""
    tri, k = sampling.hair_index(counts(ch, seed))
    a, b, c, _, _ = reference.barycentric(sampling.pack(ch).fid[tri], seed, k)
    return ch.triangles[tri], np.stack([a, b, c], axis=1), tri, k


def regrow(ch, bend):
    """The control hairs as the groom would have made them had each point's bend draw given ``bend``."""
    p = ch.params
    local = grow(p["length"], bend, p["bend_rolloff"], p["twist"], p["twist_rolloff"], p["orientation"],
                 direction=p["direction"], bend_direction=p["bend_direction"])
    cvs = ch.cvs[:, :1] + np.einsum("nkj,nji->nki", local, p["frame"].reshape(-1, 3, 3))
    return dataclasses.replace(ch, cvs=cvs.astype(np.float32), params={**p, "bend": bend.astype(np.float32)})


@pytest.fixture(scope="module")
def fig52(tmp_path_factory):
    """Fig. 5.2 on a patch: every point's bend is bend_value × (1 − f_r × 1) (bend_random = 1); the
    centre control hair's draw gave it its full bend, every neighbour's draw none (straight)."""
    strength = np.full(9, 0.6, np.float32)
    strength[CENTRE] = 1.0
    f = tmp_path_factory.mktemp("fig52") / "bend.npy"
    np.save(f, strength)
    g = {"density": 6000.0, "save_params": True, "length": LENGTH, "length_random": 0.0,
         "bend": {"value": 1.0, "file": str(f)}, "bend_random": 1.0, "bend_rolloff": 0.0, "twist": 0.0,
         "orientation_random": 0.0, "comb_strength": 0.0, "comb_normals": False, "comb_direction": [1.0, 0, 0]}
    ch = groom(grid(3), {"groom": g, "guard": {"density": 0.0}})
    assert np.allclose(ch.params["bend_value"], strength[ch.vertex])
    ch = regrow(ch, np.where(ch.vertex == CENTRE, 1.0, 0.0))
    return ch, strength


def lateral(h):
    """Sideways reach of each hair's tip from its root, over the length (the grid's normal is +y)."""
    d = h.P[:, 3] - h.P[:, 0]
    return np.hypot(d[:, 0], d[:, 2]) / LENGTH


def bend_of(lat):
    """Invert lateral(bend) of the groom's grow (circular arc, roll-off 0) on [0, 1]."""
    b = np.linspace(0, 1, 4001)
    tip = grow(np.ones_like(b), b)[:, 3]
    return np.interp(lat, np.hypot(tip[:, 0], tip[:, 1]), b)


def test_fig_5_2_control_points_bend_neighbours_params_do_not(fig52):
    ch, strength = fig52
    corners, bary, tri, k = hair_bary(ch)
    w_c = (bary * (ch.vertex[corners] == CENTRE)).sum(1)    # barycentric weight of the bent control hair
    near = w_c > 0
    assert near.sum() > 3000

    # control-point mode (the thesis): the tip's reach is the centre hair's times its weight, exactly
    cv = interpolate(ch)
    lat_c = lateral(dataclasses.replace(cv, P=ch.cvs[ch.vertex == CENTRE]))[0]
    assert lat_c > 0.5
    assert np.allclose(lateral(cv), w_c * lat_c, atol=2e-5)

    # parameter-space mode: each hair's bend is its own draw times the interpolated strength
    pm = interpolate(ch, PARAMS)
    b = bend_of(lateral(pm))
    S = (bary * strength[ch.vertex[corners]]).sum(1)                # interpolated bend strength
    r = params.draws(sampling.pack(ch).fid[tri], 0, k)[1]
    assert np.allclose(b, S * (1 - r), atol=2e-4)
    u = b[near] / S[near]                                     # the draw's share: 1 − r
    n = len(u)
    # the same distribution as the groom's own bend randomness (bend × (1 − f_r × bend_random))
    groom_u = 1 - f_r(np.arange(20000), 1, "bend")
    assert stats.ks_2samp(u, groom_u).pvalue > 1e-3
    assert abs(u.mean() - 0.5) < 4 * np.sqrt(1 / 12 / n)     # mean bend = interpolated strength × (1 − R/2)
    assert abs(np.corrcoef(u, w_c[near])[0, 1]) < 0.1          # no trace of the centre hair's draw
    # hairs at (nearly) the same weight: bends as different as two random draws, not the same bend
    order = np.argsort(w_c[near])
    lat_cv, lat_pm = lateral(cv)[near][order], b[near][order]
    assert np.corrcoef(lat_cv[0:-1:2], lat_cv[1::2])[0, 1] > 0.99
    assert abs(np.corrcoef(lat_pm[0:-1:2], lat_pm[1::2])[0, 1]) < 0.1
    band = (w_c[near] > 0.45) & (w_c[near] < 0.55)
    assert b[near][band].std() > 0.15         # the spread of a uniform draw × S ≈ 0.8 (0.23)...
    assert lateral(cv)[near][band].std() < 0.05 * lat_c   # ...where interpolated CVs have almost none
    # the roots and every other attribute are the control-point mode's
    assert np.array_equal(pm.P[:, 0], cv.P[:, 0])
    for name in ("width", "colour", "opacity", "surface_normal", "surface_uv", "triangle_id", "rand"):
        assert np.array_equal(getattr(pm, name), getattr(cv, name)), name


ZERO_RANDOM = {"save_params": True, "density": 4000.0, "bend": 0.9, "bend_rolloff": 2.0, "twist": 0.3,
               "twist_rolloff": 1.0, "orientation": 30.0, "length_random": 0.0, "bend_random": 0.0,
               "twist_random": 0.0, "orientation_random": 0.0,
               "comb_direction": [1.0, 0.0, 0.3]}  # a comb that is nowhere along the normal: a smooth groom


@pytest.fixture(scope="module")
def combed():
    """A bumpy skin, combed (animated normals + comb vector), bent, twisted, oriented; no randomness."""
    return groom(bumpy(), {"groom": ZERO_RANDOM, "guard": {"density": 0.0}})


def test_zero_randomness_reproduces_the_control_hairs_at_their_roots(combed):
    ch = combed
    tb = params.table(ch)
    T = ch.n_triangles
    r = params.draws(sampling.pack(ch).fid, 0, np.arange(T, dtype=np.uint32))  # any draws: no randomness
    L = np.linalg.norm(ch.cvs[:, 3] - ch.cvs[:, 0], axis=1).min()
    for j in range(3):
        at = ch.triangles[:, j]
        bary = np.zeros((T, 3), np.float32)
        bary[:, j] = 1
        P = params.grow_hairs(tb, ch.cvs[at, 0], ch.triangles, bary, r)
        assert np.abs(P - ch.cvs[at]).max() < 1e-5 * L
    # through interpolate: on a smooth groom the modes differ by at most 0.1 (1 − max w) of a length
    # (measured: 0.057), so they meet at the control roots
    corners, bary, _, _ = hair_bary(ch)
    pm, cv = interpolate(ch, PARAMS), interpolate(ch)
    err = np.abs(pm.P - cv.P).max(axis=(1, 2)) / L
    assert np.all(err <= 0.1 * (1 - bary.max(1)) + 1e-5)


def test_randomness_makes_each_hair_its_own_at_a_control_root():
    """With randomness, a hair at a control root draws its own length, not the control hair's."""
    ch = groom(bumpy(), {"groom": {**ZERO_RANDOM, "length_random": 0.5}, "guard": {"density": 0.0}})
    tb = params.table(ch)
    T = ch.n_triangles
    bary = np.tile(np.float32([1, 0, 0]), (T, 1))
    r = params.draws(sampling.pack(ch).fid, 0, np.arange(T, dtype=np.uint32))
    q = params.hair_params(tb, ch.triangles, bary, r)
    lmax = ch.params["length_value"][ch.triangles[:, 0]]
    assert np.allclose(q["length"], lmax * (1 - 0.5 * r[0]), rtol=1e-6)
    assert not np.allclose(q["length"], ch.params["length"][ch.triangles[:, 0]], rtol=1e-2)


def test_deterministic_backends_blocks_and_files(combed, tmp_path):
    ch = groom(bumpy(), {"groom": {"save_params": True, "density": 3000.0}, "guard": {"density": 0.0}})
    a = interpolate(ch, PARAMS)
    for o in (PARAMS, dataclasses.replace(PARAMS, block=97)):
        b = interpolate(ch, o)
        assert np.array_equal(a.P, b.P) and np.array_equal(a.rand, b.rand)
    ref = dataclasses.replace(PARAMS, backend="numpy")   # the groom's own grow
    c = interpolate(ch, ref)
    assert np.array_equal(c.P, interpolate(ch, dataclasses.replace(ref, block=97)).P)
    L = np.linalg.norm(c.P[:, 3] - c.P[:, 0], axis=1)
    assert np.abs(a.P - c.P).max(axis=(1, 2)).max() < 2e-6 * L.max()
    assert np.array_equal(a.P[:, 0], c.P[:, 0]) and np.array_equal(a.rand, c.rand)
    for name in ("ch.xml", "ch.hpc"):  # the groom parameters survive both control-file forms
        controlfile.write(tmp_path / name, ch)
        assert np.array_equal(interpolate(controlfile.read(tmp_path / name), PARAMS).P, a.P), name


def test_frames_same_hairs_rigid_motion_moves_them_rigidly():
    rest = bumpy()
    R, t = rotation([1, 2, 0.5], 50), np.array([0.3, -1.0, 2.0])
    g = {"groom": {"save_params": True, "density": 3000.0}, "guard": {"density": 0.0}}
    h0 = interpolate(groom(rest, g), PARAMS)
    h1 = interpolate(groom(rest, g, moved(rest, R, t)), PARAMS)
    # a deformed frame: same counts and barycentrics (surface uv), hairs grown in the new frames
    P = rest.P.copy()
    P[:, 1] += 0.15 * P[:, 0] ** 2
    from hairpass.obj import vertex_normals
    bent = Mesh(P=P, N=vertex_normals(P, rest.triangles), triangles=rest.triangles, uv=rest.uv, face=rest.face)
    h2 = interpolate(groom(rest, g, bent), PARAMS)
    for h in (h1, h2):
        assert len(h) == len(h0)
        assert np.array_equal(h.surface_uv, h0.surface_uv) and np.array_equal(h.rand, h0.rand)
    assert np.abs(h1.P - (h0.P.astype(np.float64) @ R.T + t)).max() < 2e-5
    assert np.abs(h2.P - h0.P).max() > 0.01


def test_missing_parameters_bound_and_guard(combed):
    with pytest.raises(InputError, match="save_params = true"):
        interpolate(synthetic.from_mesh(*synthetic.icosphere(0), density=50.0), PARAMS)
    ch = groom(bumpy(), {"groom": {"save_params": True, "density": 3000.0, "twist": 1.5, "bend": 1.5,
                                   "orientation_random": 180.0}})
    assert ch.guard is not None and len(ch.guard)
    h = interpolate(ch, PARAMS)
    assert np.array_equal(h.P[-len(ch.guard):], ch.guard.P)
    b = params.bound(ch)
    assert np.all(h.P >= b[0]) and np.all(h.P <= b[1])


def test_grow_jit_is_the_groom_grow_over_its_whole_range():
    rng = np.random.default_rng(5)
    n = 4000
    L = rng.uniform(0.01, 0.2, n)
    args = (L, rng.uniform(-2, 2, n), rng.uniform(0, 20, n), rng.uniform(-4, 4, n), rng.uniform(0, 20, n),
            rng.uniform(-360, 360, n))
    d, bd = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    bd[:50] = 2 * d[:50]                   # bend along the growth: the fallback perpendicular
    bd[50:100] = 0
    err = np.abs(params.grow_jit(*args, d, bd) - grow(*args, direction=d, bend_direction=bd)).max(axis=(1, 2)) / L
    assert err.max() < 2e-5 and np.median(err) < 1e-6


def test_cli_params(combed, tmp_path):
    from conftest import run_cli

    controlfile.write(tmp_path / "ch.xml", combed)
    code, _, err = run_cli("interpolate", tmp_path / "ch.xml", "-o", tmp_path / "h.npz", "--params")
    assert code == 0, err
    from hairpass.interpolate.cli import read_npz
    assert np.array_equal(read_npz(tmp_path / "h.npz").P, interpolate(combed, PARAMS).P)
    plain = synthetic.from_mesh(*synthetic.icosphere(0), density=50.0)
    controlfile.write(tmp_path / "plain.xml", plain)
    code, _, err = run_cli("interpolate", tmp_path / "plain.xml", "-o", tmp_path / "p.npz", "--params")
    assert code != 0 and "save_params" in err and "Traceback" not in err


def test_scene_hair_params_in_rib_and_renderer(combed, tmp_path):
    """``[hair] params = true``: `hairpass rib` asks gerrycurl for --params with a bound holding the
    grown hairs; the renderer's hairs and the cache archive are the parameter-space hairs."""
    import re

    from conftest import run_cli

    from hairpass import rib, scene
    from hairpass.render.sources import load_hairs

    controlfile.write(tmp_path / "ch.xml", combed)
    (tmp_path / "scene.toml").write_text('[camera]\nposition = [0.5, 0.5, 3.0]\nresolution = [64, 48]\n'
                                         '[[light]]\nname = "key"\n[hair]\ncontrol = "ch.xml"\nparams = true\n')
    code, _, err = run_cli("rib", tmp_path / "scene.toml", "-o", tmp_path / "s.rib")
    assert code == 0, err
    m = re.search(r'"ch\.xml --no-guard --params"\] \[([^\]]*)\]', (tmp_path / "s.rib").read_text())
    assert m
    b = np.array(m.group(1).split(), float).reshape(3, 2).T
    h = interpolate(combed, PARAMS)
    assert np.all(h.P >= b[0] - 1e-6) and np.all(h.P <= b[1] + 1e-6)
    assert np.array_equal(load_hairs(scene.load(tmp_path / "scene.toml")).P, h.P)
    code, _, err = run_cli("rib", tmp_path / "scene.toml", "-o", tmp_path / "c.rib", "--cache")
    assert code == 0, err
    assert np.array_equal(rib.read_curves(tmp_path / "c.hair.rib").P, h.P)
