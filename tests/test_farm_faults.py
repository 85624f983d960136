"""Farm faults (issue 18) on a real Dask LocalCluster: a worker killed while it writes a frame loses no
frame — the frame is rendered again by another worker, whole, and the dead writer's part is gone."""

import os
import signal
import sys
from pathlib import Path

import pytest

from hairpass import exr, shots
from hairpass.shots.frames import check_complete, render_task
from test_shots import make_shot


def killed_while_writing(scene_path, frame, out_path, cache_folder, cache_max_bytes=None):
    """render_task, except that the first time frame 2 runs its worker is SIGKILLed half-way through
    writing the EXR (as the OOM killer or a pre-empted farm node would)."""
    from hairpass import files

    marker = Path(out_path).with_name("killed")
    if frame == 2 and not marker.exists():
        marker.parent.mkdir(parents=True, exist_ok=True)
        marker.write_text(str(os.getpid()))
        with files.atomic_path(out_path, suffix=".exr") as tmp:
            tmp.write_bytes(b"v/1\x01" + b"\0" * 1000)
            os.kill(os.getpid(), signal.SIGKILL)
    return render_task(scene_path, frame, out_path, cache_folder, cache_max_bytes)


@pytest.fixture
def by_value():
    import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    yield
    cloudpickle.unregister_pickle_by_value(sys.modules[__name__])


def test_a_worker_killed_mid_write_loses_no_frame(tmp_path, by_value):
    scene = make_shot(tmp_path / "in", frames=(1, 2, 3))
    out = tmp_path / "out"
    res = shots.render_shot(scene, out / "f.####.exr", [1, 2, 3], workers=2, cache=False, progress=False,
                            task=killed_while_writing)
    assert (out / "killed").exists()   # a worker did die writing frame 2
    assert res.ok, [r.message for r in res.failed]
    assert [r.frame for r in res.results] == [1, 2, 3]
    died = int((out / "killed").read_text())
    assert res.results[1].worker.split(":")[1] != str(died)   # another process rendered it again
    loaded = shots.frames._scene(str(scene))
    for f in (1, 2, 3):
        assert check_complete(out / f"f.{f:04d}.exr", loaded) == ""
    # the retry's write cleared the dead worker's part: only whole frames (and the test's marker) are left
    assert sorted(os.listdir(out)) == ["f.0001.exr", "f.0002.exr", "f.0003.exr", "killed"]
    # and the frame is the frame: the same pixels as a serial render
    serial = shots.render_shot(scene, tmp_path / "serial" / "f.####.exr", [2], cache=False, progress=False)
    assert serial.ok
    a, b = exr.read(out / "f.0002.exr").layers, exr.read(tmp_path / "serial" / "f.0002.exr").layers
    assert sorted(a) == sorted(b) and all((a[k] == b[k]).all() for k in a)
