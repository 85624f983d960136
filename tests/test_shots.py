"""The frame loop of ``hairpass render``: animation, --resume, failed frames, the hair cache.

The scenes are tiny (64×48, a few hundred hairs) and real: a skin OBJ per frame, hair per frame as a
HAIR file made by the real interpolation, rendered by the real renderer on the session's EGL driver.
"""

from pathlib import Path

import numpy as np
import pytest

from hairpass import exr, hairfile, obj, shots
from hairpass.interpolate import interpolate, synthetic
from hairpass.model import Mesh
from hairpass.shots import cache as cache_mod
from conftest import run_cli

SCENE = """\
[camera]
position = [0.0, 0.2, 3.2]
look_at = [0.0, 0.0, 0.0]
fov = 35.0
resolution = [64, 48]

[[light]]
name = "key"
direction = [-0.4, -1.0, -0.3]

[skin]
obj = "{obj}"

[hair]
curves = ["{hair}"]
"""


def sphere(frame):
    """The skin of a frame: an icosphere sliding right and squashing a little as the frame grows."""
    P, tri = synthetic.icosphere(1, 0.6)
    f = 0 if frame is None else frame
    P = P * [1.0, 1.0 - 0.03 * f, 1.0] + [0.08 * f, 0.0, 0.0]
    return P.astype(np.float32), tri


def mesh(P, tri) -> Mesh:
    return Mesh(P=P, N=obj.vertex_normals(P, tri), triangles=tri, uv=np.zeros((len(tri), 3, 2), np.float32)).validate()


def make_shot(folder: Path, frames=(1, 2, 3, 4), still=False, density=120.0, **scene_kw) -> Path:
    """Write a shot's inputs into ``folder``; return the scene file. ``still``: one skin and hair for all frames."""
    folder.mkdir(parents=True, exist_ok=True)
    for f in ([None] if still else frames):
        P, tri = sphere(f)
        name = "" if f is None else f".{f:04d}"
        obj.write(folder / f"skin{name}.obj", mesh(P, tri))
        hairs = interpolate(synthetic.from_mesh(P, tri, density=density, length=0.25, bend=0.3,
                                                root_width=0.01, tip_width=0.004))
        hairfile.write(folder / f"hair{name}.hair", hairs, segments=3)
    text = SCENE.format(obj="skin.obj" if still else "skin.####.obj", hair="hair.hair" if still else "hair.####.hair")
    for k, v in scene_kw.items():
        text = text.replace(k, v)
    (folder / "scene.toml").write_text(text)
    return folder / "scene.toml"


def layers(path):
    return exr.read(path).layers


def assert_same_pixels(a, b):
    la, lb = layers(a), layers(b)
    assert sorted(la) == sorted(lb)
    for k in la:
        np.testing.assert_array_equal(la[k], lb[k], err_msg=f"layer {k!r} of {a.name}")


@pytest.fixture(scope="module")
def shot(tmp_path_factory):
    """A 4-frame shot rendered once, serially, for the tests that compare against it."""
    root = tmp_path_factory.mktemp("shot")
    scene = make_shot(root / "in")
    res = shots.render_shot(scene, root / "out" / "beauty.####.exr", [1, 2, 3, 4], cache=False, progress=False)
    assert res.ok, [r.message for r in res.failed]
    return scene, root / "out"


def test_animation_equals_single_frame_renders(shot, tmp_path):
    scene, out = shot
    for f in (1, 2, 3, 4):  # each frame alone, in a fresh loop
        res = shots.render_shot(scene, tmp_path / "beauty.####.exr", [f], cache=False, progress=False)
        assert [r.frame for r in res.results] == [f] and res.ok
    for f in (1, 2, 3, 4):
        assert_same_pixels(out / f"beauty.{f:04d}.exr", tmp_path / f"beauty.{f:04d}.exr")
    # and the frames are an animation: the hair coverage moves
    a1, a4 = layers(out / "beauty.0001.exr")[""][..., 3], layers(out / "beauty.0004.exr")[""][..., 3]
    assert a1.sum() > 20 and a4.sum() > 20 and not np.array_equal(a1, a4)
    cx = lambda a: (a * np.arange(a.shape[1])).sum() / a.sum()
    assert cx(a4) > cx(a1) + 1  # slid right


