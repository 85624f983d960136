"""Start-up: the command line imports only the subcommand it runs (``hairpass render`` loads what a
render needs — its stages, imported at the top of their modules — and never the compositor, scikit-image,
colour-science, Dask or USD; the renderer itself, GL and all, only once the scene is read and its control
files are being read ahead), and ``--stats`` records where a render's time went."""

import json
import subprocess
import sys

from test_shots import make_shot

PROBE = """
import sys
from hairpass import cli
try:
    cli.build_parser(cli._subcommand(sys.argv[1:])).parse_known_args(sys.argv[1:])
except SystemExit:   # no subcommand: argparse's usage error, after building the parser
    pass
print(",".join(sorted(m for m in ("comp", "comp.batch", "skimage", "colour", "dask", "distributed", "pxr",
                                  "hairpass.shots.cli", "hairpass.review", "moderngl", "hairpass.gl",
                                  "hairpass.render") if m in sys.modules)))
"""


def loaded(*argv):
    r = subprocess.run([sys.executable, "-c", PROBE, *argv], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return r.stdout.strip().split(",") if r.stdout.strip() else []


def test_render_imports_only_the_render_command():
    assert loaded("render", "scene.toml", "-o", "out.exr") == ["hairpass.shots.cli"]
    assert loaded("-v", "render", "scene.toml", "-o", "out.exr") == ["hairpass.shots.cli"]
    assert loaded() == []                       # `hairpass --help` lists the commands, imports none
    assert "comp" in loaded("comp", "g.json", "-o", "x.exr")


def test_help_still_lists_every_command():
    from hairpass.cli import COMMANDS

    r = subprocess.run([sys.executable, "-m", "hairpass.cli", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and all(name in r.stdout for name in COMMANDS)
    r = subprocess.run([sys.executable, "-m", "hairpass.cli", "render", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "--frames" in r.stdout and "--stats" in r.stdout


def test_render_stats_file(tmp_path):
    from conftest import run_cli

    scene = make_shot(tmp_path / "in", frames=(1, 2))
    code, _, err = run_cli("render", scene, "-o", tmp_path / "f.####.exr", "--frames", "1-2", "--no-cache",
                           "--stats", tmp_path / "stats.json")
    assert code == 0, err
    st = json.loads((tmp_path / "stats.json").read_text())
    assert st["startup_s"] > 0 and [f["frame"] for f in st["frames"]] == [1, 2]
    for f in st["frames"]:
        assert f["ok"] and f["written_behind"] and f["write_seconds"] > 0
        phases = {"load_s", "plan_s", "shadow_s", "setup_s", "skin_s", "hair_s"}
        assert phases <= set(f["stats"]) and all(f["stats"][k] >= 0 for k in phases)
        # the phases are parts of the frame, one after another: they add up to no more than its total
        assert sum(f["stats"][k] for k in phases) <= f["stats"]["total_s"] + 1e-6


BLAS_PROBE = """
import os
from hairpass import cli
import numpy
print(os.environ.get("OPENBLAS_NUM_THREADS"))
"""


def test_the_command_keeps_openblas_to_one_thread_unless_told():
    """OpenBLAS's idle threads spin after each product, taking a core from llvmpipe's: the command sets
    one thread before numpy loads (its children inherit it); a value the user set is kept."""
    import os

    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    r = subprocess.run([sys.executable, "-c", BLAS_PROBE], capture_output=True, text=True, env=env)
    assert r.returncode == 0 and r.stdout.strip() == "1", r.stderr
    r = subprocess.run([sys.executable, "-c", BLAS_PROBE], capture_output=True, text=True,
                       env={**env, "OPENBLAS_NUM_THREADS": "2"})
    assert r.returncode == 0 and r.stdout.strip() == "2", r.stderr


def test_the_installed_command_leaves_without_teardown_but_with_everything_said_and_written(tmp_path):
    """``hairpass`` (cli.entry) ends with os._exit after main: the frame is complete on disk, the log's
    last line and the exit codes are there, and the exit handlers still ran."""
    from pathlib import Path

    from hairpass import shots
    from hairpass.scene import load

    exe = Path(sys.executable).with_name("hairpass")
    scene = make_shot(tmp_path / "in", frames=(1,), still=True)
    r = subprocess.run([str(exe), "-v", "render", str(scene), "-o", str(tmp_path / "a.exr"), "--no-cache"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "phases:" in r.stderr.splitlines()[-1]        # the last log line, flushed
    assert shots.check_complete(tmp_path / "a.exr", load(scene)) == ""
    r = subprocess.run([str(exe), "render", str(tmp_path / "none.toml"), "-o", str(tmp_path / "b.exr")],
                       capture_output=True, text=True)
    assert r.returncode == 1 and r.stderr.startswith("hairpass: error:") and not (tmp_path / "b.exr").exists()
    mark = tmp_path / "atexit.txt"
    code = (f"import atexit, sys; atexit.register(lambda: open({str(mark)!r}, 'w').write('ran')); "
            f"sys.argv = ['hairpass', 'render', {str(tmp_path / 'none.toml')!r}, '-o', 'c.exr']; "
            "from hairpass.cli import entry; entry()")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 1 and "none.toml" in r.stderr and mark.read_text() == "ran"
