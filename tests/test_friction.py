"""What a newcomer met (issue 18): the help, the groom's silence, the tutorial's commands, the docs'
channel names, frame ranges, a still logged as a still, the demo's options checked first."""

import re
import subprocess
import sys
from pathlib import Path

import pytest
from test_groom_helpers import grid

from conftest import ROOT, run_cli
from hairpass import obj
from hairpass.errors import InputError
from hairpass.files import parse_frames


def hairpass(*argv, cwd=None):
    """``hairpass`` in its own process, stderr a pipe (a log, not a terminal)."""
    r = subprocess.run([sys.executable, "-m", "hairpass.cli", *map(str, argv)], capture_output=True, text=True,
                       cwd=cwd)
    return r.returncode, r.stdout, r.stderr


def test_help_is_a_whole_sentence_without_markup():
    code, out, _ = run_cli("--help")
    assert code == 0
    head = out.split("positional arguments")[0]
    assert "``" not in head and ":mod:" not in head
    description = " ".join(head.split("\n", 2)[2].split())
    assert description.endswith(".") and "its own --help" in description


@pytest.mark.parametrize("spec, says", [
    ("1,,2", "an empty item between commas"), (",", "an empty item"), ("-1", "frame -1 is negative"),
    ("3--2", "negative"), ("5-1", "the end is before the start"), ("1-2x0", "step"), ("a", "bad frame range 'a'"),
    ("\u0663", "bad frame range"), ("1-99999999999", "more than 1,000,000 frames"),
])
def test_frame_ranges_say_what_is_wrong(spec, says):
    with pytest.raises(InputError, match=re.escape(says)):
        parse_frames(spec)


def test_frames_from_zero():
    assert parse_frames("0-2,7") == [0, 1, 2, 7]


def test_groom_says_what_it_wrote_and_a_plain_preview_name_with_frames(tmp_path):
    g = grid(4)
    obj.write(tmp_path / "rest.obj", g)
    for f in (1, 2):
        obj.write(tmp_path / f"anim.{f:04d}.obj", g)
    # the tutorial's command with its --preview groom.png
    code, out, err = run_cli("groom", tmp_path / "rest.obj", "--frame", tmp_path / "anim.####.obj",
                             "--frames", "1-2", "-o", tmp_path / "c.####.xml", "--preview", tmp_path / "groom.png")
    assert code == 0, err
    assert (tmp_path / "groom.png").is_file() and (tmp_path / "c.0001.xml").is_file()
    lines = out.strip().splitlines()
    assert len(lines) == 3 and "c.0001.xml" in lines[0] and "control hairs" in lines[0]
    assert "guard hairs ([guard] density = 6, the default; 0 for none)" in lines[0]
    assert "groom.png" in lines[1] and "frame 1" in lines[1]
    # and with #### one picture a frame
    code, out, err = run_cli("groom", tmp_path / "rest.obj", "--frame", tmp_path / "anim.####.obj",
                             "--frames", "1-2", "-o", tmp_path / "c.####.xml", "--preview", tmp_path / "g.####.png",
                             "-p", _no_guard(tmp_path))
    assert code == 0, err
    assert (tmp_path / "g.0001.png").is_file() and (tmp_path / "g.0002.png").is_file()
    assert "no guard hairs" in out


def _no_guard(tmp_path):
    p = tmp_path / "groom.toml"
    p.write_text("[guard]\ndensity = 0.0\n")
    return p


def test_demo_checks_its_options_before_making_anything(tmp_path):
    code, _, err = run_cli("demo", "--density", "-5", "-o", tmp_path / "out")
    assert code == 1 and "--density -5" in err and "groom.toml" not in err and err.count("\n") == 1
    assert not (tmp_path / "out").exists()
    code, _, err = run_cli("demo", "--resolution", "99999x10", "-o", tmp_path / "out")
    assert code == 1 and "--resolution 99999x10" in err and not (tmp_path / "out").exists()


def test_a_still_logs_as_a_still_and_the_docs_name_the_files_channels(tmp_path):
    """`hairpass -v render` of a still says "still", never "frame None", and draws no bar into a log;
    docs/render.md's layer table names each layer's channels as the rendered file has them."""
    from test_shots import make_shot

    from hairpass import exr

    scene = make_shot(tmp_path / "in", still=True)
    code, _, err = hairpass("-v", "render", scene, "-o", tmp_path / "still.exr", "--no-cache")
    assert code == 0, err
    assert "frame None" not in err and "still:" in err and "\r" not in err
    names = exr.layer_names(tmp_path / "still.exr")
    have: dict[str, list[str]] = {}
    for n in names:
        layer, _, c = n.rpartition(".")
        have.setdefault(re.sub(r"_key$", "_<light>", layer), []).append(c)
    text = (ROOT / "docs" / "render.md").read_text()
    rows = re.findall(r"^\| `([^`]*)` \| ([A-Z](?: [A-Z])*) \|", text, re.M)
    documented = {"" if layer == '""' else layer: chans.split() for layer, chans in rows}
    assert {"", "tangent", "position", "normal", "v", "depth", "skin", "shadow_<light>"} <= set(documented)
    for layer, chans in documented.items():
        if layer in have:
            assert sorted(have[layer]) == sorted(chans), (layer, have[layer], chans)
    for layer in ("tangent", "position", "normal"):
        assert documented[layer] == ["R", "G", "B"]