def test_every_frame_is_complete_with_the_pass_table(shot):
    scene_path, out = shot
    from hairpass.scene import load

    scene = load(scene_path)
    for f in (1, 2, 3, 4):
        assert shots.check_complete(out / f"beauty.{f:04d}.exr", scene) == ""
    have = set(exr.layer_names(out / "beauty.0001.exr"))
    assert set(shots.expected_channels(scene)) <= have
    assert {"diffuse_key.R", "skin_shadow_key.Y", "depth.Z"} <= have


def test_resume_renders_only_what_is_missing(shot, tmp_path):
    scene, out = shot
    import shutil

    for f in (1, 2, 3, 4):
        shutil.copy(out / f"beauty.{f:04d}.exr", tmp_path / f"beauty.{f:04d}.exr")
    (tmp_path / "beauty.0002.exr").unlink()
    damaged = (tmp_path / "beauty.0003.exr").read_bytes()
    (tmp_path / "beauty.0003.exr").write_bytes(damaged[: len(damaged) // 2])  # a half-written file
    kept = {f: (tmp_path / f"beauty.{f:04d}.exr").stat().st_mtime_ns for f in (1, 4)}
    res = shots.render_shot(scene, tmp_path / "beauty.####.exr", [1, 2, 3, 4], resume=True, cache=False,
                            progress=False)
    assert res.skipped == [1, 4]
    assert [r.frame for r in res.results] == [2, 3] and res.ok
    for f in (1, 4):  # untouched
        assert (tmp_path / f"beauty.{f:04d}.exr").stat().st_mtime_ns == kept[f]
    for f in (1, 2, 3, 4):
        assert_same_pixels(out / f"beauty.{f:04d}.exr", tmp_path / f"beauty.{f:04d}.exr")
    # nothing left to do the second time
    again = shots.render_shot(scene, tmp_path / "beauty.####.exr", [1, 2, 3, 4], resume=True, cache=False,
                              progress=False)
    assert again.results == [] and again.skipped == [1, 2, 3, 4]


def test_check_complete_says_why(tmp_path):
    from hairpass.scene import load

    scene = load(make_shot(tmp_path / "in", frames=(1,)))
    names = {"": 4, "colour": 3, "depth": 1, "diffuse_key": 3, "specular_key": 3, "shadow_key": 1,
             "skin": 4, "skin_shadow_key": 1}
    good = {k: np.zeros((48, 64, n), np.float32) for k, n in names.items()}
    exr.write(tmp_path / "good.exr", good)
    assert shots.check_complete(tmp_path / "good.exr", scene) == ""
    exr.write(tmp_path / "lacks.exr", {k: v for k, v in good.items() if k != "shadow_key"})
    assert "lacks shadow_key.Y" in shots.check_complete(tmp_path / "lacks.exr", scene)
    exr.write(tmp_path / "small.exr", {k: v[:24, :32] for k, v in good.items()})
    assert "32x24" in shots.check_complete(tmp_path / "small.exr", scene)
    (tmp_path / "junk.exr").write_bytes(b"\x76\x2f\x31\x01 not really")
    assert shots.check_complete(tmp_path / "junk.exr", scene).startswith("unreadable")
    assert shots.check_complete(tmp_path / "none.exr", scene) == "missing"


def test_a_broken_obj_fails_alone(shot, tmp_path):
    scene = make_shot(tmp_path / "in")
    (tmp_path / "in" / "skin.0003.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 zero\nf 1 2 3\n")
    code, out, err = run_cli("render", scene, "-o", tmp_path / "out" / "beauty.####.exr", "--frames", "1-4",
                             "--no-cache", "--no-progress")
    assert code == 1
    last = err.strip().splitlines()[-1]
    assert last.startswith("hairpass: error: 1 of 4 frames failed: 3 ")
    assert "skin.0003.obj:3" in last  # the file and the line
    assert err.count("Traceback") == 0
    made = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert made == ["beauty.0001.exr", "beauty.0002.exr", "beauty.0004.exr"]  # and no half-written file
    for f in (1, 2, 4):
        assert_same_pixels(shot[1] / f"beauty.{f:04d}.exr", tmp_path / "out" / f"beauty.{f:04d}.exr")


def test_still_shot_interpolates_once_and_reuses_the_cache(tmp_path):
    scene = make_shot(tmp_path / "in", still=True)
    cache_dir = tmp_path / "cache"
    res = shots.render_shot(scene, tmp_path / "a" / "still.####.exr", [1, 2, 3], cache=cache_dir, progress=False)
    assert res.ok and [r.cached for r in res.results] == [False, True, True]
    entries = list(cache_dir.rglob("*.npz"))
    assert len(entries) == 1
    # the cached hairs are exactly what the renderer would load
    from hairpass import render
    from hairpass.scene import load

    sc = load(scene)
    with np.load(entries[0]) as z:
        np.testing.assert_array_equal(z["P"], render.load_hairs(sc, 1).P)
    # a fresh process (here: a cleared memory entry) reads the disk entry; the pixels do not change
    shots.frames._caches.clear()
    res2 = shots.render_shot(scene, tmp_path / "b" / "still.####.exr", [1], cache=cache_dir, progress=False)
    assert res2.results[0].cached
    assert_same_pixels(tmp_path / "a" / "still.0001.exr", tmp_path / "b" / "still.0001.exr")
    uncached = shots.render_shot(scene, tmp_path / "c" / "still.####.exr", [2], cache=False, progress=False)
    assert not uncached.results[0].cached
    assert_same_pixels(tmp_path / "a" / "still.0002.exr", tmp_path / "c" / "still.0002.exr")


def test_shadow_maps_are_cached_by_what_they_are_made_of_not_the_camera(tmp_path):
    scene = make_shot(tmp_path / "in", still=True)
    cache_dir = tmp_path / "cache"
    shots.frames._caches.clear()
    res = shots.render_shot(scene, tmp_path / "a" / "still.####.exr", [1, 2], cache=cache_dir, progress=False)
    assert res.ok
    maps = list(cache_dir.rglob("*.exr"))
    c = next(iter(shots.frames._caches.values()))
    assert len(maps) == 1 and (c.shadow_misses, c.shadow_hits) == (1, 1)   # frame 2: the same maps
    assert [r.shadows_cached for r in res.results] == [False, True]
    # another camera reads the maps; its pixels are those of a render that builds them
    text = scene.read_text()
    scene.write_text(text.replace("fov = 35.0", "fov = 30.0"))
    res = shots.render_shot(scene, tmp_path / "b" / "still.####.exr", [1], cache=cache_dir, progress=False)
    assert res.ok and c.shadow_hits == 2 and len(list(cache_dir.rglob("*.exr"))) == 1
    shots.render_shot(scene, tmp_path / "c" / "still.####.exr", [1], cache=False, progress=False)
    assert_same_pixels(tmp_path / "b" / "still.0001.exr", tmp_path / "c" / "still.0001.exr")
    # another light needs other maps
    scene.write_text(text.replace("[-0.4, -1.0, -0.3]", "[0.0, -1.0, 0.0]"))
    shots.render_shot(scene, tmp_path / "d" / "still.####.exr", [1], cache=cache_dir, progress=False)
    assert len(list(cache_dir.rglob("*.exr"))) == 2 and c.shadow_misses == 2
    # a damaged entry is built again and replaced
    for p in cache_dir.rglob("*.exr"):
        p.write_bytes(b"damaged")
    res = shots.render_shot(scene, tmp_path / "e" / "still.####.exr", [1], cache=cache_dir, progress=False)
    assert res.ok and c.shadow_misses == 3
    assert_same_pixels(tmp_path / "d" / "still.0001.exr", tmp_path / "e" / "still.0001.exr")


def test_cache_key_is_the_content_of_the_inputs(tmp_path):
    from hairpass.scene import load

    scene_path = make_shot(tmp_path / "in", still=True)
    base = cache_mod.key(load(scene_path), 1)
    assert cache_mod.key(load(scene_path), 7) == base  # a still: every frame the same hairs
    # lights and camera do not change the hairs
    text = scene_path.read_text()
    scene_path.write_text(text.replace("fov = 35.0", "fov = 20.0").replace("[-0.4, -1.0, -0.3]", "[0.0, -1.0, 0.0]"))
    assert cache_mod.key(load(scene_path), 1) == base
    # the same content under another name is the same key
    (tmp_path / "in" / "copy.hair").write_bytes((tmp_path / "in" / "hair.hair").read_bytes())
    scene_path.write_text(text.replace('"hair.hair"', '"copy.hair"'))
    assert cache_mod.key(load(scene_path), 1) == base
    # hair options and file contents do
    scene_path.write_text(text.replace('curves = ["hair.hair"]', 'curves = ["hair.hair"]\nopacity = 0.5'))
    assert cache_mod.key(load(scene_path), 1) != base
    scene_path.write_text(text)
    data = bytearray((tmp_path / "in" / "hair.hair").read_bytes())
    data[-1] ^= 1
    (tmp_path / "in" / "hair.hair").write_bytes(bytes(data))
    assert cache_mod.key(load(scene_path), 1) != base


def test_animated_frames_have_their_own_keys(tmp_path):
    from hairpass.scene import load

    scene = load(make_shot(tmp_path / "in", frames=(1, 2)))
    assert cache_mod.key(scene, 1) != cache_mod.key(scene, 2)


def test_a_damaged_cache_entry_is_a_miss(tmp_path):
    from hairpass.model import Hairs

    c = cache_mod.HairCache(tmp_path)
    h = Hairs.from_arrays(np.random.default_rng(0).normal(size=(3, 4, 3)))
    c.put("ab" * 32, h)
    np.testing.assert_array_equal(cache_mod.HairCache(tmp_path).get("ab" * 32).P, h.P)
    c.path("ab" * 32).write_bytes(b"not an npz")
    assert cache_mod.HairCache(tmp_path).get("ab" * 32) is None


def test_the_cache_folder_is_pruned_least_recently_used_first(tmp_path, caplog):
    import os

    from hairpass.model import Hairs

    h = Hairs.from_arrays(np.random.default_rng(0).normal(size=(50, 4, 3)))
    keys = [c * 64 for c in "abcd"]
    c = cache_mod.HairCache(tmp_path)  # no pruning needed under the default budget
    c.put(keys[0], h)
    size = c.path(keys[0]).stat().st_size
    c = cache_mod.HairCache(tmp_path, max_bytes=int(2.5 * size))  # room for two entries
    c.put(keys[1], h)
    for i, k in enumerate(keys[:2]):  # a known order of use: keys[0] used last
        os.utime(c.path(k), ns=(10**18 + i, 10**18 + (1 - i)))
    c.put(keys[2], h)  # three entries: the least recently used (keys[1]) goes
    assert c.path(keys[0]).exists() and c.path(keys[2]).exists() and not c.path(keys[1]).exists()
    assert c.pruned == 1
    os.utime(c.path(keys[2]), ns=(10**18 + 2, 10**18 + 2))  # (file times are as coarse as a kernel tick)
    assert cache_mod.HairCache(tmp_path).get(keys[0]) is not None  # a read makes it the most recent
    c.put(keys[3], h)
    assert sorted(p.stem for p in tmp_path.glob("*/*.npz")) == sorted([keys[0], keys[3]])
    shadow_entry = c.shadow_path(keys[1])   # shadow maps share the folder and its budget
    shadow_entry.parent.mkdir(parents=True, exist_ok=True)
    shadow_entry.write_bytes(b"\0" * size)
    os.utime(shadow_entry, ns=(10**18, 10**18))   # the least recently used
    c.stored(shadow_entry)
    assert shadow_entry.exists() and not c.path(keys[0]).exists() and c.path(keys[3]).exists()
    c.put(keys[0], h)
    assert not shadow_entry.exists()
    caplog.clear()
    tiny = cache_mod.HairCache(tmp_path / "tiny", max_bytes=1)  # the entry just written is always kept
    with caplog.at_level("WARNING", logger="hairpass.shots"):
        tiny.put(keys[0], h)
    assert tiny.path(keys[0]).exists() and "raise --cache-size" not in caplog.text
    with caplog.at_level("WARNING", logger="hairpass.shots"):   # a budget too small for one render's entries
        tiny.put(keys[1], h)
    assert not tiny.path(keys[0]).exists() and "raise --cache-size" in caplog.text
    code, _, err = run_cli("render", "x.toml", "-o", tmp_path / "o.exr", "--cache-size", "-1")
    assert code == 1 and "--cache-size -1" in err


def test_bad_output_pattern_and_frames(tmp_path):
    scene = make_shot(tmp_path / "in", frames=(1,))
    code, _, err = run_cli("render", scene, "-o", tmp_path / "plain.exr", "--frames", "1-2", "--no-progress")
    assert code == 1 and "no frame pattern" in err
    code, _, err = run_cli("render", scene, "-o", tmp_path / "o.####.exr", "--frames", "3-1", "--no-progress")
    assert code == 1 and "bad frame range" in err


def test_cache_key_follows_the_control_file(tmp_path):
    from hairpass import controlfile
    from hairpass.scene import load

    P, tri = sphere(1)
    controlfile.write(tmp_path / "ch.hpc", synthetic.from_mesh(P, tri, density=50.0))
    (tmp_path / "s.toml").write_text(SCENE.format(obj="skin.obj", hair="x.hair").replace(
        'curves = ["x.hair"]', 'control = "ch.hpc"'))
    k = cache_mod.key(load(tmp_path / "s.toml"), 1)
    controlfile.write(tmp_path / "ch.hpc", synthetic.from_mesh(P, tri, density=50.0, length=0.2))
    assert cache_mod.key(load(tmp_path / "s.toml"), 1) != k
    c = cache_mod.HairCache(tmp_path / "cache")
    from hairpass import render

    hairs, hit = c.hairs(load(tmp_path / "s.toml"), 1, render.load_hairs)
    assert not hit and len(hairs) > 0
    again, hit = cache_mod.HairCache(tmp_path / "cache").hairs(load(tmp_path / "s.toml"), 1, render.load_hairs)
    assert hit and np.array_equal(again.P, hairs.P) and np.array_equal(again.rand, hairs.rand)


def test_each_group_is_interpolated_once_and_cached_by_its_own_key(tmp_path):
    """Two [[hair]] groups: each its own cache entry; a change to one group's input re-makes only it."""
    from hairpass.scene import load

    scene_path = make_shot(tmp_path / "in", still=True)
    text = scene_path.read_text().replace('[hair]\ncurves = ["hair.hair"]\n', "")
    (tmp_path / "in" / "mane.hair").write_bytes((tmp_path / "in" / "hair.hair").read_bytes())
    scene_path.write_text(text + '[[hair]]\nname = "body"\ncurves = ["hair.hair"]\n'
                                 '[[hair]]\nname = "mane"\ncurves = ["mane.hair"]\nopacity = 0.5\n'
                                 '[hair.shading]\nks = 0.8\n')
    sc = load(scene_path)
    body, mane = sc.hair_groups
    assert cache_mod.key(sc, 1, body) != cache_mod.key(sc, 1, mane)   # same file, other options
    cache_dir = tmp_path / "cache"
    shots.frames._caches.clear()
    res = shots.render_shot(scene_path, tmp_path / "a" / "s.####.exr", [1, 2], cache=cache_dir, progress=False)
    c = next(iter(shots.frames._caches.values()))
    assert res.ok and len(list(cache_dir.rglob("*.npz"))) == 2
    assert (c.misses, c.hits) == (2, 2) and [r.cached for r in res.results] == [False, True]
    before = cache_mod.key(sc, 1, body)
    data = bytearray((tmp_path / "in" / "mane.hair").read_bytes())
    data[-1] ^= 1
    (tmp_path / "in" / "mane.hair").write_bytes(bytes(data))
    sc = load(scene_path)
    assert cache_mod.key(sc, 1, sc.hair_groups[0]) == before
    shots.frames._caches.clear()
    res = shots.render_shot(scene_path, tmp_path / "b" / "s.####.exr", [1], cache=cache_dir, progress=False)
    c = next(iter(shots.frames._caches.values()))
    assert res.ok and (c.misses, c.hits) == (1, 1) and len(list(cache_dir.rglob("*.npz"))) == 3


def test_the_progress_bar_is_tqdm_when_asked_for_and_quiet_otherwise(capsys):
    from tqdm import tqdm

    from hairpass.shots import progress_bar

    bar = progress_bar(3, True)
    assert isinstance(bar, tqdm)
    bar.close()
    capsys.readouterr()
    quiet = progress_bar(3, False)   # also what a run without a terminal gets: no tqdm import
    assert not isinstance(quiet, tqdm)
    quiet.update(1)
    quiet.set_postfix_str("x")
    quiet.write("hairpass: frame 2 failed: why")
    quiet.close()
    assert capsys.readouterr().err == "hairpass: frame 2 failed: why\n"
