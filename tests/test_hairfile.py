"""Cem Yuksel's HAIR format: round trips, the Bezier conversion, bad files, and the curves loader."""

import struct

import numpy as np
import pytest

from hairpass import curves, hairfile
from hairpass.errors import InputError
from hairpass.model import Hairs


def _random_file(rng, n=7, arrays=True):
    seg = rng.integers(1, 6, n).astype(np.uint16)
    P = int((seg.astype(int) + 1).sum())
    return hairfile.HairFile(
        points=rng.normal(size=(P, 3)).astype(np.float32), segments=seg,
        thickness=rng.uniform(0.1, 1, P).astype(np.float32) if arrays else None,
        transparency=rng.uniform(0, 0.5, P).astype(np.float32) if arrays else None,
        colour=rng.uniform(0, 1, (P, 3)).astype(np.float32) if arrays else None,
        default_segments=3, default_thickness=0.5, default_transparency=0.25,
        default_colour=(0.25, 0.5, 0.75), info="made by a test")


def _same(a, b):
    assert a.n_strands == b.n_strands
    for name in ("points", "segments", "thickness", "transparency", "colour"):
        x, y = getattr(a, name), getattr(b, name)
        assert (x is None) == (y is None), name
        if x is not None:
            np.testing.assert_array_equal(x, y, err_msg=name)
    assert a.default_segments == b.default_segments and a.info == b.info
    assert a.default_thickness == b.default_thickness and a.default_colour == b.default_colour


@pytest.mark.parametrize("arrays", [True, False])
def test_round_trip_file(tmp_path, arrays):
    hf = _random_file(np.random.default_rng(1), arrays=arrays)
    hairfile.write_file(tmp_path / "a.hair", hf)
    back = hairfile.read_file(tmp_path / "a.hair")
    _same(hf, back)
    # and the bytes are stable: writing what was read gives the same file
    hairfile.write_file(tmp_path / "b.hair", back)
    assert (tmp_path / "a.hair").read_bytes() == (tmp_path / "b.hair").read_bytes()


def test_header_layout_is_the_documented_one(tmp_path):
    hf = _random_file(np.random.default_rng(2), n=3)
    hairfile.write_file(tmp_path / "a.hair", hf)
    data = (tmp_path / "a.hair").read_bytes()
    magic, n_hair, n_point, flags = struct.unpack_from("<4sIII", data)
    assert (magic, n_hair, n_point, flags) == (b"HAIR", 3, len(hf.points), 31)
    assert len(data) == 128 + 2 * 3 + len(hf.points) * (12 + 4 + 4 + 12)
    np.testing.assert_array_equal(np.frombuffer(data, "<u2", 3, 128), hf.segments)


def test_default_segments_without_array(tmp_path):
    pts = np.arange(2 * 4 * 3, dtype=np.float32).reshape(8, 3)
    hf = hairfile.HairFile(points=pts, default_segments=3, hair_count=2)
    hairfile.write_file(tmp_path / "d.hair", hf)
    back = hairfile.read_file(tmp_path / "d.hair")
    assert back.segments is None and back.n_strands == 2
    assert len(hairfile.to_hairs(back)) == 6  # 3 segments per strand, one Bezier each


def test_curves_pass_through_every_point_and_are_c1():
    hf = _random_file(np.random.default_rng(3))
    h = hairfile.to_hairs(hf)
    seg = hf.segments.astype(int)
    assert len(h) == seg.sum()
    start = np.concatenate([[0], np.cumsum(seg + 1)[:-1]])
    k = 0
    for s, st in zip(seg, start):
        pts = hf.points[st:st + s + 1]
        np.testing.assert_allclose(h.P[k:k + s, 0], pts[:-1], atol=1e-6)
        np.testing.assert_allclose(h.P[k:k + s, 3], pts[1:], atol=1e-6)
        # C1: the outgoing tangent of a curve equals the incoming tangent of the next
        np.testing.assert_allclose(h.P[k:k + s - 1, 3] - h.P[k:k + s - 1, 2],
                                   h.P[k + 1:k + s, 1] - h.P[k + 1:k + s, 0], atol=1e-5)
        assert len(set(h.rand[k:k + s])) == 1  # one random number per strand
        k += s
    np.testing.assert_allclose(h.opacity[:, 0], 1 - hf.transparency[np.concatenate(
        [np.arange(st, st + s) for s, st in zip(seg, start)])], atol=1e-6)
    assert (h.triangle_id == -1).all()


