"""The gerrycurl command: f mode on stdout, and RenderMan's RunProgram protocol in one process."""

import os
import subprocess
import sys

import numpy as np
import pytest

from hairpass import controlfile, rib
from hairpass.interpolate import counts, interpolate, synthetic
from tests.conftest import run_cli

GERRYCURL = [sys.executable, "-c", "import sys; from hairpass.gerrycurl import main; sys.exit(main())"]


@pytest.fixture(scope="module")
def control(tmp_path_factory):
    d = tmp_path_factory.mktemp("gc")
    V, F = synthetic.icosphere(1)
    ch = synthetic.from_mesh(V, F, density=60.0)
    controlfile.write(d / "controlHairs.xml", ch)
    return d / "controlHairs.xml", ch


def test_f_mode_writes_the_hairs_as_rib(control):
    path, ch = control
    r = subprocess.run(GERRYCURL + ["f", str(path)], capture_output=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith(b"##RenderMan RIB")
    got = rib.parse(r.stdout)
    want = interpolate(controlfile.read(path))
    assert np.array_equal(got.P, want.P) and np.array_equal(got.triangle_id, want.triangle_id)


def test_runprogram_answers_several_requests_each_ending_in_ff(control, tmp_path):
    path, ch = control
    requests = (f"1000 {path}\n"
                f"50 {tmp_path / 'missing.xml'}\n"
                f"1000 {path} --binary\n")
    proc = subprocess.Popen(GERRYCURL, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    out, err = proc.communicate(requests.encode(), timeout=120)
    assert proc.returncode == 0
    # the answers, split at the 0xFF ending each one (ASCII answers never hold 0xFF; a binary answer
    # may hold it inside float data, so read it with the parser, which stops at its AttributeEnd)
    first, rest = out.split(b"\xff", 1)
    assert rest.endswith(b"\xff")
    n = counts(ch).sum()
    assert len(rib.parse(first)) == n
    second, third = rest.split(b"\xff", 1)
    assert second == b"AttributeBegin\nAttributeEnd\n"        # well formed though the file is missing
    assert b"missing.xml" in err and b"no such control-hair file" in err
    third = third[:-1]
    assert third.endswith(b"AttributeEnd\n") and len(rib.parse(third)) == n


def test_runprogram_lod_from_detail(control):
    path, ch = control
    n = counts(ch).sum()
    proc = subprocess.run(GERRYCURL, input=f"{n / 2} {path} --hairs-per-pixel 1\n".encode(),
                          capture_output=True, timeout=120)
    answer = proc.stdout
    assert answer.endswith(b"\xff") and answer.count(b"\xff") == 1
    kept = len(rib.parse(answer[:-1]))
    assert 0.35 * n < kept < 0.65 * n


def test_interpolate_command_outputs(control, tmp_path):
    path, ch = control
    for name in ("h.rib", "h.rib.gz", "h.usda", "h.npz"):
        code, out, err = run_cli("interpolate", path, "-o", tmp_path / name)
        assert code == 0, err
        assert (tmp_path / name).stat().st_size > 0
    from hairpass.interpolate.cli import read_npz

    a = read_npz(tmp_path / "h.npz")
    assert np.array_equal(a.P, rib.read_curves(tmp_path / "h.rib.gz").P)
    code, out, err = run_cli("interpolate", path, "-o", tmp_path / "h.obj")
    assert code == 1 and "unknown output type" in err
