"""Shared fixtures. GL tests run on the real renderer here: Mesa llvmpipe through EGL."""

import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT.parent / "shared" / "data"  # real files from outside the project (may be absent)


@pytest.fixture(scope="session")
def gl_session():
    """The process's one EGL context — the same one the stages use when given no context (a second
    standalone context would become current behind the first one's back)."""
    from hairpass.gl import shared_context

    return shared_context()


@pytest.fixture
def gl(gl_session):
    """The session's context, with no GL error pending before or after the test."""
    ctx = gl_session
    ctx.error  # clears a stale flag
    assert ctx.error == "GL_NO_ERROR"
    yield ctx
    assert ctx.error == "GL_NO_ERROR", "the test left a GL error"


@pytest.fixture
def shared_data():
    if not DATA.is_dir():
        pytest.skip("../shared/data is not beside this checkout")
    return DATA


def run_cli(*argv, check=None):
    """Run ``hairpass`` in-process; return (exit code, stdout, stderr) via capsys-free capture."""
    import io
    from contextlib import redirect_stderr, redirect_stdout

    from hairpass.cli import main

    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        try:
            code = main([str(a) for a in argv])
        except SystemExit as e:
            code = e.code
    return code, out.getvalue(), err.getvalue()


def exr_channels(path) -> dict:
    """Every channel of an EXR as float32 over its display window, read with OpenEXR's bindings alone
    (not hairpass.exr): the data window's pixels placed in it, 0 elsewhere, as the format defines."""
    import numpy as np
    import OpenEXR

    part = OpenEXR.File(str(path), separate_channels=True).parts[0]
    (x0, y0), (x1, y1) = (tuple(int(v) for v in c) for c in part.header["dataWindow"])
    (X0, Y0), (X1, Y1) = (tuple(int(v) for v in c) for c in part.header["displayWindow"])
    out = {}
    for name, c in part.channels.items():
        full = np.zeros((Y1 - Y0 + 1, X1 - X0 + 1), np.float32)
        full[y0 - Y0:y1 - Y0 + 1, x0 - X0:x1 - X0 + 1] = c.pixels   # hairpass writes within the display window
        out[name] = full
    return out
