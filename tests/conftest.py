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
