"""Graph files: declarative JSON; save -> load gives the same bytes, hashes and pixels."""

import json

import numpy as np
import pytest

from comp import GraphError, fileformat, load, loads, presets, save
from comp.synthetic import passes
from hairpass import exr


def test_save_load_round_trip_same_bytes_hashes_and_pixels(tmp_path):
    exr.write(tmp_path / "p.0003.exr", passes(16, 24, fragments=2))
    g = presets.shake(str(tmp_path / "p.####.exr"))
    g["bright_key"].set(value=0.25)
    g.add("Grade", "grade", {"in": "over"}, gain=[1.1, 1.0, 0.9], gamma=1.2)
    save(g, tmp_path / "g.json")
    g2 = load(tmp_path / "g.json")
    assert fileformat.dumps(g2) == (tmp_path / "g.json").read_text()
    assert g2 == g and g2.output == "grade"
    assert all(g.hash(n, frame=3) == g2.hash(n, frame=3) for n in g.nodes)
    np.testing.assert_array_equal(g.evaluate(frame=3).rgba, g2.evaluate(frame=3).rgba)


def test_every_parameter_is_written_and_types_survive(tmp_path):
    from comp import Graph

    g = Graph()
    g.add("Crop", "crop", box=(1, 2, 3, 4))
    g.add("Read", "read", layers=["a", "b"])
    d = json.loads(fileformat.dumps(g))
    assert d["nodes"][0]["params"] == {"box": [1, 2, 3, 4]}
    g2 = loads(fileformat.dumps(g))
    assert g2["crop"]["box"] == (1, 2, 3, 4) and g2["read"]["layers"] == ("a", "b")


def _graph(**node):
    nd = {"name": "n", "type": "Grade", "params": {}, "inputs": {}}
    nd.update(node)
    return json.dumps({"hairpass_comp": 1, "output": "n", "nodes": [nd]})


@pytest.mark.parametrize("text, message", [
    ("{not json", "not JSON"),
    ('{"hairpass_comp": 2, "nodes": []}', "version"),
    ('{"hairpass_comp": 1, "nodes": [], "code": "x"}', "unknown key"),
    (_graph(type="__import__('os').system('touch pwned')"), "unknown node type"),
    (_graph(params={"gain": "lots"}), "node 'n' \\(Grade\\): parameter 'gain'"),
    (_graph(), "node 'n' \\(Grade\\): input 'in' is not connected"),
    (_graph(inputs={"in": "n"}), "cycle: n -> n"),
    (_graph(extra=1), "node 'n': unknown key"),
])
def test_bad_files_give_errors_naming_the_file_and_node(tmp_path, text, message):
    p = tmp_path / "bad.json"
    p.write_text(text)
    with pytest.raises(GraphError, match=message) as e:
        load(p)
    assert str(p) in str(e.value)
    assert not (tmp_path / "pwned").exists()
