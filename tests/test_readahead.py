"""Control files read ahead by a reader process forked at start-up (hairpass.readahead): what the
process takes is what it would have read itself, field for field; a file changed since it was asked
for, a file the reader could not read and a reader that died are all read by the process itself, with
the same result or the same error; nothing is forked from a process with threads, but a reader forked
before them serves later frames; and a render reading ahead writes the same pixels as one that does
not, a still or a range.

Each case runs in a fresh interpreter (one thread, as the ``hairpass`` command is when it forks): the
test process itself runs EGL's threads, where the read-ahead rightly refuses to fork."""

import json
import os
import pickle
import subprocess
import sys

import numpy as np
import pytest
from test_controlfile import assert_same
from test_shots import SCENE, mesh, sphere

from hairpass import controlfile, exr, obj
from hairpass.errors import InputError
from hairpass.interpolate import synthetic

CASE = r"""
import os, pickle, signal, sys, threading
from hairpass import readahead
case, out, paths = sys.argv[1], sys.argv[2], sys.argv[3:]
res = {}
if case == "threads":
    stop = threading.Event()
    t = threading.Thread(target=stop.wait)
    t.start()
    res["started"] = readahead.start(paths)
    stop.set()
    t.join()
elif case == "cached":   # the scene's [hair] control file, its hairs already in a cache folder
    from hairpass import render, shots
    from hairpass.scene import load
    from hairpass.shots import cache
    scene = load(paths[0])
    c = cache.HairCache(paths[1])
    res["started_nocache"] = shots.read_ahead(scene, None, None)
    readahead.cancel()
    res["started_empty"] = shots.read_ahead(scene, None, paths[1])
    readahead.cancel()
    c.hairs(scene, None, render.load_hairs)   # now the cache holds them
    res["started_cached"] = shots.read_ahead(scene, None, paths[1])
else:
    later = paths[-1] if case == "later" else None   # asked for once the process runs threads
    paths = paths[:-1] if later else paths
    res["started"] = readahead.start(paths)
    pid = readahead._reader.pid
    if case == "changed":   # the file replaced after the fork: another size, another time
        with open(paths[0], "rb") as f:
            data = f.read()
        with open(paths[0], "wb") as f:
            f.write(data + b"\n")
    if case == "killed":
        os.kill(pid, signal.SIGKILL)
    got = []
    for p in reversed(paths):   # not in the order read: the first one's result waits for its turn
        try:
            got.append(("ok", readahead.read_control(p)))
        except Exception as e:
            got.append(("error", f"{type(e).__name__}: {e}"))
    res["got"] = got[::-1]
    if later:   # the same reader serves a later request, asked for from a process with a second thread
        stop = threading.Event()
        t = threading.Thread(target=stop.wait)
        t.start()
        res["asked"] = readahead.start([later])   # what the shot loop calls for each next frame
        res["later"] = readahead.read_control(later)
        res["same_reader"] = readahead._reader is not None and readahead._reader.pid == pid
        stop.set()
        t.join()
    res["taken"] = readahead.taken

    def reaped():
        try:
            os.waitpid(pid, os.WNOHANG)
            return False
        except ChildProcessError:
            return True
    res["reaped_before_cancel"] = reaped()   # a reader that died is reaped at once; a live one serves on
    readahead.cancel()
    res["reaped"] = reaped()
with open(out, "wb") as f:
    pickle.dump(res, f)
"""


