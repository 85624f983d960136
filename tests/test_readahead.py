"""The first frame's control files read ahead in a forked child (hairpass.readahead): what the process
takes is what it would have read itself, field for field; a file changed since the fork, a file the
child could not read and a child that died are all read by the process itself, with the same result or
the same error; nothing is forked from a process with threads; and a render reading ahead writes the
same pixels as one that does not.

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
    res["started"] = readahead.start(paths)
    pid = readahead._child.pid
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
    res["taken"] = readahead.taken
    try:   # reaped once every file was taken or the child failed
        os.waitpid(pid, os.WNOHANG)
        res["reaped"] = False
    except ChildProcessError:
        res["reaped"] = True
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
    assert res["started"] and res["taken"] == 2 and res["reaped"]
    for (kind, got), path in zip(res["got"], (a, b)):
        assert kind == "ok"
        assert_same(got, controlfile.read(path))
        assert got.path == str(path)   # the path as the process names it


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
    assert res["started"] and res["taken"] == 0 and res["reaped"]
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


def test_the_command_reads_ahead_and_writes_the_same_pixels(tmp_path, grooms):
    scene = scene_file(grooms)
    outs = {}
    for ahead in ("1", "0"):
        out, st = tmp_path / f"ahead{ahead}.exr", tmp_path / f"stats{ahead}.json"
        r = subprocess.run([sys.executable, "-m", "hairpass.cli", "render", str(scene), "-o", str(out),
                            "--no-cache", "--stats", str(st)], capture_output=True, text=True,
                           env={**os.environ, "HAIRPASS_READAHEAD": ahead}, timeout=300)
        assert r.returncode == 0, r.stderr
        assert json.loads(st.read_text())["read_ahead"] == (1 if ahead == "1" else 0)
        outs[ahead] = exr.read(out).layers
    assert sorted(outs["1"]) == sorted(outs["0"])
    for k in outs["1"]:
        np.testing.assert_array_equal(outs["1"][k], outs["0"][k], err_msg=k)
