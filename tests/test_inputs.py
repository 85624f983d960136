"""Issue 18's table, one defect class a test: every reader refuses what it cannot use, in one line naming
the file (and the line or key), before it allocates; nothing reaches the user as a traceback.

Each test is a case the user's fuzz campaign (or ours, tests/fuzzlib.py) found, made by hand.
"""

import gzip
import io
import json

import numpy as np
import pytest
from test_groom_helpers import grid

from hairpass import controlfile, exr, hairfile, obj, rib, scene, usd
from hairpass.errors import HairpassError, InputError
from hairpass.groom import groom, load_params
from hairpass.interpolate import interpolate, synthetic


def one_line(e, *names):
    """The error's text: one line, naming each of ``names``."""
    msg = str(e.value)
    assert "\n" not in msg, msg
    for n in names:
        assert str(n) in msg, msg
    return msg


@pytest.fixture
def small_limits(monkeypatch):
    """Low limits, so that the tests of them stay quick."""
    monkeypatch.setenv("HAIRPASS_MAX_HAIRS", "1e6")
    monkeypatch.setenv("HAIRPASS_MAX_PIXELS", "4e6")


def _skin(tmp_path, scale=1.0, extra=""):
    g = grid(4)
    P = g.P * scale
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in P.tolist()]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in g.triangles.tolist()]
    p = tmp_path / "skin.obj"
    p.write_text("\n".join(lines) + "\n" + extra)
    return p


# ---------------------------------------------------------------------------------------------- OBJ

@pytest.mark.parametrize("line, what", [
    ("v nan 0 0", "NaN"), ("v 0 inf 0", "infinite"), ("v 1e39 0 0", "beyond float32"),
    ("vt nan 0", "NaN"), ("vn 0 -inf 1", "infinite"), ("v 0 0 0 nan 0.5 0.5", "NaN"),
    ("v 2_00.0 0 0", "not a number"), ("v \u0663 0 0", "not a number"), ("f 1 2 \u0663", "not an integer"),
])
def test_obj_non_finite_and_odd_numbers_are_refused_with_their_line(tmp_path, line, what):
    p = tmp_path / "skin.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n" + line + "\nf 1 2 3\n")
    with pytest.raises(InputError) as e:
        obj.read(p)
    one_line(e, "skin.obj:4", what)


def test_obj_uv_and_colour_nan_are_blamed_on_the_obj_not_the_output(tmp_path):
    p = tmp_path / "skin.obj"
    p.write_text("v 0 0 0 0.1 0.2 0.3\nv 1 0 0 0.1 nan 0.3\nv 0 1 0 0.1 0.2 0.3\nf 1 2 3\n")
    with pytest.raises(InputError) as e:
        obj.read(p)
    one_line(e, "skin.obj:2")


def test_huge_coordinates_are_refused_before_the_guard_hairs_are_grown(tmp_path, small_limits):
    """1e5 coordinates: guard hairs by density x area wanted 224 GiB; 1e8 hung."""
    for scale in (1e5, 1e8):
        mesh = obj.read(_skin(tmp_path, scale))
        with pytest.raises(InputError) as e:
            groom(mesh)
        one_line(e, "skin.obj", "[guard] density", "--max-hairs")


def test_a_pose_of_other_topology_is_refused_naming_it(tmp_path):
    rest = obj.read(_skin(tmp_path))
    lines = (tmp_path / "skin.obj").read_text().splitlines()
    (tmp_path / "pose.obj").write_text("\n".join(lines[:-5]) + "\n")   # truncated at a line boundary
    with pytest.raises(InputError) as e:
        groom(rest, pose=obj.read(tmp_path / "pose.obj"))
    one_line(e, "pose.obj", "topology mismatch", "truncated")


# ------------------------------------------------------------------------------------------ groom TOML

def _groom(tmp_path, text):
    p = tmp_path / "groom.toml"
    p.write_text(text) if isinstance(text, str) else p.write_bytes(text)
    return p


@pytest.mark.parametrize("text, says", [
    (b"[groom]\ndensity = 4\xff00.0\n", "not UTF-8"),
    ("[groom]\nlength = { value = 0.08, texture = true }\n", "texture = True, expected a file path"),
    ("[groom]\nlength = { value = 0.08, file = 3 }\n", "file = 3, expected a file path"),
    ("[groom]\nlength = { value = 0.08, vertex_colour = 'yes' }\n", "expected true or false"),
    ("[groom]\nseed = 1" + "0" * 400 + "\n", "an integer (64-bit)"),
    ("[groom]\ndensity = 1e300\n", "a finite number"),
    ("[groom]\nlength = nan\n", "a finite number"),
    ("[groom]\nroot_colour = [0.1, inf, 0.1]\n", "finite"),
    ("[groom]\nx = " + "[" * 5000 + "]" * 5000 + "\n", "groom.toml"),
])
def test_groom_toml_bad_values_are_one_line(tmp_path, text, says):
    with pytest.raises(InputError) as e:
        load_params(_groom(tmp_path, text))
    one_line(e, "groom.toml", says)


