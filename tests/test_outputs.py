"""Files the farm can read (issue 18): every writer's file gets the mode the umask gives (0644 under
0022, not mkstemp's 0600); a killed writer leaves nothing the next run trips on; a full disk is a clean
error and the file already there stays whole."""

import errno
import os
import signal
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from test_groom_helpers import grid

from conftest import run_cli
from hairpass import controlfile, exr, files, hairfile, obj, rib, usd
from hairpass.errors import HairpassError, OutputError
from hairpass.groom import groom
from hairpass.interpolate import interpolate, synthetic


@pytest.fixture
def umask():
    """Run the test under a umask of its choosing (the one before is put back)."""
    before = os.umask(0o022)
    try:
        yield lambda m: os.umask(m)
    finally:
        os.umask(before)


def mode(p) -> int:
    return stat.S_IMODE(os.stat(p).st_mode)


@pytest.fixture(scope="module")
def ch():
    return groom(grid(4), {"groom": {"density": 200.0}, "guard": {"density": 50.0}})


def _writers(tmp_path, ch):
    """Every writer of the project, each once: (name, the file it wrote)."""
    from comp import fileformat, presets
    from comp.nodes.io import write_preview
    from hairpass.image import write_srgb_png
    from hairpass.shots.cache import HairCache

    hairs = interpolate(ch)
    out = []

    def did(name, path):
        out.append((name, Path(path)))

    controlfile.write(tmp_path / "c.xml", ch); did("control XML", tmp_path / "c.xml")
    controlfile.write(tmp_path / "c.hpc", ch); did("control compact", tmp_path / "c.hpc")
    obj.write(tmp_path / "skin.obj", grid(4)); did("OBJ", tmp_path / "skin.obj")
    rib.write(tmp_path / "h.rib", hairs); did("RIB", tmp_path / "h.rib")
    rib.write(tmp_path / "h.rib.gz", hairs); did("RIB gzip", tmp_path / "h.rib.gz")
    usd.write(tmp_path / "h.usda", hairs); did("USD", tmp_path / "h.usda")
    usd.write(tmp_path / "h.usdc", hairs); did("USD crate", tmp_path / "h.usdc")
    hairfile.write(tmp_path / "h.hair", hairs); did("HAIR", tmp_path / "h.hair")
    from comp.synthetic import passes
    layers = passes(12, 16, ("key",), seed=1)
    exr.write(tmp_path / "p.exr", layers); did("EXR", tmp_path / "p.exr")
    write_srgb_png(tmp_path / "s.png", np.zeros((4, 4, 3), np.float32)); did("PNG (sRGB)", tmp_path / "s.png")
    write_preview(np.zeros((4, 4, 4), np.float32), tmp_path / "c.png"); did("PNG (comp preview)", tmp_path / "c.png")
    g = presets.shake(str(tmp_path / "p.exr"))
    fileformat.save(g, tmp_path / "g.json"); did("comp graph", tmp_path / "g.json")
    cache = HairCache(tmp_path / "cache")
    cache.put("ab" + "0" * 62, hairs); did("hair cache entry", cache.path("ab" + "0" * 62))
    code, _, err = run_cli("review", tmp_path, "-o", tmp_path / "review.html", "--sheet", tmp_path / "sheet.png",
                           "--no-mix")
    assert code == 0, err
    did("review page", tmp_path / "review.html"); did("contact sheet", tmp_path / "sheet.png")
    code, _, err = run_cli("interpolate", tmp_path / "c.xml", "-o", tmp_path / "h.npz")
    assert code == 0, err
    did("interpolate .npz", tmp_path / "h.npz")
    return out


@pytest.mark.parametrize("mask, want", [(0o022, 0o644), (0o027, 0o640), (0o002, 0o664)])
def test_every_writer_gives_the_umasks_mode(tmp_path, ch, umask, mask, want):
    umask(mask)
    for name, p in _writers(tmp_path, ch):
        assert mode(p) == want, f"{name}: {p.name} is {oct(mode(p))}, the umask {oct(mask)} gives {oct(want)}"
    assert not list(tmp_path.rglob("*.part*"))