def run_case(tmp_path, case, *paths):
    out = tmp_path / f"{case}.pickle"
    # one thread, as the command runs: it keeps OpenBLAS to one (numpy's import would start its pool)
    env = {**{k: v for k, v in os.environ.items() if k != "HAIRPASS_READAHEAD"}, "OPENBLAS_NUM_THREADS": "1"}
    r = subprocess.run([sys.executable, "-c", CASE, case, str(out), *map(str, paths)], capture_output=True,
                       text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    with open(out, "rb") as f:
        return pickle.load(f)


@pytest.fixture(scope="module")
def grooms(tmp_path_factory):
    """Two different control files (XML and compact) on the same skin, and a damaged one."""
    d = tmp_path_factory.mktemp("readahead")
    P, tri = sphere(1)
    controlfile.write(d / "a.xml", synthetic.from_mesh(P, tri, density=60.0, bend=0.3))
    controlfile.write(d / "b.hpc", synthetic.from_mesh(P, tri, density=40.0, length=0.2))
    text = (d / "a.xml").read_text()
    (d / "bad.xml").write_text(text[: len(text) // 2])
    obj.write(d / "skin.obj", mesh(P, tri))
    return d


def test_what_is_taken_is_what_the_process_reads(tmp_path, grooms):
    a, b = grooms / "a.xml", grooms / "b.hpc"
    res = run_case(tmp_path, "plain", a, b)
    assert res["started"] and res["taken"] == 2
    assert not res["reaped_before_cancel"] and res["reaped"]   # it waits for more until told to stop
    for (kind, got), path in zip(res["got"], (a, b)):
        assert kind == "ok"
        assert_same(got, controlfile.read(path))
        assert got.path == str(path)   # the path as the process names it


def test_the_reader_serves_a_later_frame_once_the_process_runs_threads(tmp_path, grooms):
    """A frame range asks for frame N + 1's files while frame N renders, with llvmpipe's threads
    running: the reader forked at start-up serves them, and the same file twice is read twice."""
    a, b = grooms / "a.xml", grooms / "b.hpc"
    res = run_case(tmp_path, "later", a, b, a)
    assert res["started"] and res["asked"] and res["same_reader"] and res["taken"] == 3 and res["reaped"]
    assert_same(res["later"], controlfile.read(a))


def test_a_file_changed_since_the_fork_is_read_again(tmp_path, grooms):
    a = tmp_path / "a.xml"
    a.write_bytes((grooms / "a.xml").read_bytes())
    res = run_case(tmp_path, "changed", a)
    assert res["started"] and res["taken"] == 0
    kind, got = res["got"][0]
    assert kind == "ok"
    assert_same(got, controlfile.read(a))   # the file as it is now (the child read the one before)


def test_a_file_the_child_cannot_read_gives_the_processs_own_error(tmp_path, grooms):
    bad = grooms / "bad.xml"
    with pytest.raises(InputError) as e:
        controlfile.read(bad)
    res = run_case(tmp_path, "plain", bad, grooms / "b.hpc")
    assert res["started"] and res["taken"] == 1 and res["reaped"]
    assert res["got"][0] == ("error", f"InputError: {e.value}")
    assert_same(res["got"][1][1], controlfile.read(grooms / "b.hpc"))   # the next one still taken


def test_a_child_that_died_leaves_the_reading_to_the_process(tmp_path, grooms):
    res = run_case(tmp_path, "killed", grooms / "a.xml", grooms / "b.hpc")
    assert res["started"] and res["taken"] == 0 and res["reaped_before_cancel"]
    for (kind, got), path in zip(res["got"], (grooms / "a.xml", grooms / "b.hpc")):
        assert kind == "ok"
        assert_same(got, controlfile.read(path))


def test_no_fork_from_a_process_with_threads(tmp_path, grooms):
    assert run_case(tmp_path, "threads", grooms / "a.xml") == {"started": False}


def scene_file(folder, control="a.xml"):
    text = SCENE.format(obj="skin.obj", hair="x").replace('curves = ["x"]', f'control = "{control}"')
    (folder / "s.toml").write_text(text)
    return folder / "s.toml"


def test_only_what_the_cache_does_not_hold_is_read_ahead(tmp_path, grooms):
    res = run_case(tmp_path, "cached", scene_file(grooms), tmp_path / "cache")
    assert res == {"started_empty": True, "started_cached": False, "started_nocache": True}


@pytest.mark.parametrize("frames", [None, "1-3"])
def test_the_command_reads_ahead_and_writes_the_same_pixels(tmp_path, grooms, frames):
    """A still, and a range whose frames each have their own control file (frame 3 the same groom as
    frame 1): every file taken from the reader, the pixels those of a process reading them itself."""
    if frames is None:
        scene = scene_file(grooms)
    else:
        for f, name in ((1, "a.xml"), (2, "b.hpc"), (3, "a.xml")):
            (tmp_path / f"c.{f:04d}.xml").write_bytes((grooms / name).read_bytes())
        (tmp_path / "skin.obj").write_bytes((grooms / "skin.obj").read_bytes())
        scene = scene_file(tmp_path, "c.####.xml")
    names = ["f.exr"] if frames is None else [f"f.{f:04d}.exr" for f in (1, 2, 3)]
    outs = {}
    for ahead in ("1", "0"):
        out, st = tmp_path / ahead, tmp_path / f"stats{ahead}.json"
        r = subprocess.run([sys.executable, "-m", "hairpass.cli", "render", str(scene), "-o",
                            str(out / ("f.exr" if frames is None else "f.####.exr")), "--no-cache",
                            "--stats", str(st)] + ([] if frames is None else ["--frames", frames]),
                           capture_output=True, text=True, env={**os.environ, "HAIRPASS_READAHEAD": ahead},
                           timeout=300)
        assert r.returncode == 0, r.stderr
        assert json.loads(st.read_text())["read_ahead"] == (len(names) if ahead == "1" else 0)
        outs[ahead] = [exr.read(out / n).layers for n in names]
    for a, b in zip(outs["1"], outs["0"]):
        assert sorted(a) == sorted(b)
        for k in a:
            np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def test_a_frame_whose_input_cannot_be_read_fails_alone(tmp_path, grooms):
    """Asking ahead for a frame whose control file cannot be read (here a folder of that name, with the
    cache's key to make) raises nothing into the shot's loop: that frame fails with its reason, the
    others are rendered."""
    from hairpass import shots

    (tmp_path / "c.0001.xml").write_bytes((grooms / "a.xml").read_bytes())
    (tmp_path / "c.0002.xml").mkdir()
    (tmp_path / "c.0003.xml").write_bytes((grooms / "b.hpc").read_bytes())
    (tmp_path / "skin.obj").write_bytes((grooms / "skin.obj").read_bytes())
    scene = scene_file(tmp_path, "c.####.xml")
    res = shots.render_shot(scene, tmp_path / "out" / "f.####.exr", [1, 2, 3], cache=tmp_path / "cache",
                            progress=False)
    assert [r.frame for r in res.results if r.ok] == [1, 3]
    assert [r.frame for r in res.failed] == [2] and "c.0002.xml" in res.failed[0].message
