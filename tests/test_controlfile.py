import socket
from dataclasses import fields

import numpy as np
import pytest
from test_groom_helpers import bumpy, grid

from hairpass import controlfile
from hairpass.errors import InputError
from hairpass.groom import groom
from hairpass.model import ControlHairs


@pytest.fixture(scope="module")
def ch():
    return groom(bumpy(6), {"groom": {"bend": 0.7, "twist": 0.2, "save_params": True}, "guard": {"density": 100.0}})


def assert_same(a: ControlHairs, b: ControlHairs):
    for f in fields(ControlHairs):
        if f.name == "path":   # where each was read from
            continue
        x, y = getattr(a, f.name), getattr(b, f.name)
        if f.name == "params":
            assert x.keys() == y.keys() and all(np.array_equal(x[k], y[k]) for k in x)
        elif f.name == "guard":
            assert (x is None) == (y is None)
            if x is not None:
                assert all(np.array_equal(getattr(x, g.name), getattr(y, g.name)) for g in fields(x))
        elif isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and np.array_equal(x, y), f.name
        else:
            assert x == y, f.name


def test_xml_compact_xml_is_exact(tmp_path, ch):
    controlfile.write(tmp_path / "a.xml", ch)
    a = controlfile.read(tmp_path / "a.xml")
    assert_same(a, ch)  # bit-exact floats, the points folded back, in their own order
    controlfile.write(tmp_path / "b.hpc", a)
    b = controlfile.read(tmp_path / "b.hpc")
    assert_same(b, ch)
    controlfile.write(tmp_path / "c.xml", b)
    assert (tmp_path / "a.xml").read_bytes() == (tmp_path / "c.xml").read_bytes()
    # compact stores each control hair once: much smaller than the XML that repeats them per triangle
    assert (tmp_path / "b.hpc").stat().st_size * 4 < (tmp_path / "a.xml").stat().st_size


def test_exact_even_after_colour_science_changes_numpy_print_mode(tmp_path, ch):
    import colour  # noqa: F401  (sets numpy's legacy 1.13 print mode on import)

    with np.printoptions(legacy="1.13"):
        controlfile.write(tmp_path / "a.xml", ch)
    assert_same(controlfile.read(tmp_path / "a.xml"), ch)


def test_read_tells_the_forms_apart_by_content(tmp_path, ch):
    controlfile.write(tmp_path / "a.hpc", ch)
    (tmp_path / "a.hpc").rename(tmp_path / "misnamed.xml")
    assert_same(controlfile.read(tmp_path / "misnamed.xml"), ch)


def test_xml_matches_the_contract(tmp_path, ch):
    import xml.etree.ElementTree as ET
    controlfile.write(tmp_path / "a.xml", ch)
    root = ET.parse(tmp_path / "a.xml").getroot()
    assert root.tag == "controlHairs" and root.get("version") == "1"
    tris = root.findall("triangle")
    assert len(tris) == ch.n_triangles
    t = tris[5]
    assert int(t.get("id")) == ch.triangle_id[5] and float(t.get("restArea")) == pytest.approx(ch.rest_area[5])
    pts = t.findall("point")
    assert len(pts) == 3
    for k, p in enumerate(pts):
        i = ch.triangles[5, k]
        assert np.allclose([float(x) for x in p.get("cvs").split()], ch.cvs[i].ravel())
        for attr in ("normal", "uv", "rootWidth", "tipWidth", "rootColour", "tipColour"):
            assert p.get(attr) is not None
    assert np.allclose([float(x) for x in root.get("bound").split()], ch.bound().ravel())


