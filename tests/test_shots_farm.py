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
    for attempt in range(3):
        # same code, same bytes: if the checkout's sources change under the test (they are shared), again
        run = tmp_path / f"run{attempt}"
        serial = shots.render_shot(scene, run / "serial" / "f.####.exr", [1, 2, 3, 4], cache=False,
                                   progress=False)
        farmed = shots.render_shot(scene, run / "farm" / "f.####.exr", [1, 2, 3, 4], workers=2,
                                   cache=":memory:", progress=False)
        stable = not (serial.changed or farmed.changed) and serial.code == farmed.code
        if stable:
            break
    assert stable, f"the sources kept changing during the test: {serial.changed + farmed.changed}"
    assert serial.ok and farmed.ok, [r.message for r in farmed.failed]
    assert [r.frame for r in farmed.results] == [1, 2, 3, 4]
    assert {r.code for r in serial.results + farmed.results} == {serial.code}  # every frame by the same code
    for f in (1, 2, 3, 4):
        a = (run / "serial" / f"f.{f:04d}.exr").read_bytes()
        b = (run / "farm" / f"f.{f:04d}.exr").read_bytes()
        assert a == b, f"frame {f} differs between the serial run and the farm"
    here = f"{os.uname().nodename}:{os.getpid()}"
    workers = {r.worker for r in farmed.results}
    assert here not in workers and 1 <= len(workers) <= 2  # rendered in the worker processes
    # each worker process opened one context and kept it for all its frames
    for w in workers:
        assert len({r.context for r in farmed.results if r.worker == w}) == 1
    assert sorted(p.name for p in (run / "farm").iterdir()) == [f"f.{f:04d}.exr" for f in (1, 2, 3, 4)]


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


def test_a_local_farm_leaves_port_8787_alone():
    """No dashboard unless asked: the scheduler's HTTP server takes a free loopback port, so a port 8787
    already in use (another farm, a notebook's cluster) gives no warning."""
    import socket
    import warnings

    taken = socket.socket()
    try:
        taken.bind(("127.0.0.1", 8787))
        taken.listen(1)
    except OSError:
        pass  # someone else holds it: just as good
    try:
        with warnings.catch_warnings(record=True) as seen:
            warnings.simplefilter("always")
            with farm.client(workers=1) as c:
                http = c.cluster.scheduler.http_server
                assert http.port != 8787 and http.address == "127.0.0.1"
                assert farm.dashboard_link(c) == "" or "8787" not in farm.dashboard_link(c)
        assert not [w for w in seen if "already in use" in str(w.message)]
    finally:
        taken.close()


def test_dashboard_without_bokeh_is_a_clear_error():
    import importlib.util

    from hairpass.errors import HairpassError

    if importlib.util.find_spec("bokeh") is not None:
        pytest.skip("bokeh is installed: the dashboard would start")
    with pytest.raises(HairpassError, match="--dashboard needs the bokeh package"):
        with farm.client(workers=1, dashboard=True):
            pass