def test_groom_key_errors_name_their_line(tmp_path):
    p = _groom(tmp_path, "# a groom\n[groom]\ndensity = 400.0\n\nlength = -1.0\n[guard]\nbogus = 1\n")
    with pytest.raises(InputError) as e:
        load_params(p)
    one_line(e, "groom.toml:5", "[groom] length")
    p = _groom(tmp_path, "[groom]\ndensity = 1.0\n[guard]\n\nbogus = 1\n")
    with pytest.raises(InputError) as e:
        load_params(p)
    one_line(e, "groom.toml:5", "unknown key 'bogus'")


@pytest.mark.parametrize("array, says", [
    (np.array([{"a": 1}] * 16, dtype=object), "only plain numbers"),
    (np.zeros(0, np.float32), "expected one value"),
    (np.float32(3.0), "0-D"),
    (np.array(["a"] * 16), "only plain numbers"),
    (np.full(16, np.nan, np.float32), "NaN"),
    (np.zeros((16, 2, 2), np.float32), "3-D"),
    (np.full(16, -1.0, np.float32), "outside"),
])
def test_groom_npy_maps_are_checked(tmp_path, array, says):
    np.save(tmp_path / "len.npy", array, allow_pickle=True)
    prm = load_params(_groom(tmp_path, "[groom]\nlength = { value = 0.08, file = 'len.npy' }\n"))
    with pytest.raises(InputError) as e:
        groom(grid(4), prm)
    one_line(e, "len.npy", says)


@pytest.mark.parametrize("shape, says", [
    (b"(999999999999,)", "truncated or damaged"),
    (b"(-99999999999999999999,)", "sizes are integers >= 0"),   # fuzz seed 19: read(-n) overflowed
])
def test_a_npy_header_that_lies_allocates_nothing(tmp_path, shape, says):
    np.save(tmp_path / "len.npy", np.ones(16, np.float32))
    data = (tmp_path / "len.npy").read_bytes().replace(b"(16,)", shape)
    (tmp_path / "len.npy").write_bytes(data)
    prm = load_params(_groom(tmp_path, "[groom]\nlength = { value = 0.08, file = 'len.npy' }\n"))
    with pytest.raises(InputError) as e:
        groom(grid(4), prm)
    one_line(e, "len.npy", says)


def test_a_huge_guard_density_is_refused_with_the_figure(tmp_path, small_limits):
    prm = load_params(_groom(tmp_path, "[guard]\ndensity = 1e30\n"))
    with pytest.raises(InputError) as e:
        groom(grid(4), prm)
    one_line(e, "groom.toml", "would grow 1e+30 hairs", "over the limit of 1e+06", "--max-hairs",
             "HAIRPASS_MAX_HAIRS")


# --------------------------------------------------------------------------------------- control file

@pytest.fixture
def xml(tmp_path):
    ch = synthetic.from_mesh(grid(3).P, grid(3).triangles, density=50.0)
    p = tmp_path / "c.xml"
    controlfile.write(p, ch)
    return p


@pytest.mark.parametrize("old, new, says", [
    (b'encoding="UTF-8"', b'encoding="bogus"', "cannot decode"),
    (b'encoding="UTF-8"', b'encoding="utf-16"', "c.xml:1"),
    (b'density="50.0"', b'density="2_00.0"', "not a number"),
    (b'density="50.0"', b'density="\xd9\xa3"', "not a number"),
    (b'vertex="0"', b'vertex="99999999999999999999"', "out of the 64-bit"),
    (b'<triangle id="0"', b'<triangle id="1' + b"0" * 30 + b'"', "out of the 64-bit"),
    (b'<point id="1" ', b'<point id="99999999999999999999" ', "not an integer"),
    (b'<point id="1" ', b'<point id="1_0" ', "not an integer"),      # Python's int() takes it
    (b'vertex="0"', b'vertex="0&#10;1"', "not an integer"),         # a line break inside one value
    (b'<triangle id="0"', b'<triangle id=" 0"', "not an integer"),
    (b'density="50.0"', b'density="3e38"', "would grow"),
])
def test_control_file_odd_text_is_refused(xml, small_limits, old, new, says):
    data = xml.read_bytes()
    assert old in data
    xml.write_bytes(data.replace(old, new))   # every copy of a point the same
    with pytest.raises(InputError) as e:
        controlfile.read(xml)
    one_line(e, xml.name, says)


