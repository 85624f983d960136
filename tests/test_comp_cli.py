"""``hairpass comp``: the preset and graph files over frame ranges, progress, EXRs exrheader reads."""

import json
import subprocess

import numpy as np

from comp.synthetic import expected, passes
from conftest import run_cli
from hairpass import exr

LIGHTS = ("key", "fill")


def _frames(tmp_path, frames=(1, 2, 3)):
    out = {}
    for f in frames:
        out[f] = passes(12, 16, LIGHTS, seed=f)
        exr.write(tmp_path / f"out.{f:04d}.exr", out[f])
    return out


def test_preset_over_a_frame_range(tmp_path):
    L = _frames(tmp_path)
    code, out, err = run_cli("comp", "--preset", "shake", "-i", tmp_path / "out.####.exr",
                             "-o", tmp_path / "comp.####.exr", "--frames", "1-3", "--save-graph",
                             tmp_path / "graph.json", "--png", tmp_path / "comp.####.png")
    assert code == 0, err
    assert "3/3" not in err and "it/s" not in err  # stderr is no terminal here: no progress bar in the log
    for f in (1, 2, 3):
        got = exr.read(tmp_path / f"comp.{f:04d}.exr").layers[""]
        np.testing.assert_allclose(got, expected(L[f], LIGHTS), atol=1e-6)
        hdr = subprocess.run(["exrheader", str(tmp_path / f"comp.{f:04d}.exr")], capture_output=True, text=True)
        assert hdr.returncode == 0 and "R, 32-bit floating-point" in hdr.stdout
        assert (tmp_path / f"comp.{f:04d}.png").stat().st_size > 0
    # the saved graph runs the same
    code, _, err = run_cli("comp", tmp_path / "graph.json", "-o", tmp_path / "again.####.exr", "--frames", "2",
                           "--no-progress")
    assert code == 0, err
    np.testing.assert_array_equal(exr.read(tmp_path / "again.0002.exr").layers[""],
                                  exr.read(tmp_path / "comp.0002.exr").layers[""])
    assert json.loads((tmp_path / "graph.json").read_text())["output"] == "over"


def test_set_changes_a_parameter(tmp_path):
    L = _frames(tmp_path, (1,))[1]
    code, _, err = run_cli("comp", "--preset", "shake", "-i", tmp_path / "out.0001.exr", "-o", tmp_path / "c.exr",
                           "--set", "bright_key.value=1", "--set", "bright_fill.value=1", "--no-progress")
    assert code == 0, err
    A = L[""][..., 3:]
    un = {k: np.divide(L[k], A, out=np.zeros_like(L[k]), where=A > 0) for k in L if k}
    hair = sum(un[f"diffuse_{l}"] * un["colour"] + un[f"specular_{l}"] for l in LIGHTS) * A
    skin = sum(L[f"skin_{l}"] * (1 - L[f"skin_shadow_{l}"]) for l in LIGHTS)
    np.testing.assert_allclose(exr.read(tmp_path / "c.exr").layers[""][..., :3], hair + skin * (1 - A), atol=1e-5)


def test_zstd_passes_in_and_out_on_one_thread(tmp_path):
    L = passes(70, 16, LIGHTS, seed=5)  # taller than a strip
    exr.write(tmp_path / "out.0001.exr", L, compression="zstd")
    code, _, err = run_cli("comp", "--preset", "shake", "-i", tmp_path / "out.0001.exr", "-o", tmp_path / "c.exr",
                           "--compression", "zstd", "--threads", "1", "--no-progress")
    assert code == 0, err
    import OpenEXR  # (Debian's exrheader, OpenEXR 3.1, cannot read ZSTD: the reason it is not the default)

    assert OpenEXR.File(str(tmp_path / "c.exr"), header_only=True).parts[0].header["compression"] == \
        OpenEXR.ZSTD_COMPRESSION
    np.testing.assert_allclose(exr.read(tmp_path / "c.exr").layers[""], expected(L, LIGHTS), atol=1e-6)


