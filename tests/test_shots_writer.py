"""Write-behind (``hairpass.shots.writer``): frame N's EXR written by a writer process while frame N+1
renders. Nothing is reported done before its file is in place, a failed write is a failed frame, and
the files are the bytes a frame rendered and written alone gives."""

import os
import signal

import numpy as np
import pytest

from hairpass import exr, shots
from hairpass.shots import frames as frames_mod
from hairpass.shots.writer import WriteBehind, available
from test_shots import make_shot

pytestmark = pytest.mark.skipif(not available(), reason="write-behind needs os.memfd_create (Linux)")


def test_a_range_written_behind_is_complete_and_equals_single_frame_runs(tmp_path):
    scene = make_shot(tmp_path / "in", frames=(1, 2, 3))
    r = shots.render_shot(scene, tmp_path / "range" / "f.####.exr", [1, 2, 3], cache=False, progress=False)
    assert r.ok, [x.message for x in r.failed]
    assert [x.frame for x in r.results] == [1, 2, 3] and all(x.written_behind for x in r.results)
    from hairpass.scene import load

    sc = load(scene)
    for f in (1, 2, 3):
        single = frames_mod.render_task(str(scene), f, str(tmp_path / "single" / f"f.{f:04d}.exr"), None)
        assert single.ok and not single.written_behind
        got = (tmp_path / "range" / f"f.{f:04d}.exr").read_bytes()
        assert got == (tmp_path / "single" / f"f.{f:04d}.exr").read_bytes(), f"frame {f}"
        assert shots.check_complete(tmp_path / "range" / f"f.{f:04d}.exr", sc) == ""
    assert sorted(os.listdir(tmp_path / "range")) == [f"f.{f:04d}.exr" for f in (1, 2, 3)]   # no temporaries


def test_a_failed_write_is_a_failed_frame_and_the_others_are_written(tmp_path):
    scene = make_shot(tmp_path / "in", frames=(1, 2, 3), still=True)
    out = tmp_path / "out"
    (out / "f.0002.exr").mkdir(parents=True)   # the rename onto a folder fails: a real OSError, in the writer
    r = shots.render_shot(scene, out / "f.####.exr", [1, 2, 3], cache=False, progress=False, write_behind=True)
    bad = {x.frame: x for x in r.failed}
    assert list(bad) == [2] and "EXR write failed" in bad[2].message and "Is a directory" in bad[2].message
    with pytest.raises(Exception, match=r"1 of 3 frames failed: 2"):
        r.raise_for_failures()
    from hairpass.scene import load

    sc = load(scene)
    assert shots.check_complete(out / "f.0001.exr", sc) == "" and shots.check_complete(out / "f.0003.exr", sc) == ""
    assert sorted(os.listdir(out)) == ["f.0001.exr", "f.0002.exr", "f.0003.exr"]   # no temporary left
    os.rmdir(out / "f.0002.exr")
    again = shots.render_shot(scene, out / "f.####.exr", [1, 2, 3], resume=True, cache=False, progress=False)
    assert again.skipped == [1, 3] and [x.frame for x in again.results] == [2] and again.ok


def layers(seed, size=(270, 480)):
    rng = np.random.default_rng(seed)
    return {"": rng.random((*size, 4), np.float32), "position": rng.random((*size, 3), np.float32),
            "depth": rng.random((*size, 1), np.float32)}


def test_the_writer_writes_the_bytes_exr_write_writes(tmp_path):
    L = layers(0, (30, 50))
    # as the renderer's hair layers: views of one array (one of them flipped), sent whole
    hair = np.random.default_rng(1).random((30, 50, 9), np.float32)
    L.update({"colour": hair[..., 0:3], "shadow_key": hair[::-1, :, 3:4], "tangent": hair[..., 5:8]})
    L["position"] = np.ascontiguousarray(np.random.default_rng(1).random((30, 50, 5), np.float32))[..., 1:4]
    L["v"] = np.random.default_rng(2).random((30, 50, 1)).astype(np.float64)   # not float32: copied by plane
    meta = {"frame": 7, "worldToCamera": np.eye(4, dtype=np.float32)}
    with WriteBehind() as w:
        w.submit(tmp_path / "a.exr", L, meta, half={"R", "G", "B"}, key="a")
        w.submit(tmp_path / "b.exr", L, meta, compression="piz", key="b")
        # the renderer's window: the layers placed in a larger picture
        w.submit(tmp_path / "c.exr", L, meta, offset=(7, 3), size=(80, 40), key="c")
        (a, b, c) = w.drain()
    assert a.ok and b.ok and c.ok and a.half == ("B", "G", "R") and b.half == ()
    exr.write(tmp_path / "ref_a.exr", L, meta, half={"R", "G", "B"})
    exr.write(tmp_path / "ref_b.exr", L, meta, compression="piz")
    exr.write(tmp_path / "ref_c.exr", L, meta, offset=(7, 3), size=(80, 40))
    for name in "abc":
        assert (tmp_path / f"{name}.exr").read_bytes() == (tmp_path / f"ref_{name}.exr").read_bytes(), name


def test_a_killed_writer_never_reports_a_missing_file_done_and_is_started_again(tmp_path):
    with WriteBehind() as w:
        w.submit(tmp_path / "1.exr", layers(1), key=1)
        os.kill(w._proc.pid, signal.SIGKILL)          # mid-write, or just after: either way the truth
        (one,) = w.drain()
        assert one.ok == (tmp_path / "1.exr").exists()
        if not one.ok:
            assert "writer process died" in one.message
        w.submit(tmp_path / "2.exr", layers(2), key=2)    # a new writer takes over
        (two,) = w.drain()
        assert two.ok and w.started == 2
    np.testing.assert_array_equal(exr.read(tmp_path / "2.exr").layers["depth"], layers(2)["depth"])
    if one.ok:
        np.testing.assert_array_equal(exr.read(tmp_path / "1.exr").layers["depth"], layers(1)["depth"])


DIES = """
import os, sys
import numpy as np
from hairpass.shots.writer import WriteBehind
rng = np.random.default_rng(3)
w = WriteBehind()
w.submit(sys.argv[1], {"": rng.random((270, 480, 4), np.float32)}, {"frame": 1}, key=1)
print(w._proc.pid, flush=True)
os._exit(0)   # the render process dies with the frame handed over, never waiting for it
"""


def test_a_frame_handed_over_is_still_written_when_the_render_process_dies(tmp_path):
    import subprocess
    import sys
    import time

    out = tmp_path / "f.0001.exr"
    r = subprocess.run([sys.executable, "-c", DIES, str(out)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    writer = int(r.stdout.split()[0])
    for _ in range(200):   # the orphaned writer finishes the frame, then sees its pipe closed and exits
        try:
            os.kill(writer, 0)
        except ProcessLookupError:
            break
        time.sleep(0.05)
    else:
        pytest.fail("the writer outlived its render process by 10 s")
    want = np.random.default_rng(3).random((270, 480, 4), np.float32)
    np.testing.assert_array_equal(exr.read(out).layers[""], want)
    assert os.listdir(tmp_path) == ["f.0001.exr"]
