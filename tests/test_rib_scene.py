"""hairpass rib: the whole scene RIB (camera, lights, matte skin, RunProgram with bound, guards, passes)."""

import dataclasses
import re

import numpy as np

from hairpass import controlfile, rib, ribscene
from hairpass.interpolate import synthetic
from hairpass.model import Hairs
from tests.conftest import run_cli


def _scene(tmp_path, extra=""):
    V, F = synthetic.icosphere(1)
    ch = synthetic.from_mesh(V, F, density=40.0)
    guard = Hairs.from_arrays(ch.cvs[:2] * 1.5, width=[0.01, 0.001])
    controlfile.write(tmp_path / "ch.0001.xml", dataclasses.replace(ch, guard=guard))
    (tmp_path / "scene.toml").write_text(
        '[camera]\nposition = [0.0, 0.5, 4.0]\nresolution = [320, 240]\n'
        '[[light]]\nname = "key"\n[[light]]\nname = "rim"\ntype = "spot"\nposition = [0.0, 3.0, 0.0]\n'
        '[hair]\ncontrol = "ch.####.xml"\n' + extra)
    return ch, guard


def test_rib_scene_runprogram_bound_guards_passes(tmp_path):
    ch, guard = _scene(tmp_path)
    code, out, err = run_cli("rib", tmp_path / "scene.toml", "-o", tmp_path / "scene.rib", "--frames", "1")
    assert code == 0, err
    text = (tmp_path / "scene.rib").read_text()
    m = re.search(r'Procedural "RunProgram" \["gerrycurl" "ch\.0001\.xml --no-guard"\] \[([^\]]*)\]', text)
    assert m, text[:2000]
    b = np.array(m.group(1).split(), float).reshape(3, 2).T
    cb = dataclasses.replace(ch, guard=guard).bound()
    assert np.allclose(b, cb, atol=1e-6)
    for name in ("diffuse_key", "specular_rim", "shadow_key", "colour", "depth"):
        assert f'DisplayChannel "' in text and re.search(rf'DisplayChannel "\w+ {name}"', text)
    assert '"distantlight" "key"' in text and '"spotlight" "rim"' in text
    assert "FrameBegin 1" in text and "WorldEnd" in text and "Scale 1 1 -1" in text
    # the guards are inline, and only them
    assert len(rib.parse(text.encode())) == len(guard)


def test_rib_scene_cache_mode_reads_archives(tmp_path):
    ch, guard = _scene(tmp_path)
    code, out, err = run_cli("rib", tmp_path / "scene.toml", "-o", tmp_path / "s.rib", "--frames", "1", "--cache")
    assert code == 0, err
    text = (tmp_path / "s.rib").read_text()
    assert 'ReadArchive "s.hair.0001.rib"' in text and "RunProgram" not in text
    from hairpass.interpolate import counts
    assert len(rib.read_curves(tmp_path / "s.hair.0001.rib")) == counts(ch).sum()


def test_camera_transform_maps_look_at_to_plus_z():
    from hairpass.scene import Camera

    cam = Camera(np.array([1.0, 2.0, 5.0]), np.array([0.0, 0.0, 0.0]), np.array([0, 1.0, 0]), 40.0, (100, 50))
    text = ribscene.camera_rib(cam)
    M = np.array(re.search(r"ConcatTransform \[([^\]]*)\]", text).group(1).split(), float).reshape(4, 4)
    p = np.array([0.0, 0.0, 0.0, 1.0]) @ M     # RIB: row vectors
    p = p[:3] * np.array([1, 1, -1])           # then Scale 1 1 -1
    assert np.allclose(p[:2], 0, atol=1e-6) and np.isclose(p[2], np.linalg.norm([1, 2, 5]))