def test_a_hand_written_file_without_ids(tmp_path):
    pt = ('<point normal="0 1 0" uv="{u} 0" rootWidth="0.002" tipWidth="0.0005" rootColour="0.25 0.16 0.1" '
          'tipColour="0.6 0.48 0.33" cvs="{u} 0 0  {u} 0.1 0  {u} 0.2 0  {u} 0.3 0"/>')
    text = ('<controlHairs version="1">\n'
            f'<triangle id="17" density="400" restArea="0.0031">{pt.format(u=0)}{pt.format(u=1)}{pt.format(u=2)}</triangle>\n'
            f'<triangle id="18" density="400" restArea="0.0031">{pt.format(u=1)}{pt.format(u=2)}{pt.format(u=3)}</triangle>\n'
            '</controlHairs>\n')
    (tmp_path / "h.xml").write_text(text)
    c = controlfile.read(tmp_path / "h.xml")
    assert c.n_points == 4 and c.triangles.tolist() == [[0, 1, 2], [1, 2, 3]]  # shared points folded
    assert c.triangle_id.tolist() == [17, 18] and c.opacity is None and c.vertex is None


XXE = """<?xml version="1.0"?>
<!DOCTYPE controlHairs [ <!ENTITY secret SYSTEM "{target}"> ]>
<controlHairs version="1"><triangle id="1" density="&secret;" restArea="1"/></controlHairs>
"""


