import numpy as np
import pytest
from test_groom_helpers import bumpy, grid, moved, rotation

from hairpass import obj
from hairpass.errors import InputError
from hairpass.groom import groom, grow, load_params, local_frames, rest_areas
from hairpass.random import f_r, lowbias32
from hairpass.model import Mesh

# a plain groom: straight hairs along the surface normal, no comb, no guard hairs
STRAIGHT = {"bend": 0.0, "bend_random": 0.0, "twist": 0.0, "orientation_random": 0.0, "comb_strength": 0.0,
            "comb_normals": False}


def plain(**kw):
    return {"groom": {**STRAIGHT, **kw}, "guard": {"density": 0.0}}


def hair_length(ch):
    return np.linalg.norm(ch.cvs[:, 3] - ch.cvs[:, 0], axis=1)


def test_rest_areas_are_the_cross_product_formula():
    m = bumpy()
    ch = groom(m, plain())
    for t, (a, b, c) in enumerate(m.triangles):
        P = m.P.astype(np.float64)
        want = 0.5 * np.linalg.norm(np.cross(P[b] - P[a], P[c] - P[a]))
        assert ch.rest_area[t] == pytest.approx(want, rel=1e-6)
    assert np.allclose(rest_areas(grid(5)), 0.5 * (1 / 4) ** 2)