def test_render_and_groom_outputs_are_readable_by_the_farm(tmp_path, umask):
    from test_shots import make_shot

    umask(0o022)
    scene = make_shot(tmp_path / "in", frames=(1,))
    code, _, err = run_cli("render", scene, "-o", tmp_path / "out" / "f.####.exr", "--frames", "1",
                           "--cache", tmp_path / "cache")
    assert code == 0, err
    made = [tmp_path / "out" / "f.0001.exr"] + [p for p in (tmp_path / "cache").rglob("*") if p.is_file()]
    assert len(made) >= 2   # the frame and its cached hairs (and shadow maps)
    for p in made:
        assert mode(p) == 0o644, (p, oct(mode(p)))
    obj.write(tmp_path / "skin.obj", grid(4))
    code, out, err = run_cli("groom", tmp_path / "skin.obj", "-o", tmp_path / "c.xml", "--preview", tmp_path / "g.png")
    assert code == 0, err
    assert mode(tmp_path / "c.xml") == 0o644 and mode(tmp_path / "g.png") == 0o644
    # and the command says what it made, guard hairs too (on by default)
    assert "wrote" in out and "c.xml" in out and "guard hairs" in out and "the default" in out and "g.png" in out


# ----------------------------------------------------------------------------------------- .part files

KILL_MID_WRITE = """
import os, signal, sys
from hairpass.files import atomic_path
with atomic_path(sys.argv[1], suffix=".exr") as tmp:
    tmp.write_bytes(b"v/1\\x01 half of a frame")
    os.kill(os.getpid(), signal.SIGKILL)
"""


def _kill_mid_write(path):
    r = subprocess.run([sys.executable, "-c", KILL_MID_WRITE, str(path)], capture_output=True)
    assert r.returncode == -signal.SIGKILL
    parts = list(Path(path).parent.glob(f".{Path(path).stem}.*.part.exr"))
    assert len(parts) == 1 and f".{os.getpid()}@" not in parts[0].name   # the dead writer's, named as its
    return parts[0]


def test_the_next_run_deletes_the_parts_a_killed_render_left(tmp_path):
    from test_shots import make_shot

    scene = make_shot(tmp_path / "in", frames=(1, 2))
    out = tmp_path / "out" / "f.####.exr"
    (tmp_path / "out").mkdir()
    left = [_kill_mid_write(files.frame_path(out, f)) for f in (1, 2)]
    code, _, err = run_cli("render", scene, "-o", out, "--frames", "1-2", "--no-cache")
    assert code == 0, err
    assert not any(p.exists() for p in left)
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["f.0001.exr", "f.0002.exr"]


