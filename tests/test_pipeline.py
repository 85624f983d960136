"""The whole pipeline end to end, from the command line, on a small creature; and clean CLI errors."""

import subprocess
import sys

import numpy as np
import pytest

from conftest import run_cli
from hairpass import exr


@pytest.fixture(scope="module")
def demo_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    code, _, err = run_cli("demo", "-o", out, "--resolution", "192x108", "--density", "3000")
    assert code == 0, err
    return out


def test_demo_writes_every_stage_file(demo_dir):
    names = {p.name for p in demo_dir.iterdir()}
    for n in ["creature_rest.obj", "creature.0001.obj", "creature.0004.obj", "groom.toml",
              "controlHairs.0001.xml", "demo.toml", "demo.0001.exr", "demo_comp.0001.exr", "demo_comp.0001.png"]:
        assert n in names, n


def test_passes_have_the_contract_layer_names(demo_dir):
    channels = set(exr.layer_names(demo_dir / "demo.0001.exr"))
    want = {"R", "G", "B", "A", "colour.R", "colour.G", "colour.B", "depth.Z", "skin.R", "skin.G", "skin.B", "skin.A"}
    for light in ("key", "rim"):
        want |= {f"diffuse_{light}.{c}" for c in "RGB"} | {f"specular_{light}.{c}" for c in "RGB"}
        want |= {f"shadow_{light}.Y", f"skin_shadow_{light}.Y"}
    assert want <= channels, sorted(want - channels)
    # exrheader, OpenEXR's own tool, reads the same names
    r = subprocess.run(["exrheader", str(demo_dir / "demo.0001.exr")], capture_output=True, text=True)
    if r.returncode == 0:
        assert all(n in r.stdout for n in want)


def test_composite_is_the_shake_tree_of_the_passes(demo_dir):
    """final = hair over shadowed skin, where hair = Σ_l (diffuse_l·colour + specular_l)·(1 − shadow_l) (unpremultiplied)."""
    p = exr.read(demo_dir / "demo.0001.exr").layers
    final = exr.read(demo_dir / "demo_comp.0001.exr").layers[""]
    a = p[""][..., 3:4]
    assert np.all(np.isfinite(final)) and a.max() > 0.5, "the demo shows hair"
    safe = np.where(a > 0, a, 1.0)
    un = lambda x: np.where(a > 0, x / safe, 0.0)
    hair = sum((un(p[f"diffuse_{l}"]) * un(p["colour"]) + un(p[f"specular_{l}"])) * (1 - un(p[f"shadow_{l}"]))
               for l in ("key", "rim")) * a
    sa = p["skin"][..., 3:4]
    # skin_<l> is premultiplied by the skin's coverage, skin_shadow_<l> is not (a mask: docs/comp.md)
    skin = sum(p[f"skin_{l}"] * (1 - p[f"skin_shadow_{l}"]) for l in ("key", "rim"))
    want = hair + (1 - a) * skin
    assert np.allclose(final[..., :3], want, atol=2e-3), float(np.abs(final[..., :3] - want).max())
    assert np.allclose(final[..., 3:4], a + (1 - a) * sa, atol=1e-4)
    # with default values the composite's hair reproduces the renderer's own beauty closely
    err = np.abs(hair - p[""][..., :3])
    assert np.mean(err[a[..., 0] > 0]) < 0.02


def test_demo_png_is_the_composite_through_srgb(demo_dir):
    from skimage.io import imread

    png = imread(demo_dir / "demo_comp.0001.png")
    assert png.shape[:2] == (108, 192) and png[..., :3].max() > 100


@pytest.mark.parametrize("argv, needle", [
    (["render", "missing.toml", "-o", "x.exr"], "missing.toml"),
    (["groom", "nope.obj", "-o", "c.xml"], "nope.obj"),
])
def test_missing_files_give_one_line(tmp_path, monkeypatch, argv, needle):
    monkeypatch.chdir(tmp_path)
    code, _, err = run_cli(*argv)
    assert code != 0 and needle in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_unreadable_obj_names_file_and_line(tmp_path):
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nv 0 1 zero\nf 1 2 3\n")
    code, _, err = run_cli("groom", bad, "-o", tmp_path / "c.xml")
    assert code != 0 and "bad.obj:3" in err and "Traceback" not in err


def test_unknown_scene_key_names_key_and_file(tmp_path):
    s = tmp_path / "s.toml"
    s.write_text('[camera]\nresolution = [32, 32]\nzoom = 2\n')
    code, _, err = run_cli("render", s, "-o", tmp_path / "o.exr")
    assert code != 0 and "zoom" in err and "s.toml" in err and "Traceback" not in err


def test_console_scripts_exit_cleanly(tmp_path):
    """The installed commands themselves, as a user runs them: one line, non-zero, no traceback."""
    exe = lambda name: str(__import__("pathlib").Path(sys.executable).with_name(name))
    r = subprocess.run([exe("gerrycurl"), "f", str(tmp_path / "none.xml")], capture_output=True, text=True)
    assert r.returncode != 0 and "none.xml" in r.stderr and "Traceback" not in r.stderr
    r = subprocess.run([exe("hairpass"), "comp", "--preset", "shake", "-i", str(tmp_path / "n.####.exr"),
                        "-o", str(tmp_path / "c.exr")], capture_output=True, text=True)
    assert r.returncode != 0 and "Traceback" not in r.stderr


def test_the_groups_demo_renders_composites_and_reviews(tmp_path):
    """Three named groups (body, mane, whiskers), each shaded its own way: their mattes pick them and
    add up to A, the exact preset's composite is the beauty over the skin, the review lists them."""
    from comp import presets
    from hairpass import cryptomatte, review

    code, _, err = run_cli("demo", "--groups", "-o", tmp_path, "--resolution", "192x108", "--density", "3000")
    assert code == 0, err
    img = exr.read(tmp_path / "demo_groups.0001.exr")
    assert img.meta["hairGroups"] == "body mane whiskers"
    ranks = [img.layers[k] for k in sorted(img.layers) if k.startswith("CryptoHair")]
    A = img.layers[""][..., 3]
    mattes = {n: cryptomatte.matte(ranks, [n]) for n in ("body", "mane", "whiskers")}
    assert all(m.max() > 0.5 for m in mattes.values()), {n: m.max() for n, m in mattes.items()}
    assert np.abs(sum(mattes.values()) - A).max() < 1e-3
    final = exr.read(tmp_path / "demo_groups_comp.0001.exr").layers[""]
    want = presets.exact(tmp_path / "demo_groups.####.exr").evaluate("hair", frame=1).rgba
    assert np.abs(want - img.layers[""]).max() < 1e-5 and final[..., 3].max() > 0.5
    code, _, err = run_cli("review", tmp_path, "-o", tmp_path / "r.html", "--no-mix")
    assert code == 0, err
    page = (tmp_path / "r.html").read_text()
    assert '"groups":["body","mane","whiskers"]' in page and "matte_whiskers" in page
