"""Same inputs and same code, same bytes: under other thread counts, in other processes, after another
history; and a shot says which frames were rendered by other code (the one way found to break it).

The farm once gave EXRs that differed from the serial run (bench_shots, 24 frames). The cause was the
code, not the farm: the checkout is shared, the shadow stage was edited while the bench ran, and the
worker processes, started after the serial run, loaded and compiled the newer sources (shaders are
read when a program is compiled, on every frame). bench/determinism_shots.py found every stage
byte-identical across LP_NUM_THREADS 1/2/8, a Dask worker's environment, Dr.Jit and OpenEXR on one
thread, parallel processes and another frame order; these tests keep the cheap part of that.
"""

import hashlib
import os
import subprocess
import sys
from pathlib import Path

import pytest

from hairpass import shots
from hairpass.shots import frames as frames_mod
from hairpass.shots.frames import FrameResult
from test_shots import make_shot

RENDER = """
import sys
from hairpass import shots
r = shots.render_shot(sys.argv[1], sys.argv[2], [int(f) for f in sys.argv[3].split(",")], cache=False, progress=False)
r.raise_for_failures()
print(r.code if not r.changed and not r.other_code else "changed")
"""


def render_in_process(scene, out, frames, env) -> str:
    """Render in a new process; the code digest it rendered with ("changed" if its sources changed)."""
    p = subprocess.run([sys.executable, "-c", RENDER, str(scene), str(out), ",".join(map(str, frames))],
                       env={**os.environ, **env}, check=True, capture_output=True, text=True, timeout=300)
    return p.stdout.strip().splitlines()[-1]


def digest(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def test_thread_counts_and_process_history_do_not_change_the_bytes(tmp_path):
    """llvmpipe on 1 or 2 threads, a Dask worker's environment (OMP/MKL/OPENBLAS on one thread), and
    frames rendered in another order after others in the same process: the same EXR bytes."""
    scene = make_shot(tmp_path / "in", frames=(1, 2))
    variants = {"lp1": ([1, 2], {"LP_NUM_THREADS": "1"}), "lp2": ([2, 1, 2], {"LP_NUM_THREADS": "2"}),
                "dask": ([1, 2], {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
                                  "MALLOC_TRIM_THRESHOLD_": "65536"})}
    for attempt in range(3):   # the checkout is shared: only renders by one and the same code compare
        run = tmp_path / f"run{attempt}"
        codes = {d: render_in_process(scene, run / d / "f.####.exr", fr, env) for d, (fr, env) in variants.items()}
        if len(set(codes.values())) == 1 and "changed" not in codes.values():
            break
    assert len(set(codes.values())) == 1 and "changed" not in codes.values(), f"sources kept changing: {codes}"
    for f in (1, 2):
        got = {d: digest(run / d / f"f.{f:04d}.exr") for d in variants}
        assert len(set(got.values())) == 1, f"frame {f}: {got}"


def test_code_digest_covers_the_python_and_the_shaders():
    files = shots.code_files()
    assert any(k.startswith("hairpass/shadow/") for k in files) and "glsl/render_resolve.comp.glsl" in files
    assert "hairpass/shots/frames.py" in files
    assert shots.code_digest(files) == shots.code_digest(dict(files))
    edited = {**files, "glsl/shadow_lookup.glsl": "0" * 64}
    assert shots.code_digest(edited) != shots.code_digest(files)


def test_frames_rendered_by_other_code_are_named(tmp_path, caplog):
    """A worker of another version (or sources edited mid-run) gives frames that need not match: the
    shot result lists them and the log says so in one line."""
    def task(scene_path, frame, out_path, cache, cache_size):
        return FrameResult(frame, out_path, True, code="0123456789abcdef" if frame == 3 else shots.code_digest())

    scene = make_shot(tmp_path / "in", frames=(1,), still=True)
    with caplog.at_level("WARNING", logger="hairpass.shots"):
        r = shots.render_shot(scene, tmp_path / "out.####.exr", [1, 2, 3], cache=False, progress=False, task=task)
    assert r.ok and [x.frame for x in r.other_code] == [3] and r.changed == []
    assert "other hairpass code than the shot started with: 3" in caplog.text


def test_render_task_records_its_code(tmp_path):
    scene = make_shot(tmp_path / "in", frames=(1,), still=True)
    r = frames_mod.render_task(str(scene), None, str(tmp_path / "still.exr"), None)
    assert r.ok and r.code == shots.code_digest()
