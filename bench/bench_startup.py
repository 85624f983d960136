"""Fixed costs of a `hairpass render` process: start-up, the shader cache, Dr.Jit's kernel cache.

Each variant is a fresh process (wall time, start to exit), the variants interleaved, best of --repeat:
  * ``hairpass render --help`` and a tiny render (Spot, 2,900 hairs, 320×180, a 256² deep shadow
    map) with the command line importing only the subcommand it runs (now) and every subcommand's
    module (before: what ``hairpass.cli.build_parser()`` still does when called with no argument);
  * the tiny render with Mesa's shader cache warm (the default), off (``MESA_SHADER_CACHE_DISABLE``)
    and cold (an empty ``MESA_SHADER_CACHE_DIR``);
  * the tiny render with Dr.Jit's kernel cache (``~/.drjit``) cold (a fresh ``HOME``), against warm.

    .venv/bin/python bench/bench_startup.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import spot_scene  # noqa: E402

BEFORE = ("import sys; from hairpass import cli; full = cli.build_parser; "
          "cli.build_parser = lambda only=None: full(None); sys.exit(cli.main())")


def wall(cmd, env=None):
    t = time.perf_counter()
    r = subprocess.run([str(c) for c in cmd], capture_output=True, env={**os.environ, **(env or {})})
    if r.returncode != 0:
        sys.exit(f"{cmd} failed:\n{r.stderr.decode()[-2000:]}")
    return time.perf_counter() - t


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--work", default=os.path.join(tempfile.gettempdir(), "hairpass-bench"))
    a = ap.parse_args()
    work = Path(a.work)
    scene = spot_scene.scene(work, 500, (320, 180), shadow=256, name="tiny.toml")
    out = work / "tiny.exr"
    py, hp = sys.executable, spot_scene.HAIRPASS
    render = ["render", scene, "-o", out, "--no-cache"]
    cold_mesa = work / "mesa-cold"
    fresh_home = work / "home-cold"
    mesa_dir = os.environ.get("MESA_SHADER_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"))

    def cold_mesa_env():
        shutil.rmtree(cold_mesa, ignore_errors=True)
        return {"MESA_SHADER_CACHE_DIR": str(cold_mesa)}

    def cold_jit_env():   # a fresh HOME has no ~/.drjit; Mesa's cache stays the warm one
        shutil.rmtree(fresh_home, ignore_errors=True)
        fresh_home.mkdir(parents=True)
        return {"HOME": str(fresh_home), "MESA_SHADER_CACHE_DIR": mesa_dir}

    variants = {
        "render --help, now": ([hp, "render", "--help"], None),
        "render --help, before (every subcommand imported)": ([py, "-c", BEFORE, "render", "--help"], None),
        "tiny render, now": ([hp, *render], None),
        "tiny render, before (every subcommand imported)": ([py, "-c", BEFORE, *render], None),
        "tiny render, Mesa shader cache off": ([hp, *render], lambda: {"MESA_SHADER_CACHE_DISABLE": "true"}),
        "tiny render, Mesa shader cache cold": ([hp, *render], cold_mesa_env),
        "tiny render, Dr.Jit kernel cache cold": ([hp, *render], cold_jit_env),
    }
    wall([hp, *render])   # warm both caches
    best = {k: 1e9 for k in variants}
    for _ in range(a.repeat):
        for name, (cmd, env) in variants.items():
            best[name] = min(best[name], wall(cmd, env() if env else None))
    print(f"fresh processes, best of {a.repeat}, load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    base_help, base_render = best["render --help, now"], best["tiny render, now"]
    for name, t in best.items():
        ref = base_help if "--help" in name else base_render
        print(f"   {name:52s} {t:6.2f} s   {t / ref:5.2f}x now")
    r = subprocess.run([py, "-X", "importtime", "-c", "import sys; from hairpass import cli; sys.exit(cli.main())",
                        *map(str, render)], capture_output=True, text=True)
    mods = [ln for ln in r.stderr.splitlines() if ln.startswith("import time:") and "|" in ln]
    top = sorted(((int(ln.split("|")[1]), ln.split("|")[2][1:]) for ln in mods[1:]), reverse=True)
    top = [(us, m) for us, m in top if not m.startswith(" ")][:8]   # top-level imports only
    print(f"imports of the tiny render (-X importtime): {len(mods)} modules; the largest: "
          + ", ".join(f"{m} {us / 1000:.0f} ms" for us, m in top))


if __name__ == "__main__":
    main()