def test_a_real_render_killed_then_run_again_leaves_only_whole_frames(tmp_path):
    """SIGKILL a real `hairpass render` as soon as it has a part file, run the same command again."""
    import time

    from test_shots import make_shot

    scene = make_shot(tmp_path / "in", frames=(1, 2, 3))
    out = tmp_path / "out"
    argv = [sys.executable, "-m", "hairpass.cli", "render", str(scene), "-o", str(out / "f.####.exr"),
            "--frames", "1-3", "--no-cache"]
    p = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.time()
    while p.poll() is None and time.time() - t0 < 120:
        if out.is_dir() and any(".part" in n for n in os.listdir(out)):
            break
        time.sleep(0.001)
    p.kill()
    p.wait()
    if out.is_dir() and not any(".part" in n for n in os.listdir(out)):
        _kill_mid_write(out / "f.0002.exr")   # the kill missed the write: leave a part the same way
    r = subprocess.run(argv + ["--resume"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert sorted(os.listdir(out)) == ["f.0001.exr", "f.0002.exr", "f.0003.exr"]


def test_parts_of_writers_still_running_are_left_alone(tmp_path):
    target = tmp_path / "a.exr"
    alive = tmp_path / f".a.1@{files._HOST}~xyz.part.exr"    # pid 1 is always alive
    other = tmp_path / ".a.12345@another-host~xyz.part.exr"  # another machine's: left a day
    old = tmp_path / ".a.abcdefgh.part.exr"                   # hairpass before part names had owners
    for p in (alive, other, old):
        p.write_bytes(b"x")
    os.utime(old, (0, 0))
    gone = files.remove_stale_parts(target, ".exr")
    assert gone == [old] and alive.exists() and other.exists()


# ------------------------------------------------------------------------------------------ a full disk

def test_a_full_disk_is_a_clean_error_and_the_old_frame_stays(tmp_path, monkeypatch):
    import OpenEXR

    layers = {"": np.ones((8, 8, 4), np.float32)}
    target = tmp_path / "f.exr"
    exr.write(target, layers)
    before = target.read_bytes()
    real = OpenEXR.File

    class Full(real):
        def write(self, path):   # half the file, then the disk is full
            Path(path).write_bytes(before[: len(before) // 2])
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(OpenEXR, "File", Full)
    with pytest.raises(OutputError) as e:
        exr.write(target, {"": np.zeros((8, 8, 4), np.float32)})
    msg = str(e.value)
    assert "f.exr" in msg and "no space left on the device" in msg and "untouched" in msg and "\n" not in msg
    assert isinstance(e.value, HairpassError) and isinstance(e.value, OSError) and e.value.errno == errno.ENOSPC
    assert target.read_bytes() == before and list(tmp_path.iterdir()) == [target]


def test_a_full_disk_during_a_command_is_one_line(tmp_path, monkeypatch):
    obj.write(tmp_path / "skin.obj", grid(4))
    code, _, _ = run_cli("groom", tmp_path / "skin.obj", "-o", tmp_path / "c.xml")
    before = (tmp_path / "c.xml").read_bytes()
    class Full:   # a file whose disk fills after the first piece
        def __init__(self, path, *a, **kw):
            self.f = open(path, *a, **kw)
            self.written = 0

        def write(self, text):
            if self.written:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            self.written += self.f.write(text)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.f.close()

    monkeypatch.setattr(controlfile, "open", Full, raising=False)
    code, _, err = run_cli("groom", tmp_path / "skin.obj", "-o", tmp_path / "c.xml")
    assert code == 1
    assert err.count("\n") == 1 and "c.xml: cannot write it: no space left on the device" in err
    assert (tmp_path / "c.xml").read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.xml", "skin.obj"]


@pytest.fixture
def small_disk(tmp_path):
    """A 256 KiB tmpfs (needs root and CAP_SYS_ADMIN, as a CI container has; else skipped)."""
    disk = tmp_path / "disk"
    disk.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(disk)], capture_output=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here ({r.stderr.decode().strip() or r.returncode})")
    try:
        yield disk
    finally:
        subprocess.run(["umount", "-l", str(disk)], capture_output=True)


def test_a_really_full_disk(small_disk):
    """The same on a file system that is full: the write fails with ENOSPC in OpenEXR itself."""
    target = small_disk / "f.exr"
    rng = np.random.default_rng(0)
    exr.write(target, {"": rng.random((16, 16, 4), np.float32)}, compression="none")
    before = target.read_bytes()
    (small_disk / "filler").write_bytes(b"\0" * (256 * 1024 - len(before) - 8 * 1024))
    with pytest.raises(OutputError) as e:
        exr.write(target, {"": rng.random((128, 128, 4), np.float32)}, compression="none")
    assert "f.exr" in str(e.value) and "\n" not in str(e.value)
    assert target.read_bytes() == before
    assert sorted(p.name for p in small_disk.iterdir()) == ["f.exr", "filler"]
    # text writers too (the control file, a graph)
    from comp import fileformat, presets
    (small_disk / "filler").write_bytes(b"\0" * (256 * 1024 - len(before) - 4096))
    with pytest.raises(OutputError, match="no space left on the device"):
        controlfile.write(small_disk / "c.xml", groom(grid(8), {"guard": {"density": 0.0}}))
    assert sorted(p.name for p in small_disk.iterdir()) == ["f.exr", "filler"]