def test_a_small_file_that_would_grow_too_many_hairs_is_refused_at_once(tmp_path, small_limits):
    """44 KB with restArea = 1e5 ran 52 s, 2.8 GiB, and segfaulted under 4 GiB in the kernel."""
    ch = synthetic.from_mesh(grid(8).P, grid(8).triangles, density=400.0)
    p = tmp_path / "c.xml"
    controlfile.write(p, ch)
    text = p.read_text()
    import re
    p.write_text(re.sub(r'restArea="[^"]*"', 'restArea="1e5"', text))
    with pytest.raises(InputError) as e:
        controlfile.read(p)
    msg = one_line(e, "c.xml:", "would grow", "hairs, over the limit of 1e+06", "--max-hairs")
    assert "density 400 × restArea 100000" in msg


def test_the_compact_form_is_checked_too(tmp_path, small_limits):
    ch = synthetic.from_mesh(grid(3).P, grid(3).triangles, density=50.0)
    import dataclasses
    big = dataclasses.replace(ch, rest_area=np.full_like(ch.rest_area, 1e6))
    p = tmp_path / "c.hpc"
    controlfile.write(p, big)
    with pytest.raises(InputError) as e:
        controlfile.read(p)
    one_line(e, "c.hpc", "would grow")
    # a zip member whose array header declares more than it holds
    controlfile.write(p, ch)
    data = p.read_bytes().replace(b"'shape': (8,)", b"'shape': (999999999,)", 1)
    p.write_bytes(data)
    with pytest.raises(InputError) as e:
        controlfile.read(p)
    one_line(e, "c.hpc")


def test_interpolation_of_control_hairs_made_in_python_is_bounded(small_limits):
    ch = synthetic.from_mesh(grid(3).P, grid(3).triangles, density=1e12)
    with pytest.raises(InputError, match="would grow"):
        interpolate(ch)


# ----------------------------------------------------------------------------------------- scene TOML

SCENE = """\
[camera]
position = [0.0, 0.5, 4.0]
look_at = [0.0, 0.3, 0.0]
fov = 35.0
resolution = [64, 48]

[[light]]
name = "key"
direction = [-0.4, -1.0, -0.3]
intensity = 1.0
"""


@pytest.mark.parametrize("old, new, key_line, says", [
    ("fov = 35.0", "fov = 1" + "0" * 400, 4, "fov"),
    ("fov = 35.0", "fov = 35.0\nnear = 1.0\nfar = 1.0", 6, "far must be greater than near"),
    ("fov = 35.0", "fov = 35.0\nnear = 0.0", 5, "near = 0.0: out of range (0, ∞)"),
    ("fov = 35.0", "fov = 35.0\nnear = -1.0", 5, "near"),
    ("fov = 35.0", "fov = 35.0\nnear = 2.0\nfar = 1.0", 6, "far = 1 is not beyond near = 2"),
    ("intensity = 1.0", "intensity = -1.0", 10, "intensity = -1.0: out of range [0, ∞)"),
    ("intensity = 1.0", "intensity = 1.0\ntype = 'spot'\ncone_angle = 0.0", 12, "cone_angle = 0.0"),
    ("resolution = [64, 48]", "resolution = [65536, 65536]", 5, "resolution"),
    ("resolution = [64, 48]", "resolution = [16384, 16384]", 5, "over the limit"),
    ("intensity = 1.0", "intensity = 1.0\nshadow_resolution = 16384", 11, "--max-texels"),
    ("fov = 35.0", "fov = 35.0\nup = [0.0, 0.0, 0.0]", 5, "up"),
])
def test_scene_values_out_of_range_name_their_line(tmp_path, old, new, key_line, says):
    p = tmp_path / "scene.toml"
    p.write_text(SCENE.replace(old, new))
    with pytest.raises(InputError) as e:
        scene.load(p)
    one_line(e, f"scene.toml:{key_line}", says)


def test_a_huge_min_width_is_refused_not_made_nan(tmp_path):
    p = tmp_path / "scene.toml"
    p.write_text(SCENE + "\n[render]\nmin_width = 1e30\n")
    with pytest.raises(InputError) as e:
        scene.load(p)
    one_line(e, "scene.toml:13", "min_width")


def test_a_scene_without_lights_is_refused_by_render(tmp_path):
    from hairpass import shots

    p = tmp_path / "scene.toml"
    p.write_text(SCENE.split("[[light]]")[0])
    assert scene.load(p).lights == ()        # a scene without lights is a valid value ...
    with pytest.raises(InputError) as e:     # ... that nobody renders
        shots.render_shot(p, tmp_path / "out.exr", cache=False, progress=False)
    one_line(e, "scene.toml", "no [[light]]")


# --------------------------------------------------------------------------------------- comp graph

def _graph(tmp_path, doc):
    p = tmp_path / "graph.json"
    p.write_bytes(doc if isinstance(doc, bytes) else json.dumps(doc).encode())
    return p


def _comp(p, tmp_path):
    from comp import cli as comp_cli
    from hairpass.cli import build_parser

    args = build_parser("comp").parse_args(["comp", str(p), "-o", str(tmp_path / "o.exr"), "--no-progress"])
    return comp_cli.run(args)


