import numpy as np
import pytest

from hairpass import obj
from hairpass.errors import InputError

SAMPLE = """\
# a hand-written file with what real exporters put in
mtllib skin.mtl
o creature
g body
s 1
usemtl fur
v 0 0 0 1 0 0
v 1 0 0 0 1 0
v 1 0 1 0 0 1
v 0 0 1 0.5 0.5 0.5
v 2 0 0 1 1 1
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vt 0.25 0.75
vn 0 3 0
vn 0 0.5 0
f 1/1/1 4/4/1 3/3/2 2/2/2
f -4//-2 -1//-1 3//-1
f 2/5 5/2 3/3
f 1 4 3
"""


def write(tmp_path, text, name="skin.obj"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_reads_every_corner_form_colours_and_polygons(tmp_path):
    m = obj.read(write(tmp_path, SAMPLE))
    assert m.P.shape == (5, 3) and np.array_equal(m.P[4], [2, 0, 0])  # file order kept
    # quad 1-4-3-2 fan-triangulated (0,k,k+1), then the others, in file order
    assert m.triangles.tolist() == [[0, 3, 2], [0, 2, 1], [1, 4, 2], [1, 4, 2], [0, 3, 2]]
    assert m.face.tolist() == [0, 0, 1, 2, 3]
    # UVs per corner: the same vertex 1 (index 1) has vt 2 in the quad and vt 5 in the third face
    assert np.allclose(m.uv[1, 2], [1, 0]) and np.allclose(m.uv[3, 0], [0.25, 0.75])
    assert np.allclose(m.uv[2], 0)  # a face without vt: zeros
    # non-unit vn normalised
    assert np.allclose(np.linalg.norm(m.N, axis=1), 1) and np.allclose(m.N, [0, 1, 0])
    assert np.allclose(m.vertex_colour[3], [0.5, 0.5, 0.5])


def test_no_vn_gives_area_weighted_face_normals(tmp_path):
    m = obj.read(write(tmp_path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 4 2\n"))
    # vertex 0 touches a triangle with normal +z and one with normal +y, equal areas
    assert np.allclose(m.N[0], np.array([0, 1, 1]) / np.sqrt(2), atol=1e-6)
    assert np.allclose(m.N[2], [0, 0, 1]) and m.vertex_colour is None


@pytest.mark.parametrize("text,line,what", [
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", 4, "out of range"),
    ("v 0 0 0\nv 1 x 0\n", 2, "not a number"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", 4, "at least 3 corners"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/a 2 3\n", 4, "not an integer"),
    ("v 0 0 0 1 1 1\nv 1 0 0\n", 2, "colour every vertex or none"),
    ("v 0 0 0\nbogus 1\n", 2, "unknown OBJ statement"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/1 3/1\n", 4, "vt index 1 is out of range"),
])
def test_errors_name_file_line_and_expectation(tmp_path, text, line, what):
    p = write(tmp_path, text)
    with pytest.raises(InputError) as e:
        obj.read(p)
    assert e.value.line == line and what in str(e.value) and str(p) in str(e.value)


def test_missing_and_empty(tmp_path):
    with pytest.raises(InputError, match="no such OBJ"):
        obj.read(tmp_path / "nope.obj")
    with pytest.raises(InputError, match="no faces"):
        obj.read(write(tmp_path, "v 0 0 0\n"))


def test_write_read_round_trip(tmp_path):
    m = obj.read(write(tmp_path, SAMPLE))
    obj.write(tmp_path / "out.obj", m)
    m2 = obj.read(tmp_path / "out.obj")
    for f in ("P", "triangles", "uv", "vertex_colour"):
        assert np.array_equal(getattr(m, f), getattr(m2, f)), f
    assert np.allclose(m.N, m2.N, atol=1e-7)


def test_real_file_spot(shared_data):
    path = shared_data / "spot" / "spot_triangulated.obj"
    if not path.exists():
        pytest.skip("spot is not there")
    m = obj.read(path)
    assert m.P.shape == (2930, 3) and m.triangles.shape == (5856, 3)
    assert m.vertex_colour is not None and np.allclose(m.vertex_colour, 0.752941)
    assert np.allclose(np.linalg.norm(m.N, axis=1), 1, atol=1e-6)
    corners = np.concatenate([m.triangles.reshape(-1, 1).astype(np.float64), m.uv.reshape(-1, 2)], 1)
    assert len(np.unique(corners, axis=0)) == 3225  # one point per distinct (vertex, UV): the seams
    # the first v line of the file is vertex 0, kept where it was
    assert np.allclose(m.P[0], [0.348799, -0.334989, -0.083233])


def _same_mesh(a, b):
    for name in ("P", "N", "triangles", "uv", "face", "vertex_colour"):
        x, y = getattr(a, name), getattr(b, name)
        if (x is None) != (y is None) or (x is not None and (x.dtype != y.dtype or not np.array_equal(x, y))):
            return name
    return None


PLAIN = {   # files the block reader takes, one per corner form, with and without colours
    "v/vt/vn": "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 2\n"
               "f 1/1/1 2/2/1 3/3/1\nf 2/2/1 4/1/1 3/3/1\n",
    "v//vn": "# c\nmtllib m.mtl\nv 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nvn 0 0 1\ns 1\nf 1//1 2//1 3//1\n",
    "v/vt": "v -1.5e0 .25 +2\nv 1 0 0\nv 0 1 0\nvt 0.5 0.5\nvt 1 1\r\nf 1/1 2/2 3/1\r\n",
    "v": "o x\ng y\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nusemtl z\n",
}


@pytest.mark.parametrize("form", sorted(PLAIN))
def test_the_block_reader_takes_the_usual_files_and_agrees_with_the_statement_reader(tmp_path, form):
    """The usual OBJ is read block by block (:func:`obj._read_plain`); the statement reader is the
    reference: the same mesh, array for array, dtype for dtype."""
    text = PLAIN[form]
    fast = obj._read_plain(text, tmp_path / "f.obj")
    assert fast is not None, form
    assert _same_mesh(fast, obj._read_statements(text, tmp_path / "f.obj")) is None


def test_the_block_reader_leaves_everything_else_to_the_statement_reader(tmp_path):
    """Polygons, negative indices, mixed corner forms, w, partial colours, forward references, NaN,
    unknown statements, numbers Python's float alone takes: not the block reader's (None); read()
    then gives the statement reader's mesh or its error."""
    base = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n"
    others = [base + "f 1 2 3 4\n", base + "f -4 -3 -2\n", "v 0 0 0\nvt 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2 3\n",
              base.replace("v 0 0 0", "v 0 0 0 1") + "f 1 2 3\n", base.replace("v 0 0 0", "v 0 0 0 1 1 1") + "f 1 2 3\n",
              "v 0 0 0\nf 1 2 3\nv 1 0 0\nv 0 1 0\n", base.replace("v 1 0 0", "v nan 0 0") + "f 1 2 3\n",
              base + "f 1 2 3\nbogus 1\n", base.replace("v 1 0 0", "v 1_0 0 0") + "f 1 2 3\n",
              base.replace("v 1 0 0", "v infinity 0 0") + "f 1 2 3\n", base + "f 1 2 5\n", SAMPLE, base]
    for text in others:
        assert obj._read_plain(text, tmp_path / "f.obj") is None, text
        (tmp_path / "f.obj").write_text(text)
        try:
            want = obj._read_statements(text, tmp_path / "f.obj")
        except InputError as e:
            with pytest.raises(InputError) as got:
                obj.read(tmp_path / "f.obj")
            assert str(got.value) == str(e)
        else:
            assert _same_mesh(obj.read(tmp_path / "f.obj"), want) is None


def test_the_two_readers_agree_on_mutated_files(tmp_path):
    """Differential fuzzing: mutations of the usual files (the fuzz harness's own mutators); whatever
    the block reader takes, the statement reader reads to the same mesh."""
    import random

    from fuzzlib import mutate

    rng = random.Random(14)
    taken = 0
    for i in range(400):
        seed = PLAIN[sorted(PLAIN)[i % len(PLAIN)]].encode()
        text = mutate(seed, "skin.obj", rng).decode("utf-8", errors="replace")
        try:
            fast = obj._read_plain(text, tmp_path / "f.obj")
        except Exception as e:   # the block reader never raises: it hands the file on
            pytest.fail(f"block reader raised {type(e).__name__}: {e} on {text!r}")
        if fast is None:
            continue
        taken += 1
        assert _same_mesh(fast, obj._read_statements(text, tmp_path / "f.obj")) is None, text
    assert taken > 20


def test_the_block_reader_reads_spot_as_the_statement_reader(shared_data):
    p = shared_data / "spot" / "spot_triangulated.obj"
    text = p.read_bytes().decode()
    fast = obj._read_plain(text, p)
    assert fast is not None and _same_mesh(fast, obj._read_statements(text, p)) is None
