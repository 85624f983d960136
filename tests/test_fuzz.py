"""The fuzz suite, briefly (``make fuzz`` runs it at length): every reader, a fixed seed, a few hundred
mutated cases each, in worker processes with a bounded address space and a time limit per case.

A case passes when the reader returns valid data or raises a HairpassError of one line naming the
file; anything else — a traceback, a hang, a crash, an allocation over the bound, NaN or negative
geometry accepted — is a defect, listed with the folder it was saved to. See tests/fuzzlib.py.
"""

import os

import pytest

import fuzzlib

CASES = int(os.environ.get("HAIRPASS_FUZZ_CASES", "200"))   # per reader
SEED = int(os.environ.get("HAIRPASS_FUZZ_SEED", "18"))
# a whole render costs ~0.4 s a case on llvmpipe: a few here, 10,000 in make fuzz
COUNTS = {r: (CASES // 8 if r == "render" else CASES) for r in fuzzlib.READERS}


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    save = tmp_path_factory.mktemp("fuzz-findings")
    rep = fuzzlib.run(COUNTS, SEED, jobs=2, save=save)
    print("\n" + rep.summary())
    return rep


@pytest.mark.parametrize("reader", list(fuzzlib.READERS))
def test_reader_survives_its_fuzz_cases(campaign, reader):
    assert campaign.cases.get(reader) == COUNTS[reader]
    found = [f for f in campaign.findings if f.reader == reader]
    assert not found, "\n".join(f"case {f.case} ({f.seed}): {f.kind}: {f.detail[:400]} {f.where} -> {f.saved}"
                                for f in found[:10])


def test_the_mutations_reach_the_readers(campaign):
    """Not every case an error at the first byte: each reader also meets mutated files it can read."""
    for reader, o in campaign.outcomes.items():
        assert o.get("ok", 0) + o.get("error", 0) == COUNTS[reader], (reader, o)
        assert o.get("ok", 0) >= 0.02 * COUNTS[reader], (reader, o)


def test_a_defect_is_found_and_saved(tmp_path, monkeypatch):
    """The harness itself: a reader that lets an internal exception out, or accepts NaN, is caught."""
    def leaky(d, main):
        raise KeyError(None)

    def accepting(d, main):
        return "accepted a NaN point"

    monkeypatch.setitem(fuzzlib.READERS, "leaky", leaky)
    res = fuzzlib._run_case("leaky", tmp_path, "x")
    assert fuzzlib._judge(res, ["x"], tmp_path)[0] == "traceback"
    monkeypatch.setitem(fuzzlib.READERS, "accepting", accepting)
    res = fuzzlib._run_case("accepting", tmp_path, "x")
    assert fuzzlib._judge(res, ["x"], tmp_path) == ("accepted", "accepted a NaN point")
    assert fuzzlib._judge({"status": "error", "msg": "bad value\nsecond line"}, ["x"], tmp_path)[0] == "message"
    assert fuzzlib._judge({"status": "error", "msg": "bad value"}, ["x.obj"], tmp_path)[0] == "message"
    assert fuzzlib._judge({"status": "error", "msg": "/a/x.obj:3: bad value"}, ["x.obj"], tmp_path) is None


def test_mutations_are_the_same_for_a_seed():
    import random

    data = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
    a = [fuzzlib.mutate(data, "skin.obj", random.Random(f"7:{i}")) for i in range(50)]
    b = [fuzzlib.mutate(data, "skin.obj", random.Random(f"7:{i}")) for i in range(50)]
    assert a == b and len(set(a)) > 30 and all(len(x) < fuzzlib.MAX_INPUT for x in a)


def test_an_error_naming_the_file_a_graph_reads_names_a_file(tmp_path):
    """A mutated comp graph may point its Read anywhere; an error naming that file names the user's file."""
    import json
    g = tmp_path / "graph.json"
    g.write_text(json.dumps({"hairpass_comp": 1, "output": "read", "nodes": [
        {"name": "read", "type": "Read", "params": {"file": "../elsewhere/x.exr"}, "inputs": {}}]}))
    names = ["graph.json"] + fuzzlib._referenced(g)
    assert fuzzlib._judge({"status": "error", "msg": "../elsewhere/x.exr: not a readable EXR file"},
                          names, tmp_path) is None
    assert fuzzlib._referenced(tmp_path / "scene.toml") == []