CONST = {"name": "c", "type": "Constant", "params": {"width": 16, "height": 8}, "inputs": {}}


@pytest.mark.parametrize("doc, says", [
    (b'{"hairpass_comp": 1, "nodes": [\xff]}', "not UTF-8"),
    (b'{"hairpass_comp": 1, "nodes": ' + b"[" * 10000 + b"]" * 10000 + b"}", "nested too deeply"),
    ({"hairpass_comp": 1, "nodes": []}, "no nodes"),
    ({"hairpass_comp": 1, "output": "", "nodes": [CONST]}, "'output' must be a node name"),   # fuzz seed 18
    ({"hairpass_comp": 1, "nodes": [dict(CONST, params={"name": "x"})]}, "no parameter 'name'"),
    ({"hairpass_comp": 1, "nodes": [dict(CONST, params={"self": 1})]}, "no parameter 'self'"),
    ({"hairpass_comp": 1, "nodes": [dict(CONST, params={"width": 10 ** 6, "height": 10 ** 6})]}, "over the limit"),
    ({"hairpass_comp": 1, "nodes": [CONST, {"name": "b", "type": "Blur", "params": {"size": 1e7},
                                            "inputs": {"in": "c"}}]}, "--max-filter"),
    ({"hairpass_comp": 1, "nodes": [CONST, {"name": "k", "type": "Crop", "params": {"box": [0, 0, 10 ** 7, 10 ** 7]},
                                            "inputs": {"in": "c"}}]}, "over the limit"),
    ({"hairpass_comp": 1, "nodes": [CONST, {"name": "r", "type": "Resize", "params": {"width": 10 ** 6, "height": 10 ** 5},
                                            "inputs": {"in": "c"}}]}, "over the limit"),
])
def test_comp_graph_files_fail_cleanly(tmp_path, small_limits, doc, says):
    p = _graph(tmp_path, doc)
    with pytest.raises(InputError) as e:   # refused before the work: the limits' messages say so
        _comp(p, tmp_path)
    one_line(e, "graph.json", says)


def test_a_graph_without_output_uses_its_last_node(tmp_path):
    p = _graph(tmp_path, {"hairpass_comp": 1, "nodes": [CONST]})
    assert _comp(p, tmp_path) == 0 and (tmp_path / "o.exr").is_file()


def test_a_chain_of_10000_nodes_is_refused_not_a_recursion_error(tmp_path):
    nodes = [CONST] + [{"name": f"g{i}", "type": "Grade", "params": {}, "inputs": {"in": "c" if i == 0 else f"g{i - 1}"}}
                       for i in range(10000)]
    p = _graph(tmp_path, {"hairpass_comp": 1, "nodes": nodes})
    with pytest.raises(InputError) as e:
        _comp(p, tmp_path)
    one_line(e, "graph.json", "longer than 200 nodes")


# ------------------------------------------------------------------------------------------------ RIB

@pytest.fixture
def hairs():
    g = grid(3)
    return interpolate(synthetic.from_mesh(g.P, g.triangles, density=200.0)).take(slice(0, 20))


def test_requests_starting_with_e_are_read_past(tmp_path, hairs):
    p = tmp_path / "a.rib"
    rib.write(p, hairs)
    p.write_bytes(b'Exposure 1.0 2.2\nErrorHandler "print"\nExterior "x"\n' + p.read_bytes())
    assert len(rib.read_curves(p)) == len(hairs)


@pytest.mark.parametrize("cut", [0.3, 0.7, 0.95])
def test_truncated_binary_rib_names_the_file(tmp_path, hairs, cut):
    p = tmp_path / "b.rib"
    rib.write(p, hairs, binary=True)
    data = p.read_bytes()
    p.write_bytes(data[:int(len(data) * cut)])
    with pytest.raises(InputError) as e:
        rib.read_curves(p)
    one_line(e, "b.rib")


