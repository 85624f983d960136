"""hairpass.parallel: host work split over the cores gives the one-thread answer, in order."""

import numpy as np
import pytest

from hairpass import exr, parallel
from hairpass.shadow import cull


def test_parts_cover_the_range_in_order():
    for n in (0, 1, 100, 4095, 4096, 8192, 1_000_003):
        for count in (1, 2, 3, 8):
            ps = parallel.parts(n, count)
            assert ps[0][0] == 0 and ps[-1][1] == n
            assert all(a[1] == b[0] for a, b in zip(ps, ps[1:]))          # contiguous, no gap, no overlap
            assert len(ps) <= max(1, min(count, n // parallel.MIN_PART))  # none smaller than MIN_PART
            sizes = [hi - lo for lo, hi in ps]
            assert max(sizes) - min(sizes) <= 1


def test_map_parts_is_the_serial_answer_and_raises():
    x = np.random.default_rng(1).normal(size=200_000)
    got = parallel.map_parts(len(x), lambda lo, hi: np.cumsum(x[lo:hi]) + lo, count=4, min_part=1000)
    want = [np.cumsum(x[lo:hi]) + lo for lo, hi in parallel.parts(len(x), 4, 1000)]
    assert len(got) == 4 and all(np.array_equal(a, b) for a, b in zip(got, want))

    def bad(lo, hi):
        if lo == 0:
            raise ValueError("part 0")
        return hi
    with pytest.raises(ValueError, match="part 0"):
        parallel.map_parts(10_000, bad, count=2, min_part=10)


def test_deinterleave_on_the_cores_is_the_plain_transpose(monkeypatch):
    v = np.random.default_rng(2).normal(size=(1000, 640, 28)).astype(np.float32)[:, ::-1]   # a strided view
    monkeypatch.setattr(parallel, "WORKERS", 2)
    got = exr._deinterleave(v)
    assert got.flags.c_contiguous and np.array_equal(got, np.ascontiguousarray(v.transpose(2, 0, 1)))


def test_cull_kept_in_parts_is_the_one_thread_answer(monkeypatch):
    from hairpass.shadow.lightspace import LightFrame
    rng = np.random.default_rng(3)
    n = 3 * cull.CHUNK + 17
    inst = np.zeros((n, 16), np.float32)
    root = rng.uniform(-0.5, 0.5, (n, 3))
    for k in range(4):
        inst[:, 3 * k:3 * k + 3] = root + k * 0.01
    inst[:, 12:14] = 0.002
    inst[:, 14:16] = 1.0
    M = np.eye(4)
    M[2, 3] = 1.0   # depth = z + 1
    frame = LightFrame(M, 64, 0.0, 2.0, 2.0 / 64, 0.0, "distant", np.array([0.0, 0.0, 1.0]))
    skin = np.full((64, 64), 1e30)
    skin[:, :32] = 0.9   # a skin over the left half at depth 0.9: the hairs behind it there are culled
    kept = {}
    for workers in (1, 2, 3):
        monkeypatch.setattr(parallel, "WORKERS", workers)
        kept[workers] = cull.kept(inst, frame, skin, 0.01)
        frags = cull.estimate_fragments(inst[:200_000], frame, skin, 0.01)
        kept[(workers, "f")] = frags
    assert 0 < kept[1].sum() < n
    assert np.array_equal(kept[1], kept[2]) and np.array_equal(kept[1], kept[3])
    assert kept[(1, "f")] == kept[(2, "f")] == kept[(3, "f")]