def test_ids_areas_and_density_stay_the_same_on_every_frame():
    rest = bumpy()
    P = rest.P.copy()
    P[:, 1] *= 3.0  # a squash-and-stretch frame: areas change, the rest areas may not
    P[:, 0] += 0.1 * P[:, 2]
    pose = Mesh(P=P, N=obj.vertex_normals(P, rest.triangles), triangles=rest.triangles, uv=rest.uv,
                path="frame2.obj")
    a, b = groom(rest, plain()), groom(rest, plain(), pose)
    for f in ("triangle_id", "triangles", "rest_area", "density", "vertex", "uv"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
    assert np.array_equal(a.triangle_id, np.arange(len(rest.triangles)))
    assert np.allclose(b.cvs[:, 0], pose.P[b.vertex])  # roots on the frame's skin
    assert not np.allclose(a.cvs, b.cvs)
    # the shading normal is each frame's own: the posed mesh's geometric normal (table 5.1, DESIGN)
    assert np.allclose(b.normal, obj.vertex_normals(P, rest.triangles)[b.vertex], atol=1e-6)
    assert np.allclose(a.normal, obj.vertex_normals(rest.P, rest.triangles)[a.vertex], atol=1e-6)
    assert a.meta["normals"] == b.meta["normals"] == "posed"


def test_hash_is_lowbias32():
    def ref(x):  # Python ints, the published constants
        x ^= x >> 16; x = (x * 0x7FEB352D) & 0xFFFFFFFF; x ^= x >> 15  # noqa: E702
        x = (x * 0x846CA68B) & 0xFFFFFFFF; x ^= x >> 16  # noqa: E702
        return x
    xs = [0, 1, 2, 12345, 0xFFFFFFFF]
    assert lowbias32(np.array(xs, np.uint32)).tolist() == [ref(x) for x in xs]
    u = f_r(np.arange(100000), 3)
    assert u.min() >= 0 and u.max() < 1 and abs(u.mean() - 0.5) < 0.005
    assert np.array_equal(f_r(np.arange(10), 3), f_r(np.arange(10) + 1, 2))  # f_r(p + S): only the sum counts


def test_length_formula():
    m = grid(6)
    lmax, R, S = 0.08, 0.3, 5
    ch = groom(m, plain(length=lmax, length_random=R, seed=S))
    want = lmax - f_r(ch.vertex, S, "length") * R * lmax
    assert np.allclose(hair_length(ch), want, rtol=1e-5)
    assert hair_length(ch).min() >= lmax * (1 - R) - 1e-6
    # straight along the normal (+y), CVs at thirds
    d = ch.cvs - ch.cvs[:, :1]
    assert np.allclose(d[:, :, [0, 2]], 0, atol=1e-7)
    assert np.allclose(d[:, 1, 1], want / 3, rtol=1e-5) and np.allclose(d[:, 2, 1], 2 * want / 3, rtol=1e-5)
    # the same numbers on a rerun, other ones for another seed
    assert np.array_equal(groom(m, plain(length=lmax, length_random=R, seed=S)).cvs, ch.cvs)
    assert not np.allclose(hair_length(groom(m, plain(length=lmax, length_random=R, seed=S + 1))), want)


def test_checker_texture_gives_the_lengths_per_region(tmp_path):
    import skimage.io
    img = np.zeros((16, 16), np.uint8)
    img[:8, :8] = 255   # top-left of the image = u < 0.5, v > 0.5 (v = 0 is the bottom row)
    img[8:, 8:] = 255   # bottom-right = u > 0.5, v < 0.5
    skimage.io.imsave(tmp_path / "checker.png", img, check_contrast=False)
    m = grid(11)
    ch = groom(m, plain(length={"value": 0.1, "texture": str(tmp_path / "checker.png")}, length_random=0.0))
    u, v = ch.uv[:, 0], ch.uv[:, 1]
    inside = (np.abs(u - 0.5) > 0.07) & (np.abs(v - 0.5) > 0.07) & (u > 0.07) & (u < 0.93) & (v > 0.07) & (v < 0.93)
    white = (u < 0.5) == (v > 0.5)
    L = hair_length(ch)
    assert inside.sum() >= 16
    assert np.allclose(L[inside & white], 0.1, rtol=1e-5)
    assert np.allclose(L[inside & ~white], 0.0, atol=1e-7)


def test_painted_values_vertex_colours_and_value_file(tmp_path):
    m = grid(5, colours=True)  # colour = (x, z, 0.5)
    ch = groom(m, plain(length={"value": 0.1, "vertex_colour": True, "channel": "r"}, length_random=0.0))
    assert np.allclose(hair_length(ch), 0.1 * m.P[ch.vertex, 0], atol=1e-7)
    values = np.linspace(0, 1, len(m.P))
    (tmp_path / "len.txt").write_text("\n".join(map(str, values)))
    ch = groom(m, plain(length={"value": 0.1, "file": str(tmp_path / "len.txt")}, length_random=0.0))
    assert np.allclose(hair_length(ch), 0.1 * values[ch.vertex], atol=1e-7)
    (tmp_path / "short.txt").write_text("1\n2\n")
    with pytest.raises(InputError, match="one value .* per skin vertex"):
        groom(m, plain(length={"value": 0.1, "file": str(tmp_path / "short.txt")}))
    with pytest.raises(InputError, match="no vertex colours|has none"):
        groom(grid(3), plain(length={"value": 0.1, "vertex_colour": True}))


def test_density_map_black_means_none(tmp_path):
    m = grid(5, colours=True)
    ch = groom(m, plain(density={"value": 400.0, "vertex_colour": True, "channel": "r"}))
    # colour r = x: the triangles along x = 0 have a corner density 0, the mean of the corners' values
    x = m.P[m.triangles, 0].mean(axis=1)
    assert np.allclose(ch.density, 400.0 * x, rtol=1e-5)


def test_seam_points_share_their_vertex_hair():
    m = grid(5, seam=True)
    ch = groom(m, plain(length_random=0.3))
    assert ch.n_points > len(m.P)  # inner vertices have two UVs
    for v in np.unique(ch.vertex):
        same = ch.vertex == v
        assert (ch.cvs[same] == ch.cvs[same][0]).all()
    assert len(np.unique(ch.uv[ch.vertex == 12], axis=0)) == 2


def test_rigid_motion_moves_control_hairs_rigidly():
    rest = bumpy()
    R, t = rotation([0.3, 1.0, -0.2], 70.0), np.array([0.5, -2.0, 3.0])
    groomed = {"bend": 0.8, "twist": 0.3, "orientation_random": 90.0, "comb_strength": 0.5,
               "comb_direction": [1.0, 0.0, 0.3], "comb_normals": True}
    a = groom(rest, {"groom": groomed})
    b = groom(rest, {"groom": groomed}, moved(rest, R, t))
    assert np.allclose(b.cvs, a.cvs.astype(np.float64) @ R.T + t, atol=2e-6)
    assert np.allclose(b.guard.P, a.guard.P.astype(np.float64) @ R.T + t, atol=2e-6)
    # the shading normals are each pose's own: they turn with it
    assert np.allclose(b.normal, a.normal.astype(np.float64) @ R.T, atol=1e-5)
    assert np.allclose(b.guard.surface_normal, a.guard.surface_normal.astype(np.float64) @ R.T, atol=1e-5)


def test_hairs_follow_a_deforming_skin():
    rest = grid(6)
    P = rest.P.astype(np.float64)
    P[:, 1] = 0.3 * P[:, 0] ** 2  # bend the sheet
    pose = Mesh(P=P.astype(np.float32), N=obj.vertex_normals(P.astype(np.float32), rest.triangles),
                triangles=rest.triangles, uv=rest.uv, path="bent.obj")
    ch = groom(rest, plain(), pose)
    # straight hairs stand along the frame's normal, keep their length
    d = ch.cvs[:, 3] - ch.cvs[:, 0]
    n = pose.N[ch.vertex]
    assert np.allclose(d / np.linalg.norm(d, axis=1, keepdims=True), n, atol=1e-5)
    assert np.allclose(hair_length(ch), hair_length(groom(rest, plain())), rtol=1e-5)


def test_comb_from_the_animated_normals_keeps_shading_normals_uncombed():
    rest = grid(5)
    combed_dir = np.array([1.0, 1.0, 0.0]) / np.sqrt(2)
    pose = Mesh(P=rest.P, N=np.tile(combed_dir, (len(rest.P), 1)).astype(np.float32),
                triangles=rest.triangles, uv=rest.uv, path="combed.obj")
    ch = groom(rest, plain(comb_normals=True), pose)
    d = ch.cvs[:, 3] - ch.cvs[:, 0]
    assert np.allclose(d / np.linalg.norm(d, axis=1, keepdims=True), combed_dir, atol=1e-5)
    assert np.allclose(ch.normal, [0, 1, 0])


def test_comb_vector_leans_hair_toward_it():
    ch = groom(grid(5), plain(comb_direction=[1.0, 0.0, 0.0], comb_strength=0.5))
    d = ch.cvs[:, 3] - ch.cvs[:, 0]
    assert np.allclose(d / np.linalg.norm(d, axis=1, keepdims=True), np.array([1, 1, 0]) / np.sqrt(2), atol=1e-5)


def test_topology_mismatch_names_both_files(tmp_path):
    from conftest import run_cli
    a, b = grid(4), grid(5)
    obj.write(tmp_path / "rest.obj", a)
    obj.write(tmp_path / "frame.obj", b)
    with pytest.raises(InputError) as e:
        groom(obj.read(tmp_path / "rest.obj"), None, obj.read(tmp_path / "frame.obj"))
    assert "rest.obj" in str(e.value) and "frame.obj" in str(e.value) and "topology" in str(e.value)
    code, _, err = run_cli("groom", tmp_path / "rest.obj", "-o", tmp_path / "c.xml", "--frame", tmp_path / "frame.obj")
    assert code == 1 and "rest.obj" in err and "frame.obj" in err and not (tmp_path / "c.xml").exists()


def test_grow_straight_bend_orientation_twist():
    L = np.array([1.0, 2.0])
    cv = grow(L)
    assert np.allclose(cv[:, :, 2], L[:, None] * [0, 1 / 3, 2 / 3, 1]) and np.allclose(cv[:, :, :2], 0)
    # bend 1: the tip points along +x, the hair (an arc of length L) ends at (2L/pi, 0, 2L/pi)
    cv = grow(1.0, bend=1.0)[0]
    assert np.allclose(cv[3], [2 / np.pi, 0, 2 / np.pi], atol=1e-3)
    tip = cv[3] - cv[2]
    assert abs(tip[2]) < 0.05 * np.linalg.norm(tip) and tip[0] > 0  # a 4-CV fit of the arc
    s = np.linspace(0, 1, 201)[:, None]
    B = np.concatenate([(1 - s) ** 3, 3 * (1 - s) ** 2 * s, 3 * (1 - s) * s * s, s ** 3], 1)
    assert np.linalg.norm(np.diff(B @ cv, axis=0), axis=1).sum() == pytest.approx(1.0, rel=0.01)
    # orientation 90: the bend turns from +x to +y about the normal
    cv90 = grow(1.0, bend=1.0, orientation=90.0)[0]
    assert np.allclose(cv90[3], [0, 2 / np.pi, 2 / np.pi], atol=1e-3)
    # roll-off bends near the root: halfway along, the hair has turned further
    mid = lambda c: B[100] @ c  # noqa: E731
    assert mid(grow(1.0, bend=1.0, bend_rolloff=3.0)[0])[0] > mid(cv)[0]
    # twist turns the bent hair about its axis: its tip leaves the xz plane
    assert abs(grow(1.0, bend=0.5, twist=0.25)[0][3, 1]) > 0.05
    # a given growth direction: a straight hair lies along it
    d = np.array([[0.0, 0.6, 0.8]])
    assert np.allclose(grow(1.0, direction=d)[0][3], d[0], atol=1e-6)


def test_local_frames_are_orthonormal_and_follow_the_topology():
    m = bumpy()
    F = local_frames(m)
    assert np.allclose(np.einsum("vij,vkj->vik", F, F), np.eye(3), atol=1e-9)
    assert np.allclose(F[:, 2], m.N, atol=1e-6)


def test_guard_hairs_are_sparse_longer_and_stable():
    rest = bumpy(9)
    ch = groom(rest, {"guard": {"density": 200.0, "length": 0.2, "length_random": 0.0}})
    g = ch.guard
    expected = 200.0 * rest_areas(rest).sum()
    assert abs(len(g) - expected) < 4 * np.sqrt(expected)
    assert (g.triangle_id == -1).all()
    assert np.allclose(np.linalg.norm(np.diff(g.P, axis=1), axis=2).sum(1).mean(), 0.2, rtol=0.05)
    assert g.width[:, 0].min() > ch.root_width.max()  # coarser
    P = rest.P.copy()
    P[:, 1] += 0.1 * P[:, 0]
    pose = Mesh(P=P, N=obj.vertex_normals(P, rest.triangles), triangles=rest.triangles, uv=rest.uv)
    g2 = groom(rest, {"guard": {"density": 200.0}}, pose).guard
    assert len(g2) == len(groom(rest, {"guard": {"density": 200.0}}).guard)  # no popping between frames
    assert groom(rest, {"guard": {"density": 0.0}}).guard is None


def test_guard_hairs_take_the_furs_mapped_colour_where_they_grow(tmp_path):
    """A textured [groom] colour: the guard hairs' colours follow the map as the fur's do (shaded by
    root_shade, tip_shade), not the [guard]'s own constants; given constants still win."""
    import skimage.io

    img = np.zeros((16, 16, 3), np.uint8)
    img[:, :8] = (230, 40, 20)    # u < 0.5 red, u > 0.5 blue
    img[:, 8:] = (20, 60, 230)
    skimage.io.imsave(tmp_path / "colour.png", img, check_contrast=False)
    m = grid(11)
    mapped = {"value": [1.0, 1.0, 1.0], "texture": str(tmp_path / "colour.png")}
    guard = {"density": 400.0, "root_shade": 0.5, "tip_shade": 0.75}
    ch = groom(m, {"groom": {"root_colour": mapped, "tip_colour": mapped}, "guard": guard})
    g = ch.guard
    u = g.surface_uv[:, 0]
    red, blue = (u > 0.1) & (u < 0.3), (u > 0.7) & (u < 0.9)   # away from a change of colour (and the wrap)
    assert red.sum() > 10 and blue.sum() > 10
    assert (g.colour[red, 0, 0] > 2 * g.colour[red, 0, 2]).all() and (g.colour[blue, 0, 2] > 2 * g.colour[blue, 0, 0]).all()
    # the fur's colour at the guard's root, blended from its triangle's corners as interpolation blends them
    np.testing.assert_allclose(g.colour[:, 1], g.colour[:, 0] * 1.5, rtol=1e-5)   # root and tip maps equal here
    own = groom(m, {"groom": {"root_colour": mapped}, "guard": {**guard, "root_colour": [0.1, 0.2, 0.3]}}).guard
    assert np.allclose(own.colour[:, 0], [0.1, 0.2, 0.3])


def test_bound_holds_every_interpolated_hair():
    ch = groom(bumpy(), {"groom": {"bend": 1.0, "twist": 0.5}})
    lo, hi = ch.bound()
    rng = np.random.default_rng(0)
    w = rng.dirichlet([1, 1, 1], size=2000)
    t = rng.integers(0, ch.n_triangles, 2000)
    P = np.einsum("hk,hkcd->hcd", w, ch.cvs[ch.triangles[t]])
    assert (P >= lo).all() and (P <= hi).all()
    assert (ch.guard.P >= lo).all() and (ch.guard.P <= hi).all()


def test_params_errors_name_key_range_and_file(tmp_path):
    p = tmp_path / "g.toml"
    p.write_text("[groom]\nlength_random = 1.5\n")
    with pytest.raises(InputError, match=r"length_random = 1.5: out of range \[0, 1\]") as e:
        load_params(p)
    assert str(p) in str(e.value)
    p.write_text("[groom]\nlenght = 0.1\n")
    with pytest.raises(InputError, match="unknown key 'lenght'"):
        load_params(p)
    p.write_text("[groom]\nseed = {value = 1, texture = 'x.png'}\n")
    with pytest.raises(InputError, match="cannot be mapped"):
        load_params(p)
    p.write_text("[fur]\n")
    with pytest.raises(InputError, match=r"unknown table \[fur\]"):
        load_params(p)


def test_defaults_are_short_fur():
    prm = load_params(None)
    assert prm["density"].value == 400.0 and prm["length"].value == 0.08 and prm["seed"] == 1
    ch = groom(bumpy())
    L = np.linalg.norm(np.diff(ch.cvs, axis=1), axis=2).sum(1)
    assert 0.05 < L.mean() < 0.09


def test_cli_writes_xml_and_preview(tmp_path):
    from conftest import run_cli
    from hairpass import controlfile
    obj.write(tmp_path / "skin.obj", bumpy())
    (tmp_path / "g.toml").write_text("[groom]\nlength = 0.1\nseed = 3\n")
    code, _, err = run_cli("groom", tmp_path / "skin.obj", "-p", tmp_path / "g.toml", "-o", tmp_path / "c.xml",
                           "--preview", tmp_path / "p.png", "--preview-hairs", "200")
    assert code == 0, err
    ch = controlfile.read(tmp_path / "c.xml")
    assert ch.meta["seed"] == "3" and ch.n_triangles == len(bumpy().triangles)
    import skimage.io
    img = skimage.io.imread(tmp_path / "p.png")
    assert img.shape[:2] == (512, 512) and img.std() > 5


def test_saved_params_rebuild_the_cvs_through_grow():
    """gerrycurl's parameter-space mode: root + grow(params) in the saved frame gives the control hair."""
    ch = groom(bumpy(), {"groom": {"save_params": True, "bend": 0.9, "twist": 0.3, "orientation_random": 60.0}})
    p = ch.params
    local = grow(p["length"], p["bend"], p["bend_rolloff"], p["twist"], p["twist_rolloff"], p["orientation"],
                 direction=p["direction"], bend_direction=p["bend_direction"])
    F = p["frame"].reshape(-1, 3, 3)
    cvs = ch.cvs[:, :1] + np.einsum("nkj,nji->nki", local, F)
    assert np.allclose(cvs, ch.cvs, atol=1e-6)


def test_docs_tables_match_the_parameter_table():
    from pathlib import Path

    from hairpass.groom.params import GUARD_PARAMS, PARAMS, table_markdown
    doc = (Path(__file__).resolve().parent.parent / "docs" / "groom.md").read_text()
    assert table_markdown(PARAMS) in doc and table_markdown(GUARD_PARAMS) in doc


def test_comb_map_is_an_object_space_direction(tmp_path):
    import skimage.io
    img = np.zeros((4, 4, 3), np.uint8)
    img[..., 0], img[..., 1], img[..., 2] = 255, 128, 128  # RGB*2-1 ~ (+1, 0, 0): comb toward +x
    skimage.io.imsave(tmp_path / "comb.png", img, check_contrast=False)
    by_map = groom(grid(4), plain(comb_map=str(tmp_path / "comb.png"), comb_strength=0.5))
    by_vec = groom(grid(4), plain(comb_direction=[1.0, 0.0, 0.0], comb_strength=0.5))
    assert np.allclose(by_map.cvs, by_vec.cvs, atol=2e-3)


def test_cli_frames_write_one_file_per_frame(tmp_path):
    from conftest import run_cli
    from hairpass import controlfile
    rest = bumpy()
    obj.write(tmp_path / "rest.obj", rest)
    for f, dy in ((1, 0.0), (2, 0.5)):
        obj.write(tmp_path / f"anim.{f:04d}.obj", moved(rest, np.eye(3), [0, dy, 0]))
    code, _, err = run_cli("groom", tmp_path / "rest.obj", "-o", tmp_path / "ch.####.hpc",
                           "--frame", tmp_path / "anim.####.obj", "--frames", "1-2")
    assert code == 0, err
    a, b = controlfile.read(tmp_path / "ch.0001.hpc"), controlfile.read(tmp_path / "ch.0002.hpc")
    assert np.allclose(b.cvs - a.cvs, [0, 0.5, 0], atol=1e-6) and np.array_equal(a.rest_area, b.rest_area)
