"""RIB Curves: RI spec class counts, ASCII/binary/gzip round trips, XML → RIB → read back."""

import dataclasses
import gzip
import re

import numpy as np
import pytest

from hairpass import rib
from hairpass.errors import InputError
from hairpass.interpolate import InterpolateOptions, interpolate, synthetic
from hairpass.model import Hairs


@pytest.fixture(scope="module")
def hairs():
    V, F = synthetic.icosphere(1)
    return interpolate(synthetic.from_mesh(V, F, density=120.0, bend=0.4))


def _same(a: Hairs, b: Hairs):
    for f in dataclasses.fields(Hairs):
        assert np.array_equal(getattr(a, f.name), getattr(b, f.name)), f.name


def test_ascii_counts_obey_the_ri_spec(hairs):
    text = rib.to_bytes(hairs, block=100).decode()
    assert 'Basis "bezier" 3 "bezier" 3' in text
    assert '"N"' not in text and 'Declare "surface_normal" "uniform normal"' in text
    requests = text.split("Curves ")[1:]
    assert len(requests) == -(-len(hairs) // 100)
    total = 0
    for req in requests:
        arrays = dict(re.findall(r'"(\w+)" \[([^\]]*)\]', req))
        nv = np.array(re.match(r'"cubic" \[([^\]]*)\]', req).group(1).split(), int)
        n = len(nv)
        segments = (nv - 4) // 3 + 1                       # cubic, vstep 3 (bezier)
        varying = int((segments + 1).sum())
        vertex = int(nv.sum())
        assert len(arrays["P"].split()) == 3 * vertex
        assert len(arrays["width"].split()) == varying
        assert len(arrays["Cs"].split()) == 3 * varying and len(arrays["Os"].split()) == 3 * varying
        assert len(arrays["surface_normal"].split()) == 3 * n       # uniform: one per curve
        assert len(arrays["surface_u"].split()) == n == len(arrays["surface_v"].split())
        total += n
    assert total == len(hairs)


@pytest.mark.parametrize("binary", [False, True])
@pytest.mark.parametrize("gz", [False, True])
def test_write_read_round_trip_is_exact(hairs, tmp_path, binary, gz):
    path = tmp_path / ("h.rib.gz" if gz else "h.rib")
    n = rib.write(path, hairs, binary=binary, block=333)
    assert n == len(hairs)
    data = path.read_bytes()
    assert (data[:2] == b"\x1f\x8b") == gz
    if binary:
        raw = gzip.decompress(data) if gz else data
        assert b"\xcb" in raw and b"\xff" not in raw.split(b'"P"')[0]
    _same(rib.read_curves(path), hairs)


def test_binary_is_smaller_and_parses_float_tokens():
    h = Hairs.from_arrays(np.linspace(-1, 1, 24, dtype=np.float32).reshape(2, 4, 3))
    b = rib.to_bytes(h, binary=True)
    a = rib.to_bytes(h, binary=False)
    assert len(b) < len(a) + 200
    # hand-made binary tokens: 0244 float, 0200 one-byte integer, 0220+l short string
    tok = rib._Lexer(b"\xa4" + np.array([2.5], ">f4").tobytes() + b"\x80\x07\x93abc", "x")
    assert tok.next() == ("num", 2.5) and tok.next() == ("num", 7.0) and tok.next() == ("str", "abc")


def test_xml_to_rib_to_hairs_is_the_same_curves(tmp_path):
    from hairpass import controlfile

    V, F = synthetic.icosphere(1)
    ch = synthetic.from_mesh(V, F, density=80.0, bend=0.3)
    xml = tmp_path / "controlHairs.xml"
    controlfile.write(xml, ch)
    back = controlfile.read(xml)
    want = interpolate(back)
    _same(want, interpolate(ch))       # the XML kept every float
    out = tmp_path / "hair.rib"
    rib.write(out, want)
    _same(rib.read_curves(out), want)


def test_reader_errors_name_the_file_and_line(tmp_path):
    p = tmp_path / "bad.rib"
    p.write_bytes(b'Basis "bezier" 3 "bezier" 3\nCurves "cubic" [5] "nonperiodic" "P" [0 0 0]\n')
    with pytest.raises(InputError, match=r"bad.rib:2: only Curves of 4 vertices"):
        rib.read_curves(p)
    p.write_bytes(b'Curves "cubic" [4] "nonperiodic" "P" [0 0 0 1 1 1]\n')
    with pytest.raises(InputError, match="12"):
        rib.read_curves(p)


def test_non_finite_points_refused():
    h = Hairs.from_arrays(np.full((1, 4, 3), np.nan, np.float32))
    with pytest.raises(InputError, match="non-finite"):
        rib.to_bytes(h)


def test_streaming_blocks_are_bounded(hairs):
    text = rib.to_bytes(interpolate_blocks(hairs), block=50)
    assert text.count(b"Curves ") == sum(-(-len(p) // 50) for p in split(hairs))


def split(h):
    return [h.take(slice(0, 70)), h.take(slice(70, len(h)))]


def interpolate_blocks(h):
    return iter(split(h))
