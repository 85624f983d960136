"""The pieces every stage stands on: shader loader, frame names, EXR I/O, Dr.Jit's LLVM, GL context."""

import os
import subprocess
import sys

import numpy as np
import pytest

from hairpass import exr, glsl
from hairpass.errors import InputError, RenderError
from hairpass.files import atomic_path, frame_path, parse_frames


def test_include_and_defines(tmp_path):
    (tmp_path / "a.glsl").write_text('#version 430\n#include "b.glsl"\nvoid main(){}\n')
    (tmp_path / "b.glsl").write_text("float b() { return K; }\n")
    src = glsl.load("a.glsl", {"K": 2.5}, root=tmp_path)
    lines = src.text.splitlines()
    assert lines[0] == "#version 430" and "#define K 2.5" in lines
    assert "float b() { return K; }" in lines and src.files == ["a.glsl", "b.glsl"]
    # a driver log line for source string 1, line 1 maps back to b.glsl
    assert glsl.explain_log("1:1(3): error: bad", src.files).startswith("b.glsl:1:")


def test_include_cycle_is_an_error(tmp_path):
    (tmp_path / "a.glsl").write_text('#version 430\n#include "b.glsl"\n')
    (tmp_path / "b.glsl").write_text('#include "a.glsl"\n')
    with pytest.raises(RenderError, match="cycle"):
        glsl.load("a.glsl", root=tmp_path)


def test_compile_error_names_file_and_line(gl, tmp_path, monkeypatch):
    (tmp_path / "bad.frag.glsl").write_text('#version 430\n#include "inc.glsl"\nout vec4 c;\nvoid main(){ c = vec4(1); }\n')
    (tmp_path / "inc.glsl").write_text("float f() {\n  return undefined_name;\n}\n")
    (tmp_path / "v.vert.glsl").write_text("#version 430\nvoid main(){ gl_Position = vec4(0); }\n")
    monkeypatch.setattr(glsl, "shader_dir", lambda: tmp_path)
    with pytest.raises(RenderError) as e:
        glsl.program(gl, vertex="v.vert.glsl", fragment="bad.frag.glsl")
    assert "inc.glsl:2" in str(e.value) and "fragment" in str(e.value)


def test_frames():
    assert parse_frames("1-5") == [1, 2, 3, 4, 5]
    assert parse_frames("1-9x4") == [1, 5, 9]
    assert parse_frames("7") == [7] and parse_frames("9,1,5") == [1, 5, 9]
    with pytest.raises(InputError):
        parse_frames("5-1")
    assert str(frame_path("out.####.exr", 7)) == "out.0007.exr"
    assert str(frame_path("out.exr", None)) == "out.exr"
    with pytest.raises(InputError):
        frame_path("out.####.exr", None)


def test_atomic_path_leaves_nothing_on_failure(tmp_path):
    target = tmp_path / "x.exr"
    target.write_text("old")
    with pytest.raises(ZeroDivisionError):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            1 / 0
    assert target.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["x.exr"]


def test_exr_round_trip_is_lossless(tmp_path):
    rng = np.random.default_rng(0)
    layers = {"": rng.random((6, 7, 4), np.float32), "diffuse_key": rng.random((6, 7, 3), np.float32),
              "shadow_key": rng.random((6, 7), np.float32), "depth": rng.random((6, 7), np.float32)}
    exr.write(tmp_path / "a.exr", layers, {"glRenderer": "test"})
    im = exr.read(tmp_path / "a.exr")
    for k, v in layers.items():
        assert np.array_equal(im.layers[k].reshape(v.shape), v), k
    assert im.meta["glRenderer"] == "test"
    assert exr.layer_names(tmp_path / "a.exr") == sorted(
        ["R", "G", "B", "A", "diffuse_key.R", "diffuse_key.G", "diffuse_key.B", "shadow_key.Y", "depth.Z"])
    with pytest.raises(InputError, match="lossless"):
        exr.write(tmp_path / "b.exr", layers, compression="dwaa")


def test_drjit_gets_a_new_enough_llvm():
    # in a fresh process: importing through hairpass.jit must pick LLVM >= 16 and survive dr.maximum
    code = ("from hairpass.jit import drjit; dr = drjit(); from drjit.llvm import Float;"
            "import os; print(os.environ['DRJIT_LIBLLVM_PATH']); print(dr.maximum(Float(1, 5), 3.0))")
    env = {k: v for k, v in os.environ.items() if k != "DRJIT_LIBLLVM_PATH"}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 0, r.stderr
    path, values = r.stdout.splitlines()
    assert "LLVM" in path and values == "[3, 5]"


def test_context_is_gl43_and_says_its_renderer(gl):
    from hairpass.gl import renderer

    assert gl.version_code >= 430 and renderer(gl) != "unknown"


def test_include_in_a_comment_is_not_expanded_again(gl, tmp_path, monkeypatch):
    # moderngl would try to expand `#include "x"` found in a comment: the loader defuses it
    (tmp_path / "c.comp.glsl").write_text('#version 430\n// call it with #include "nowhere.glsl"\n'
                                          "layout(local_size_x = 1) in;\nvoid main() {}\n")
    monkeypatch.setattr(glsl, "shader_dir", lambda: tmp_path)
    glsl.compute(gl, "c.comp.glsl").release()