def test_xxe_is_refused_without_reading_the_target(tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("TOP-SECRET-CONTENT")
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(1)
    server.setblocking(False)
    port = server.getsockname()[1]
    try:
        for target in (secret.as_uri(), f"http://127.0.0.1:{port}/steal"):
            (tmp_path / "x.xml").write_text(XXE.format(target=target))
            with pytest.raises(InputError) as e:
                controlfile.read(tmp_path / "x.xml")
            assert "refused" in str(e.value) and e.value.line == 2
            assert "TOP-SECRET" not in str(e.value)
        with pytest.raises(BlockingIOError):  # nobody ever connected to fetch the entity
            server.accept()
    finally:
        server.close()


def test_billion_laughs_is_refused(tmp_path):
    ents = "".join(f'<!ENTITY l{i} "{("&l%d;" % (i - 1)) * 10}">' for i in range(1, 10))
    (tmp_path / "b.xml").write_text(f'<?xml version="1.0"?><!DOCTYPE c [<!ENTITY l0 "lol">{ents}]>'
                                    '<controlHairs version="1">&l9;</controlHairs>')
    with pytest.raises(InputError, match="refused"):
        controlfile.read(tmp_path / "b.xml")


def test_a_truncated_file_names_its_line(tmp_path, ch):
    controlfile.write(tmp_path / "a.xml", ch)
    lines = (tmp_path / "a.xml").read_text().splitlines(keepends=True)
    cut = len(lines) // 2
    (tmp_path / "t.xml").write_text("".join(lines[:cut]) + lines[cut][: len(lines[cut]) // 2])
    with pytest.raises(InputError) as e:
        controlfile.read(tmp_path / "t.xml")
    assert e.value.line == cut + 1 and "truncated" in str(e.value)
    # cut cleanly after a triangle: well-formed so far, but the root never closes
    k = max(i for i in range(cut) if lines[i].strip() == "</triangle>")
    (tmp_path / "t2.xml").write_text("".join(lines[: k + 1]))
    with pytest.raises(InputError) as e:
        controlfile.read(tmp_path / "t2.xml")
    assert e.value.line is not None and e.value.line >= k


def _edit(tmp_path, ch, old, new):
    """Change ``old`` to ``new`` on one line: a triangle's, or a point that is written only once (a point
    written several times and edited in one place is refused as inconsistent, tested below)."""
    import re
    controlfile.write(tmp_path / "a.xml", ch)
    lines = (tmp_path / "a.xml").read_text().splitlines(keepends=True)
    ids = [m.group(1) if (m := re.search(r'<point id="(\d+)"', s)) else None for s in lines]
    once = [i for i, s in enumerate(lines) if old in s and (ids[i] is None or ids.count(ids[i]) == 1)]
    i = once[len(once) // 2]
    lines[i] = lines[i].replace(old, new, 1)
    (tmp_path / "e.xml").write_text("".join(lines))
    return i + 1


def test_a_shared_point_edited_in_one_place_is_refused(tmp_path):
    c = groom(grid(4), {"guard": {"density": 0.0}})
    controlfile.write(tmp_path / "a.xml", c)
    lines = (tmp_path / "a.xml").read_text().splitlines(keepends=True)
    first = next(i for i, s in enumerate(lines) if '<point id="5"' in s)
    again = next(i for i, s in enumerate(lines) if '<point id="5"' in s and i > first)
    lines[again] = lines[again].replace('rootWidth="0.002"', 'rootWidth="0.003"')
    (tmp_path / "e.xml").write_text("".join(lines))
    with pytest.raises(InputError, match=f"differs from its first appearance at line {first + 1}") as e:
        controlfile.read(tmp_path / "e.xml")
    assert e.value.line == again + 1


@pytest.mark.parametrize("old,new,msg", [
    ('rootWidth="0.002"', 'rootWidth="-0.002"', "negative"),
    ('rootWidth="0.002"', 'rootWidth="nan"', "finite"),
    ('density="400.0"', 'density="-1"', "negative"),
    ('density="400.0"', 'density="inf"', "finite"),
    (' cvs="', ' cvs="1 ', "13 numbers, expected 12"),
    ('uv="', 'uv="x', "not a number"),
])
def test_bad_values_are_refused_with_their_line(tmp_path, old, new, msg):
    c = groom(grid(4), {"guard": {"density": 0.0}, "groom": {}})
    line = _edit(tmp_path, c, old, new)
    with pytest.raises(InputError, match=msg) as e:
        controlfile.read(tmp_path / "e.xml")
    assert e.value.line == line


def test_shape_errors(tmp_path):
    c = groom(grid(3), {"guard": {"density": 0.0}})
    controlfile.write(tmp_path / "a.xml", c)
    text = (tmp_path / "a.xml").read_text()
    lines = text.splitlines(keepends=True)
    # drop the third point of the first triangle
    (tmp_path / "e.xml").write_text("".join(lines[:5] + lines[6:]))
    with pytest.raises(InputError, match="has 2 <point>s, expected 3") as e:
        controlfile.read(tmp_path / "e.xml")
    assert e.value.line == 3
    (tmp_path / "e.xml").write_text(text.replace("<triangle ", "<triangel ", 1))
    with pytest.raises(InputError, match="unexpected <triangel>"):
        controlfile.read(tmp_path / "e.xml")
    (tmp_path / "e.xml").write_text(text.replace('triangles="8"', 'triangles="9"'))
    with pytest.raises(InputError, match="holds 8"):
        controlfile.read(tmp_path / "e.xml")


def test_write_refuses_bad_values_and_leaves_nothing(tmp_path, ch):
    from dataclasses import replace
    bad = replace(ch, root_width=ch.root_width.copy())
    bad.root_width[0] = np.nan
    with pytest.raises(InputError):
        controlfile.write(tmp_path / "a.xml", bad)
    assert list(tmp_path.iterdir()) == []


def test_the_file_says_its_normals_are_the_poses_and_an_older_one_still_renders(tmp_path, ch, caplog):
    """Groomed now: root attribute normals="posed" (the posed mesh's normals, table 5.1). A file groomed
    before has none: it loads as it is and is lit with the normals it holds (the rest pose's), and the
    render says so once, with the fix."""
    import logging

    from hairpass.render import sources
    from hairpass.scene import Hair

    p = tmp_path / "ch.xml"
    controlfile.write(p, ch)
    assert 'normals="posed"' in p.read_text().split("\n")[1]
    assert controlfile.read(p).meta["normals"] == "posed"
    old = tmp_path / "old.xml"
    old.write_text(p.read_text().replace(' normals="posed"', ""))
    with caplog.at_level(logging.WARNING, logger="hairpass.render"):
        a = sources.load_hair(Hair(control=str(old)))
        sources.load_hair(Hair(control=str(old)))
    b = sources.load_hair(Hair(control=str(p)))
    assert np.array_equal(a.surface_normal, b.surface_normal) and np.array_equal(a.P, b.P)
    said = [r.getMessage() for r in caplog.records if "posed surface normal" in r.getMessage()]
    assert len(said) == 1 and str(old) in said[0] and "groom it again" in said[0].lower()