def test_errors_are_one_line(tmp_path):
    _frames(tmp_path, (1,))
    cases = [
        (("comp", "-o", tmp_path / "x.exr"), "give a graph file or --preset"),
        (("comp", "--preset", "shake", "-o", tmp_path / "x.exr"), "needs the passes"),
        (("comp", "--preset", "shake", "-i", tmp_path / "out.####.exr", "-o", tmp_path / "x.exr"),
         "frame pattern but no frame"),
        (("comp", "--preset", "shake", "-i", tmp_path / "out.0001.exr", "-o", tmp_path / "x.exr", "--set", "nope"),
         "NODE.PARAM=VALUE"),
        (("comp", "--preset", "shake", "-i", tmp_path / "out.0001.exr", "-o", tmp_path / "x.exr",
          "--set", "bright_key.value=-2"), "node 'bright_key' (Brightness): parameter 'value'"),
        (("comp", tmp_path / "missing.json", "-o", tmp_path / "x.exr"), "no such graph file"),
        (("comp", "--preset", "shake", "-i", tmp_path / "out.0001.exr", "-o", tmp_path / "x.exr",
          "--compression", "dwaa"), "--compression dwaa: use a lossless one"),
        (("comp", "--preset", "shake", "-i", tmp_path / "out.0001.exr", "-o", tmp_path / "x.exr",
          "--threads", "0"), "--threads 0"),
    ]
    for argv, msg in cases:
        code, _, err = run_cli(*argv)
        assert code != 0 and msg in err and err.count("\n") == 1, (argv, err)
    assert not (tmp_path / "x.exr").exists()


def test_frames_on_a_local_farm_are_the_serial_frames(tmp_path, monkeypatch):
    _frames(tmp_path, (1, 2, 3))
    monkeypatch.chdir(tmp_path)  # relative paths: the workers get them made absolute
    code, _, err = run_cli("comp", "--preset", "shake", "-i", "out.####.exr", "-o", "serial.####.exr",
                           "--frames", "1-3", "--no-progress")
    assert code == 0, err
    code, _, err = run_cli("comp", "--preset", "shake", "-i", "out.####.exr", "-o", "farm.####.exr",
                           "--png", "farm.####.png", "--frames", "1-3", "--workers", "2")
    assert code == 0, err
    for f in (1, 2, 3):
        assert (tmp_path / f"farm.{f:04d}.exr").read_bytes() == (tmp_path / f"serial.{f:04d}.exr").read_bytes()
        assert (tmp_path / f"farm.{f:04d}.png").stat().st_size > 0
    # a frame that fails is named, and the others are still written
    (tmp_path / "out.0002.exr").write_bytes(b"not an exr")
    code, _, err = run_cli("comp", "--preset", "shake", "-i", "out.####.exr", "-o", "again.####.exr",
                           "--frames", "1-3", "--workers", "2", "--no-progress")
    assert code != 0 and "1 of 3 frames failed: frame 2" in err
    assert (tmp_path / "again.0001.exr").exists() and (tmp_path / "again.0003.exr").exists()
    assert not (tmp_path / "again.0002.exr").exists()


def _hairpass(*argv):
    """``hairpass`` in a process of its own, its stderr a pipe (a farm's log), not a terminal."""
    import sys

    r = subprocess.run([sys.executable, "-m", "hairpass.cli", *map(str, argv)], capture_output=True, text=True)
    return r.returncode, r.stdout, r.stderr


def test_a_log_gets_plain_lines_not_a_bar(tmp_path):
    _frames(tmp_path, (1, 2))
    code, _, err = _hairpass("-v", "comp", "--preset", "shake", "-i", tmp_path / "out.####.exr",
                             "-o", tmp_path / "comp.####.exr", "--frames", "1-2")
    assert code == 0, err
    assert "\r" not in err and "%|" not in err
    assert "frame 1:" in err and "frame 2:" in err and "comp.0002.exr" in err
    code, _, err = _hairpass("-v", "comp", "--preset", "shake", "-i", tmp_path / "out.0001.exr",
                             "-o", tmp_path / "still.exr")
    assert code == 0, err
    assert "still:" in err and "frame None" not in err


def test_a_misspelt_set_node_lists_the_nodes(tmp_path):
    _frames(tmp_path, (1,))
    code, _, err = run_cli("comp", "--preset", "shake", "-i", tmp_path / "out.0001.exr", "-o",
                           tmp_path / "c.exr", "--set", "brite_key.value=1")
    assert code == 1 and err.count("\n") == 1
    assert "no node 'brite_key'" in err and "bright_key" in err and "read" in err