def test_hair_curves_files_are_read_archives(tmp_path):
    """[hair] curves: a .rib file read as it is, a HAIR file converted once (a still) and read back as
    the renderer reads it; with [hair] opacity both carry the scaled Os; curves alone are a scene."""
    from hairpass import curves, hairfile
    from hairpass.render import load_hairs
    from hairpass.scene import load

    rng = np.random.default_rng(3)
    a = Hairs.from_arrays(rng.normal(size=(5, 4, 3)), width=[0.02, 0.01], opacity=[0.9, 0.5])
    b = Hairs.from_arrays(rng.normal(size=(7, 4, 3)), width=[0.01, 0.005])
    rib.write(tmp_path / "a.rib", a)
    hairfile.write(tmp_path / "b.hair", b, segments=3)
    _scene(tmp_path, 'curves = ["a.rib", "b.hair"]\n')
    (tmp_path / "ch.0002.xml").write_bytes((tmp_path / "ch.0001.xml").read_bytes())
    code, _, err = run_cli("rib", tmp_path / "scene.toml", "-o", tmp_path / "s.rib", "--frames", "1-2")
    assert code == 0, err
    text = (tmp_path / "s.rib").read_text()
    assert text.count('ReadArchive "a.rib"') == 2 and text.count('ReadArchive "s.curves1.rib"') == 2
    back = rib.read_curves(tmp_path / "s.curves1.rib")
    np.testing.assert_allclose(back.P, curves.load(tmp_path / "b.hair").P, atol=1e-6)
    np.testing.assert_allclose(back.width, curves.load(tmp_path / "b.hair").width, atol=1e-7)
    # opacity scaled as the renderer scales it: both files converted
    _scene(tmp_path, 'curves = ["a.rib", "b.hair"]\nopacity = 0.5\n')
    code, _, err = run_cli("rib", tmp_path / "scene.toml", "-o", tmp_path / "o.rib", "--frames", "1")
    assert code == 0, err
    text = (tmp_path / "o.rib").read_text()
    assert 'ReadArchive "o.curves0.rib"' in text and 'ReadArchive "o.curves1.rib"' in text
    rendered = load_hairs(load(tmp_path / "scene.toml"), 1)
    written = Hairs.concat([rib.read_curves(tmp_path / f"o.curves{i}.rib") for i in (0, 1)])
    np.testing.assert_allclose(written.opacity, rendered.opacity[-len(written):], atol=1e-6)
    # curves alone make a scene; a missing file is named
    (tmp_path / "solo.toml").write_text('[camera]\nposition = [0.0, 0.5, 4.0]\n[hair]\ncurves = ["b.hair"]\n')
    code, _, err = run_cli("rib", tmp_path / "solo.toml", "-o", tmp_path / "solo.rib")
    assert code == 0, err
    assert 'ReadArchive "solo.curves0.rib"' in (tmp_path / "solo.rib").read_text()
    (tmp_path / "gone.toml").write_text('[camera]\nposition = [0.0, 0.5, 4.0]\n[hair]\ncurves = ["gone.rib"]\n')
    code, _, err = run_cli("rib", tmp_path / "gone.toml", "-o", tmp_path / "gone.rib")
    assert code == 1 and "gone.rib" in err


def test_groups_are_named_blocks_whose_runprogram_bound_holds_their_hairs(tmp_path):
    """Two [[hair]] groups with the thesis' extensions: each an attribute block named by the group, its
    modes as gerrycurl's flags, and a bound holding every hair gerrycurl then makes (asked as RenderMan
    asks, with the detail of that bound)."""
    import io as io_mod

    from hairpass import gerrycurl
    from hairpass.scene import load

    _scene(tmp_path)
    text = (tmp_path / "scene.toml").read_text().replace('[hair]\ncontrol = "ch.####.xml"\n', "")
    (tmp_path / "scene.toml").write_text(
        text + '[[hair]]\nname = "body"\ncontrol = "ch.####.xml"\nsmooth_roots = "pn"\nlod_fraction = 0.3\n'
        '[[hair]]\nname = "mane"\ncontrol = "ch.####.xml"\nsmooth_roots = "phong"\nphong_alpha = 1.0\n'
        'clump = 0.8\nclump_size = 0.1\nlod_hairs_per_pixel = 0.02\nseed = 3\n')
    code, out, err = run_cli("rib", tmp_path / "scene.toml", "-o", tmp_path / "g.rib", "--frames", "1")
    assert code == 0, err
    text = (tmp_path / "g.rib").read_text()
    assert 'Attribute "identifier" "name" ["body"]' in text and 'Attribute "identifier" "name" ["mane"]' in text
    calls = re.findall(r'Procedural "RunProgram" \["gerrycurl" "([^"]*)"\] \[([^\]]*)\]', text)
    assert len(calls) == 2
    assert "--smooth-roots pn --lod 0.3" in calls[0][0]
    assert all(f in calls[1][0] for f in ("--seed 3", "--smooth-roots phong", "--phong-alpha 1",
                                          "--clump 0.8", "--clump-size 0.1", "--hairs-per-pixel 0.02"))
    camera = load(tmp_path / "scene.toml").camera
    parser = gerrycurl._parser()
    for block, box in calls:
        b = np.array(box.split(), float).reshape(3, 2).T
        detail = ribscene.raster_area(camera, b)
        words = block.split()
        stdin = io_mod.BytesIO(f"{detail} {tmp_path / words[0]} {' '.join(words[1:])}\n".encode())
        stdout = io_mod.BytesIO()
        assert gerrycurl.run_program(stdin, stdout, parser.parse_args([]), parser) == 0
        h = rib.parse(stdout.getvalue()[:-1])
        assert len(h) > 50
        r = 0.5 * h.width.max(axis=1)[:, None, None]
        assert np.all(h.P - r >= b[0] - 1e-6) and np.all(h.P + r <= b[1] + 1e-6), block