def test_bad_gzip_and_gzip_bombs(tmp_path, hairs, monkeypatch):
    p = tmp_path / "c.rib.gz"
    rib.write(p, hairs)
    data = bytearray(p.read_bytes())
    data[len(data) // 2] ^= 0xFF
    p.write_bytes(bytes(data))
    with pytest.raises(InputError) as e:
        rib.read_curves(p)
    one_line(e, "c.rib.gz")
    p.write_bytes(gzip.compress(b" " * (50 << 20)))   # 50 KB that unpack to 50 MB
    monkeypatch.setenv("HAIRPASS_MAX_UNPACKED", str(10 << 20))
    with pytest.raises(InputError) as e:
        rib.read_curves(p)
    one_line(e, "c.rib.gz", "--max-unpacked")


@pytest.mark.parametrize("param, values, says", [
    ("P", "1e39", "point"), ("P", "nan", "not a number"), ("width", "-0.01", "width"),
    ("Os", "1.5 1.5 1.5", "opacity"), ("width", "1e39", "width"), ("Cs", "-1", "colour"),
])
def test_rib_non_finite_or_negative_values_are_refused(tmp_path, param, values, says):
    body = {"P": " ".join(["0"] * 12), "width": "0.01 0.01", "Cs": "1 1 1 1 1 1", "Os": "1 1 1 1 1 1"}
    body[param] = " ".join(values.split() + body[param].split()[len(values.split()):])
    text = 'Curves "cubic" [4] "nonperiodic" ' + " ".join(f'"{k}" [{v}]' for k, v in body.items())
    p = tmp_path / "d.rib"
    p.write_text(text + "\n")
    with pytest.raises(InputError) as e:
        rib.read_curves(p)
    one_line(e, "d.rib:", says)


# ----------------------------------------------------------------------------------------------- HAIR

@pytest.mark.parametrize("field, value, says", [
    ("points", np.nan, "position"), ("thickness", -1.0, "thickness"), ("thickness", np.inf, "thickness"),
    ("transparency", np.nan, "transparency"), ("transparency", 2.0, "transparency"),
    ("colour", np.nan, "colour"),
])
def test_hair_files_with_nan_or_negative_values_are_refused(tmp_path, hairs, field, value, says):
    import dataclasses
    hf = hairfile.from_hairs(hairs, segments=2)
    a = getattr(hf, field).copy()
    a.reshape(-1)[5] = value
    hairfile.write_file(tmp_path / "h.hair", dataclasses.replace(hf, **{field: a}))
    with pytest.raises(InputError) as e:
        hairfile.read(tmp_path / "h.hair")
    one_line(e, "h.hair", says)


# ------------------------------------------------------------------------------------------------ USD

def test_usd_with_nan_points_or_mismatched_counts_is_refused(tmp_path, hairs):
    p = tmp_path / "h.usda"
    usd.write(p, hairs)
    text = p.read_text()
    import re
    p.write_text(re.sub(r"point3f\[\] points = \[\(([^,]*),", r"point3f[] points = [(nan,", text, count=1))
    with pytest.raises(InputError) as e:
        usd.read(p)
    one_line(e, "h.usda", "point")
    p.write_text(text.replace("int[] curveVertexCounts = [4, ", "int[] curveVertexCounts = [4, 4, 4, ", 1))
    with pytest.raises(InputError) as e:
        usd.read(p)
    one_line(e, "h.usda")


# ------------------------------------------------------------------------------------------ EXR in comp

def test_truncated_exrs_and_huge_data_windows_are_input_errors(tmp_path, small_limits):
    layers = {"": np.random.default_rng(0).random((24, 32, 4), np.float32)}
    p = tmp_path / "a.exr"
    exr.write(p, layers)
    data = p.read_bytes()
    for n in (100, len(data) // 2, len(data) - 8):
        p.write_bytes(data[:n])
        with pytest.raises(InputError) as e:
            exr.read(p)
        one_line(e, "a.exr")
    # the data window's max corner, (31, 23), made (30000, 30000): a 3.6 GB picture in a 13 KB file
    import struct
    i = data.index(b"dataWindow")
    j = i + len(b"dataWindow\x00box2i\x00") + 4 + 8
    p.write_bytes(data[:j] + struct.pack("<ii", 30000, 30000) + data[j + 8:])
    with pytest.raises(InputError) as e:
        exr.read(p)
    one_line(e, "a.exr", "data window 30001x30001", "over the limit")


# -------------------------------------------------------------------------------------------- gerrycurl

def test_runprogram_help_in_a_datablock_never_reaches_the_rib_stream(tmp_path, capsys):
    from hairpass import gerrycurl

    g = grid(3)
    controlfile.write(tmp_path / "c.xml", synthetic.from_mesh(g.P, g.triangles, density=20.0))
    base = gerrycurl._parser().parse_args([])
    out = io.BytesIO()
    lines = [f"1 {tmp_path / 'c.xml'} -h", f"1 {tmp_path / 'c.xml'} --help", "1 -h", "nan c.xml",
             f"1 {tmp_path / 'c.xml'} --hairs 4", f"1 {tmp_path / 'c.xml'}"]
    failed = gerrycurl.run_program(io.BytesIO("\n".join(lines).encode()), out, base)
    answers = out.getvalue().split(b"\377")
    assert failed == 5 and len(answers) == 7 and answers[-1] == b""
    assert all(a == b"AttributeBegin\nAttributeEnd\n" for a in answers[:5])
    assert b"usage" not in out.getvalue() and b"Curves" in answers[5]
    err = capsys.readouterr().err
    assert err.count("gerrycurl: error:") == 5 and "no help in a datablock" not in out.getvalue().decode("latin-1")


# ----------------------------------------------------------------------------------------- whole renders

def test_a_frame_whose_input_is_bad_fails_naming_that_file(tmp_path):
    from hairpass import shots

    g = grid(3)
    controlfile.write(tmp_path / "c.xml", synthetic.from_mesh(g.P, g.triangles, density=20.0))
    text = (tmp_path / "c.xml").read_text()
    (tmp_path / "c.xml").write_text(text.replace('density="20.0"', 'density="nan"', 1))
    (tmp_path / "scene.toml").write_text(SCENE + '\n[hair]\ncontrol = "c.xml"\n')
    res = shots.render_shot(tmp_path / "scene.toml", tmp_path / "out.exr", cache=False, progress=False)
    assert not res.ok
    msg = res.failed[0].message
    assert "c.xml:" in msg and "\n" not in msg and "Error:" not in msg.split(":", 1)[0]
    with pytest.raises(HairpassError, match="still"):
        res.raise_for_failures()


def test_render_refuses_a_pose_whose_topology_differs_from_the_rest(tmp_path):
    """A skin truncated at a line boundary rendered with 658 of 5,856 faces and no error."""
    from hairpass import shots

    _skin(tmp_path)
    lines = (tmp_path / "skin.obj").read_text().splitlines()
    (tmp_path / "pose.0001.obj").write_text("\n".join(lines[:-6]) + "\n")
    (tmp_path / "scene.toml").write_text(SCENE + '\n[skin]\nobj = "pose.####.obj"\nrest = "skin.obj"\n')
    res = shots.render_shot(tmp_path / "scene.toml", tmp_path / "out.####.exr", [1], cache=False, progress=False)
    assert not res.ok and "pose.0001.obj" in res.failed[0].message and "topology" in res.failed[0].message


# ------------------------------------------------------------------------- found by tests/fuzzlib.py

def test_hair_points_near_float32s_end_are_refused_not_made_inf(tmp_path, hairs):
    """Found by the fuzz (seed 4, hair case 181): points of 4e37 read as finite, then the Catmull-Rom
    tangents overflowed into inf control points."""
    import dataclasses
    hf = hairfile.from_hairs(hairs, segments=2)
    pts = hf.points.copy()
    pts[4] = [4.3e37, 1e37, 0.03]
    hairfile.write_file(tmp_path / "h.hair", dataclasses.replace(hf, points=pts))
    with pytest.raises(InputError) as e:
        hairfile.read(tmp_path / "h.hair")
    one_line(e, "h.hair", "position of point 4", "within ±1e+09")


def test_a_texture_path_too_long_is_an_input_error(tmp_path):
    """Found by the fuzz (seed 4, groom case 940): a 5000-character texture name made the OS raise
    ENAMETOOLONG out of Path.is_file()."""
    prm = load_params(_groom(tmp_path, "[groom]\nroot_colour = { value = [1.0, 1.0, 1.0], texture = '" + "x" * 5000
                             + ".png' }\n"))
    with pytest.raises(InputError) as e:
        groom(grid(4), prm)
    one_line(e, "xxxx", "cannot open the texture")


def test_a_comp_limit_names_the_graph_file(tmp_path, small_limits):
    """Found by the fuzz (seed 4, comp case 357): a Blur's margin over a huge region named no file."""
    p = _graph(tmp_path, {"hairpass_comp": 1, "nodes": [CONST, {"name": "b", "type": "Blur", "params": {"size": 1e9},
                                                                  "inputs": {"in": "c"}},
                                                          {"name": "k", "type": "Crop", "params": {"box": [0, 0, 4, 4]},
                                                           "inputs": {"in": "b"}}]})
    with pytest.raises(InputError) as e:
        _comp(p, tmp_path)
    one_line(e, "graph.json", "would make a region of")


# ----------------------------------------------------------------------------------------------- limits

def test_the_default_limits_keep_one_input_within_a_few_gb():
    from hairpass import limits

    GB = 1 << 30
    assert limits.LIMITS["hairs"].default * 120 < 1 * GB              # interpolated Hairs
    assert limits.LIMITS["pixels"].default * 44 * 4 < 3 * GB          # a render's channels a pixel
    assert limits.LIMITS["texels"].default * 12 < 1 * GB              # the deep maps being built
    assert limits.LIMITS["unpacked"].default <= 2 * GB
    assert 1920 * 1080 * 4 * (2 * 320 + 1) * 2 < limits.LIMITS["filter"].default   # a size-80 blur of 1080p


def test_limits_are_raised_by_flag_or_variable_and_0_is_none(tmp_path, monkeypatch, hairs):
    from conftest import run_cli
    from hairpass import limits

    monkeypatch.delenv("HAIRPASS_MAX_PIXELS", raising=False)
    hairfile.write(tmp_path / "h.hair", hairs)
    p = tmp_path / "scene.toml"
    p.write_text(SCENE.replace("resolution = [64, 48]", "resolution = [8000, 8000]") + '[hair]\ncurves = ["h.hair"]\n')
    with pytest.raises(InputError, match="over the limit of 1.68e"):
        scene.load(p)
    monkeypatch.setenv("HAIRPASS_MAX_PIXELS", "0")
    assert scene.load(p).camera.resolution == (8000, 8000)
    monkeypatch.setenv("HAIRPASS_MAX_PIXELS", "lots")
    with pytest.raises(InputError, match="HAIRPASS_MAX_PIXELS='lots': not a number"):
        scene.load(p)
    monkeypatch.setenv("HAIRPASS_MAX_PIXELS", "100")
    code, _, err = run_cli("rib", p, "-o", tmp_path / "s.rib", "--max-pixels", "7e7")
    assert code == 0, err
    assert limits.limit("pixels") == 7e7   # the flag went into this process's environment (and its children's)
    code, _, err = run_cli("rib", p, "-o", tmp_path / "s.rib", "--max-pixels", "-3")
    assert code == 2 and "give the most pixels allowed" in err


def test_usd_values_of_a_type_usd_does_not_know_are_input_errors(tmp_path, hairs):
    """Found by the fuzz (seed 18, usd case 2351): `pointf[] points` (no such type) reads back as
    UnregisteredValue, which numpy cannot turn into floats."""
    p = tmp_path / "h.usda"
    usd.write(p, hairs)
    p.write_text(p.read_text().replace("point3f[] points", "pointf[] points", 1))
    with pytest.raises(InputError) as e:
        usd.read(p)
    one_line(e, "h.usda", "UnregisteredValue values, not numbers")


@pytest.mark.parametrize("text, what", [("[groom]\nlength = 1e20\n", "control hair"),
                                        ("[guard]\ndensity = 20.0\nlength = 1e20\n", "guard hair")])
def test_a_groom_that_grows_hair_past_the_worlds_edge_names_the_groom_file(tmp_path, text, what):
    """Found by the fuzz (seed 18, groom cases 3243, 8994, 9717): lengths of 1e25 grew CVs of 1e28 that
    only the control file's writer refused, naming the output."""
    with pytest.raises(InputError) as e:
        groom(grid(4), load_params(_groom(tmp_path, text)))
    one_line(e, "groom.toml", what, "grows beyond ±1e+09")


def test_guard_random_numbers_outside_0_1_are_refused(xml):
    """Found by the fuzz (seed 18, control cases 1419, 4820, 6308)."""
    g = grid(3)
    ch = groom(g, {"groom": {"density": 50.0}, "guard": {"density": 200.0}})
    controlfile.write(xml, ch)
    import re
    xml.write_text(re.sub(r'rand="[^"]*"', 'rand="1099511627776.0"', xml.read_text(), count=1))
    with pytest.raises(InputError) as e:
        controlfile.read(xml)
    one_line(e, "c.xml:", "guard rand", "not in [0, 1]")


def test_growing_many_hairs_keeps_memory_flat():
    """Found by the fuzz (seed 18, obj case 205): a 1 MB OBJ of long polygons grooms 512,131 points, and
    the 33-sample centrelines of all at once (~6 KB a point) went past the 4 GiB bound."""
    import tracemalloc

    from hairpass.groom import deform

    n = 200_000
    rng = np.random.default_rng(0)
    args = dict(bend=rng.random(n), twist=rng.random(n), orientation=rng.random(n) * 90.0,
                direction=rng.random((n, 3)) + [0, 0, 1], bend_direction=rng.random((n, 3)))
    length = rng.random(n) * 0.1
    tracemalloc.start()
    cvs = deform.grow(length, **args)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert cvs.shape == (n, 4, 3) and peak < 800 << 20, f"{peak / 2**20:.0f} MiB"
    lo = deform.BLOCK - 5   # the same hairs whether grown in a block or alone
    alone = deform.grow(length[lo:lo + 10], **{k: v[lo:lo + 10] for k, v in args.items()})
    assert np.array_equal(cvs[lo:lo + 10], alone)


def test_a_light_or_camera_past_the_worlds_edge_is_refused(tmp_path):
    """Found by the fuzz (seed 18, render case 7062): a spot at z = 1e30 made the shadow map's depth
    range zero (ZeroDivisionError)."""
    p = tmp_path / "scene.toml"
    p.write_text(SCENE + "type = 'spot'\nposition = [0.0, 3.0, 1e30]\n")
    with pytest.raises(InputError) as e:
        scene.load(p)
    one_line(e, "scene.toml:12", "position", "[-1e+09, 1e+09]")
    p.write_text(SCENE.replace("position = [0.0, 0.5, 4.0]", "position = [0.0, 0.5, 4e9]"))
    with pytest.raises(InputError) as e:
        scene.load(p)
    one_line(e, "scene.toml:2", "[camera] position")


def test_hair_far_wider_than_the_picture_is_refused_before_drawing(tmp_path):
    """Found by the fuzz (seed 18, render cases 290, 2803): control hairs 2^31 units wide drew every
    hair over every pixel and texel for minutes; the renderer's estimate of the fragments now stops it."""
    from hairpass import shots

    g = grid(3)
    ch = groom(g, {"groom": {"density": 200.0}, "guard": {"density": 0.0}})
    import dataclasses
    ch = dataclasses.replace(ch, tip_width=np.full_like(ch.tip_width, 2.0 ** 31))
    controlfile.write(tmp_path / "c.xml", ch)
    (tmp_path / "scene.toml").write_text(SCENE + '\n[hair]\ncontrol = "c.xml"\n')
    res = shots.render_shot(tmp_path / "scene.toml", tmp_path / "out.exr", cache=False, progress=False)
    assert not res.ok
    msg = res.failed[0].message
    assert "scene.toml" in msg and "fragments, over the limit" in msg and "--max-fragments" in msg


def test_a_tiny_fragment_pool_is_refused_and_render_errors_name_the_scene(tmp_path):
    """Found by the fuzz (seed 18, render case 2424): pool_mb = 1.5e-45 held one fragment; the
    renderer's error named the key but no file."""
    p = tmp_path / "scene.toml"
    p.write_text(SCENE + "\n[render]\npool_mb = 1.51e-45\n")
    with pytest.raises(InputError) as e:
        scene.load(p)
    one_line(e, "scene.toml:13", "pool_mb", "[0.01, ∞)")
    from hairpass.errors import RenderError
    from hairpass.shots import frames

    def failing(*a, **kw):
        raise RenderError("one pixel has 2 hair fragments, more than the pool's 1; raise [render] pool_mb")

    import unittest.mock
    p.write_text(SCENE)
    with unittest.mock.patch("hairpass.render.write_frame", failing):
        r = frames.render_task(str(p), None, str(tmp_path / "o.exr"), None)
    assert not r.ok and r.message.startswith(str(p) + ": one pixel")


def test_a_usd_file_that_crashes_usd_is_an_input_error_not_a_crash(tmp_path, hairs):
    """Found by the fuzz (seed 7, usd case 1805): a damaged .usdc made USD's crate reader SIGSEGV, and
    hairpass with it. Stages are opened in a reader process of their own."""
    import subprocess
    import sys

    p = tmp_path / "h.usdc"
    usd.write(p, hairs)
    assert len(usd.read(p)) == len(hairs)
    # a reader that crashes on the request (as USD did on that file): the file's fault, said in one line
    crashing = "import os, signal, sys; sys.stdin.readline(); os.kill(os.getpid(), signal.SIGSEGV)"
    usd._reader.close()
    usd._reader.proc = subprocess.Popen([sys.executable, "-c", crashing], stdin=subprocess.PIPE,
                                        stdout=subprocess.PIPE)
    with pytest.raises(InputError) as e:
        usd.read(p)
    one_line(e, "h.usdc", "USD crashed reading it (signal SIGSEGV)", "export it again")
    assert len(usd.read(p)) == len(hairs)   # and the next read starts a new reader


def test_scenes_of_1000_lights_or_names_too_long_for_a_channel(tmp_path):
    """Found by the fuzz (seed 18, render cases 2011, 4885): 1000 [[light]] tables built 1000 shadow maps
    before the shader refused more than 16; a light named with 300 letters lost its passes (EXR channel
    names are at most 255 bytes)."""
    p = tmp_path / "scene.toml"
    p.write_text(SCENE + "\n[[light]]\n" * 999)
    with pytest.raises(InputError) as e:
        scene.load(p)
    one_line(e, "scene.toml:", "1000 [[light]] tables: a scene has at most 16")
    p.write_text(SCENE.replace('name = "key"', 'name = "' + "x" * 300 + '"'))
    with pytest.raises(InputError) as e:
        scene.load(p)
    one_line(e, "scene.toml:8", "at most 64")
    p.write_text(SCENE + "shadow_resolution = 8192\n" + ("\n[[light]]\nshadow_resolution = 8192\n") * 3)
    with pytest.raises(InputError) as e:
        scene.load(p)
    one_line(e, "scene.toml", "the 4 lights' shadow maps are 2.68e+08 texels", "--max-texels")


def test_an_integer_of_5000_digits_is_an_input_error(tmp_path):
    """Found by the fuzz (seed 18, groom case 4767): tomllib's int() stops at 4300 digits (ValueError)."""
    with pytest.raises(InputError) as e:
        load_params(_groom(tmp_path, "[groom]\nseed = " + "7" * 5000 + "\n"))
    one_line(e, "groom.toml", "not valid TOML")
    p = _graph(tmp_path, b'{"hairpass_comp": 1' + b"0" * 5000 + b', "nodes": []}')
    with pytest.raises(InputError) as e:
        _comp(p, tmp_path)
    one_line(e, "graph.json", "not JSON")
