"""The render farm on a Dask LocalCluster (worker processes on loopback): same bytes as a serial run,
one EGL context per worker, and a worker that dies has its frame rendered elsewhere."""

import os
import sys
from pathlib import Path

import pytest

from hairpass import shots
from hairpass.shots import farm
from hairpass.shots.frames import FrameResult
from test_shots import make_shot


def test_two_workers_give_byte_identical_exrs(tmp_path):
    scene = make_shot(tmp_path / "in")
    serial = shots.render_shot(scene, tmp_path / "serial" / "f.####.exr", [1, 2, 3, 4], cache=False,
                               progress=False)
    farmed = shots.render_shot(scene, tmp_path / "farm" / "f.####.exr", [1, 2, 3, 4], workers=2,
                               cache=":memory:", progress=False)
    assert serial.ok and farmed.ok, [r.message for r in farmed.failed]
    assert [r.frame for r in farmed.results] == [1, 2, 3, 4]
    for f in (1, 2, 3, 4):
        a = (tmp_path / "serial" / f"f.{f:04d}.exr").read_bytes()
        b = (tmp_path / "farm" / f"f.{f:04d}.exr").read_bytes()
        assert a == b, f"frame {f} differs between the serial run and the farm"
    here = f"{os.uname().nodename}:{os.getpid()}"
    workers = {r.worker for r in farmed.results}
    assert here not in workers and 1 <= len(workers) <= 2  # rendered in the worker processes
    # each worker process opened one context and kept it for all its frames
    for w in workers:
        assert len({r.context for r in farmed.results if r.worker == w}) == 1
    assert sorted(p.name for p in (tmp_path / "farm").iterdir()) == [f"f.{f:04d}.exr" for f in (1, 2, 3, 4)]


def die_once(marker: str, frame: int) -> FrameResult:
    """A task that kills its worker process the first time frame 2 runs (as a crash or OOM kill would)."""
    m = Path(marker)
    if frame == 2 and not m.exists():
        m.write_text(str(os.getpid()))
        os._exit(1)
    return FrameResult(frame, "", True, worker=str(os.getpid()))


def always_die(marker: str, frame: int) -> FrameResult:
    os._exit(1)


@pytest.fixture
def by_value():
    """Send this module's task functions to the workers by value (the workers cannot import tests/)."""
    import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    yield
    cloudpickle.unregister_pickle_by_value(sys.modules[__name__])


def test_a_dead_workers_frame_is_rendered_elsewhere(tmp_path, by_value):
    marker = tmp_path / "died"
    done = {}
    with farm.client(workers=2) as c:
        farm.run(c, die_once, [(str(marker), f) for f in (1, 2, 3)], lambda job, r: done.__setitem__(job[1], r),
                 lambda job, msg: FrameResult(job[1], "", False, message=msg))
    assert marker.exists()  # a worker did die on frame 2
    assert sorted(done) == [1, 2, 3] and all(r.ok for r in done.values())
    assert done[2].worker != marker.read_text()  # another process finished it


def test_a_frame_that_kills_every_worker_is_reported(tmp_path, by_value):
    import dask

    done = {}
    with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
        with farm.client(workers=1) as c:
            farm.run(c, always_die, [(str(tmp_path), 5)], lambda job, r: done.__setitem__(job[1], r),
                     lambda job, msg: FrameResult(job[1], "", False, message=msg))
    assert not done[5].ok and "KilledWorker" in done[5].message


def test_no_scheduler_is_a_clear_error(tmp_path):
    from hairpass.errors import HairpassError

    with pytest.raises(HairpassError, match="cannot reach the Dask scheduler at tcp://127.0.0.1:1"):
        with farm.client(scheduler="tcp://127.0.0.1:1", timeout="2s"):
            pass
