"""The shader cache hairpass relies on: Mesa's on-disk cache (gl.py says why not program binaries).

Each run is a fresh process, as a farm's renders are: the driver reads its cache settings once.
"""

import os
import subprocess
import sys

import pytest

from test_shots import make_shot

RENDER = """
import sys
from hairpass.shots import frames
r = frames.render_task(sys.argv[1], None, sys.argv[2], None)
assert r.ok, r.message
print(r.renderer)
"""


def render(scene, out, env):
    r = subprocess.run([sys.executable, "-c", RENDER, str(scene), str(out)], capture_output=True, text=True,
                       env={**os.environ, **env}, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stdout


def test_a_warm_and_a_corrupt_shader_cache_give_the_same_render(tmp_path):
    scene = make_shot(tmp_path / "in", frames=(1,), still=True)
    env = {"MESA_SHADER_CACHE_DIR": str(tmp_path / "cache")}
    if "llvmpipe" not in render(scene, tmp_path / "cold.exr", env).lower():
        pytest.skip("Mesa's shader cache: the renderer here is not Mesa's llvmpipe")
    files = [p for p in (tmp_path / "cache").rglob("*") if p.is_file()]
    assert files, "Mesa stored no compiled shader"
    render(scene, tmp_path / "warm.exr", env)
    for i, p in enumerate(files):   # every entry (and the index) damaged: garbage, truncated, or a foreign file
        data = p.read_bytes()
        p.write_bytes(os.urandom(len(data)) if i % 3 == 0 else data[: len(data) // 2] if i % 3 == 1 else b"not a cache entry")
    render(scene, tmp_path / "corrupt.exr", env)
    cold = (tmp_path / "cold.exr").read_bytes()
    assert (tmp_path / "warm.exr").read_bytes() == cold and (tmp_path / "corrupt.exr").read_bytes() == cold


def test_an_unwritable_cache_folder_is_replaced_and_a_disabled_one_is_named(tmp_path):
    from hairpass import gl

    blocker = tmp_path / "file"
    blocker.write_text("a file where the cache folder would be")
    env = {"XDG_CACHE_HOME": str(blocker), "HOME": str(blocker)}
    line = gl.mesa_shader_cache(env)
    assert env["MESA_SHADER_CACHE_DIR"].endswith(f"hairpass-shader-cache-{os.getuid()}")
    assert "cannot be written" in line and os.path.isdir(os.path.join(env["MESA_SHADER_CACHE_DIR"], "mesa_shader_cache"))
    assert gl.mesa_shader_cache({"MESA_SHADER_CACHE_DIR": str(tmp_path / "c")}) == str(tmp_path / "c" / "mesa_shader_cache")
    assert gl.mesa_shader_cache({"MESA_SHADER_CACHE_DISABLE": "true"}).startswith("off")
    assert gl.mesa_shader_cache({"MESA_SHADER_CACHE_DIR": str(blocker)}).startswith("off")