def test_straight_strand_gives_straight_evenly_spaced_curves():
    pts = np.array([[0, 0, 0], [0, 1, 0], [0, 2, 0], [0, 3, 0]], np.float32)
    h = hairfile.to_hairs(hairfile.HairFile(points=pts, segments=np.array([3], np.uint16)))
    # on a straight, evenly sampled strand Catmull-Rom puts the inner CVs at thirds
    np.testing.assert_allclose(h.P[:, :, 1], [[0, 1 / 3, 2 / 3, 1], [1, 4 / 3, 5 / 3, 2], [2, 7 / 3, 8 / 3, 3]], atol=1e-6)


def test_hairs_round_trip_through_hair_file(tmp_path):
    rng = np.random.default_rng(4)
    src = Hairs.from_arrays(rng.normal(size=(5, 4, 3)), width=[0.3, 0.1], colour=[[1, 0, 0], [0, 0, 1]],
                            opacity=[1.0, 0.5])
    hairfile.write(tmp_path / "h.hair", src, segments=6)
    back = hairfile.read(tmp_path / "h.hair")
    assert len(back) == 5 * 6
    t = np.linspace(0, 1, 7)
    b = np.stack([(1 - t) ** 3, 3 * t * (1 - t) ** 2, 3 * t ** 2 * (1 - t), t ** 3], 1)
    on_curve = np.einsum("kc,hcd->hkd", b, src.P)
    np.testing.assert_allclose(back.P[:, 0].reshape(5, 6, 3), on_curve[:, :-1], atol=1e-5)
    np.testing.assert_allclose(back.P[5::6, 3], on_curve[:, -1], atol=1e-5)
    np.testing.assert_allclose(back.width[::6, 0], 0.3, atol=1e-6)
    np.testing.assert_allclose(back.width[5::6, 1], 0.1, atol=1e-6)
    np.testing.assert_allclose(back.opacity[5::6, 1], 0.5, atol=1e-6)
    np.testing.assert_allclose(back.colour[5::6, 1], [[0, 0, 1]] * 5, atol=1e-6)


def test_real_file_round_trips_byte_for_byte(tmp_path, shared_data):
    real = shared_data / "cyhair" / "Bangs_100.hair"
    hf = hairfile.read_file(real)
    assert hf.n_strands == 100 and len(hf.points) == 1165
    hairfile.write_file(tmp_path / "copy.hair", hf)
    assert (tmp_path / "copy.hair").read_bytes() == real.read_bytes()
    h = curves.load(real)
    assert len(h) == 1165 - 100 and np.isfinite(h.P).all()


@pytest.mark.parametrize("damage, message", [
    (lambda d: b"HAIX" + d[4:], "not a Cem Yuksel HAIR file"),
    (lambda d: d[:-5], "truncated"),
    (lambda d: d[:60], "too short"),
    (lambda d: d + b"\0" * 4, "left over"),
    (lambda d: d[:8] + struct.pack("<I", 999) + d[12:], "point count 999"),
])
def test_bad_files_name_the_problem(tmp_path, damage, message):
    hairfile.write_file(tmp_path / "ok.hair", _random_file(np.random.default_rng(5)))
    bad = tmp_path / "bad.hair"
    bad.write_bytes(damage((tmp_path / "ok.hair").read_bytes()))
    with pytest.raises(InputError, match=message) as e:
        hairfile.read_file(bad)
    assert "bad.hair" in str(e.value)


def test_curves_loader_by_extension(tmp_path):
    hairfile.write_file(tmp_path / "a.hair", _random_file(np.random.default_rng(6)))
    assert len(curves.load(tmp_path / "a.hair")) > 0
    (tmp_path / "x.obj").write_text("v 0 0 0\n")
    with pytest.raises(InputError, match="cannot be read"):
        curves.load(tmp_path / "x.obj")
    with pytest.raises(InputError, match="no such"):
        curves.load(tmp_path / "missing.hair")
    both = curves.load_all([tmp_path / "a.hair", tmp_path / "a.hair"])
    assert len(both) == 2 * len(curves.load(tmp_path / "a.hair"))


@pytest.mark.parametrize("ext", [".usda", ".usdc", ".rib"])
def test_curves_loader_reads_usd_and_rib(tmp_path, ext):
    from hairpass import rib, usd

    rng = np.random.default_rng(7)
    src = Hairs.from_arrays(rng.normal(size=(6, 4, 3)), width=[0.02, 0.005], colour=[[0.2, 0.1, 0.05], [0.6, 0.5, 0.3]])
    (rib.write if ext == ".rib" else usd.write)(tmp_path / f"h{ext}", src)
    back = curves.load(tmp_path / f"h{ext}")
    np.testing.assert_allclose(back.P, src.P, atol=1e-5)
    np.testing.assert_allclose(back.width, src.width, atol=1e-6)
