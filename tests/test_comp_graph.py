"""The graph: checking, content hashes, the bounded cache, region of interest and proxy."""

import numpy as np
import pytest

from comp import Cache, Graph, GraphError
from hairpass import exr


@pytest.fixture
def passes(tmp_path):
    rng = np.random.default_rng(1)
    rgba = rng.uniform(0, 1, (24, 40, 4)).astype(np.float32)
    path = tmp_path / "in.0001.exr"
    exr.write(path, {"": rgba, "shadow_key": rng.uniform(0, 1, (24, 40, 1)).astype(np.float32)})
    return tmp_path / "in.####.exr", rgba


def chain(pattern, **kw):
    """Read -> Grade -> Brightness -> Blur; whole-region nodes unless told (strips: test_comp_strips.py)."""
    g = Graph(**(kw or {"strip_rows": 0}))
    g.add("Read", "read", file=str(pattern))
    g.add("Grade", "grade", {"in": "read"}, gain=2.0)
    g.add("Brightness", "bright", {"in": "grade"}, value=0.5)
    g.add("Blur", "blur", {"in": "bright"}, size=1.5)
    return g


def test_a_downstream_change_hits_the_cache_upstream(passes):
    g = chain(passes[0])
    g.evaluate(frame=1)
    assert dict(g.computed) == {"read": 1, "grade": 1, "bright": 1, "blur": 1}
    g["blur"].set(size=2.0)
    g.evaluate(frame=1)
    assert g.computed["read"] == 1 and g.computed["grade"] == 1 and g.computed["bright"] == 1
    assert g.computed["blur"] == 2
    g.evaluate(frame=1)  # nothing changed: all from the cache
    assert sum(g.computed.values()) == 5


def test_an_upstream_change_misses_downstream(passes):
    g = chain(passes[0])
    g.evaluate(frame=1)
    before = {n: g.hash(n, frame=1) for n in g.nodes}
    g["grade"].set(gain=3.0)
    after = {n: g.hash(n, frame=1) for n in g.nodes}
    assert before["read"] == after["read"]
    assert all(before[n] != after[n] for n in ("grade", "bright", "blur"))
    g.evaluate(frame=1)
    assert g.computed["read"] == 1 and g.computed["grade"] == 2 and g.computed["blur"] == 2


def test_hash_depends_on_frame_and_file_content(passes, tmp_path):
    g = chain(passes[0])
    h1 = g.hash(frame=1)
    assert g.hash(frame=2) != h1
    exr.write(tmp_path / "in.0001.exr", {"": np.zeros((24, 40, 4), np.float32)})
    assert g.hash(frame=1) != h1  # the Read's hash has the file's size and mtime


@pytest.mark.parametrize("strips", [0, 8])
def test_cached_results_are_read_only(passes, strips):
    g = chain(passes[0], strip_rows=strips, threads=2)
    out = g.evaluate("grade", frame=1)  # (with strips: joined from read-only strips, read-only too)
    with pytest.raises(ValueError):
        out.rgba[0, 0, 0] = 1.0


def test_the_cache_is_bounded():
    c = Cache(max_bytes=1000)
    from comp.image import planes

    for i in range(5):
        c.put(str(i), planes(np.zeros((5, 5, 4), np.float32)), 400)
    assert c.bytes <= 1000 and len(c) == 2
    assert c.get("0") is None and c.get("4") is not None


def test_roi_is_the_crop_of_the_whole(passes):
    g = chain(passes[0])
    full = g.evaluate(frame=1).rgba
    part = g.evaluate(frame=1, roi=(5, 3, 20, 17))
    assert part.box == (5, 3, 20, 17)
    np.testing.assert_allclose(part.rgba, full[3:17, 5:20], atol=1e-6)


def test_proxy_halves_the_picture_and_scales_the_blur(passes):
    g = chain(passes[0])
    half = g.evaluate(frame=1, proxy=0.5)
    assert half.format == (20, 12) and half.rgba.shape == (12, 20, 4)
    full = g.evaluate(frame=1).rgba
    # a proxy is a quick look: close to the full picture shrunk, not equal
    from skimage.transform import resize

    shrunk = resize(full, (12, 20, 4), anti_aliasing=True, preserve_range=True)
    assert np.abs(half.rgba - shrunk).mean() < 0.05


def test_the_output_is_the_last_node_added_and_insert_rewires(passes):
    g = chain(passes[0])
    assert g.output == "blur"
    g.insert("Grade", after="read", name="pre", gain=0.5)
    assert g["grade"].inputs_from["in"] == "pre" and g["pre"].inputs_from["in"] == "read"
    assert g.output == "blur"


# --- bad graphs ---

def test_a_cycle_is_named():
    g = Graph()
    g.add("Grade", "a", {"in": "b"})
    g.add("Grade", "b", {"in": "a"})
    with pytest.raises(GraphError, match=r"cycle: (a -> b -> a|b -> a -> b)"):
        g.check("a")


def test_unknown_type():
    with pytest.raises(GraphError, match="unknown node type 'Blurr'"):
        Graph().add("Blurr")


def test_missing_and_dangling_inputs():
    g = Graph()
    g.add("Over", "over", {"fg": "nowhere"})
    with pytest.raises(GraphError, match="node 'over' \\(Over\\): input 'fg' comes from 'nowhere'"):
        g.check()
    g["over"].inputs_from.pop("fg")
    with pytest.raises(GraphError, match="node 'over' \\(Over\\): input 'fg' is not connected"):
        g.check()


def test_wrong_parameter_types_name_the_node():
    g = Graph()
    with pytest.raises(GraphError, match="node 'b' \\(Brightness\\): parameter 'value' must be a finite number"):
        g.add("Brightness", "b", value="bright")
    with pytest.raises(GraphError, match="parameter 'value' must be a finite number in \\[0.0, inf\\]"):
        g.add("Brightness", "b2", value=-1.0)
    with pytest.raises(GraphError, match="no parameter 'valeu'"):
        g.add("Brightness", "b3", valeu=1.0)
    with pytest.raises(GraphError, match="parameter 'gamma' must be a number or three numbers"):
        g.add("Grade", "g", gamma=[1, 2])
    with pytest.raises(GraphError, match="parameter 'channels' must be a string among 'rgb', 'rgba'"):
        g.add("Add", "add", channels="rg")
    # a value changed behind set()'s back is caught by check()
    n = g.add("Grade", "g2")
    n.values["gain"] = "x"
    with pytest.raises(GraphError, match="node 'g2'"):
        g.check("g2")


def test_unknown_input_name_and_duplicate_node():
    g = Graph()
    with pytest.raises(GraphError, match="no input 'A'; it has: fg, bg"):
        g.add("Over", "o", {"A": "x"})
    g.add("Constant", "c")
    with pytest.raises(GraphError, match="already has a node of that name"):
        g.add("Constant", "c")


def test_inputs_of_different_sizes():
    g = Graph()
    g.add("Constant", "a", width=8, height=8)
    g.add("Constant", "b", width=4, height=8)
    g.add("Over", "o", {"fg": "a", "bg": "b"})
    with pytest.raises(GraphError, match="node 'o' \\(Over\\): inputs differ in size"):
        g.evaluate()


def test_a_node_keeps_its_last_two_versions(passes):
    g = chain(passes[0])
    g.evaluate("bright", frame=1)
    for v in (0.6, 0.5, 0.6, 0.5):  # toggling between two values: all hits after the first of each
        g["bright"].set(value=v)
        g.evaluate("bright", frame=1)
    assert g.computed["bright"] == 2
    g["bright"].set(value=0.7)
    g.evaluate("bright", frame=1)
    g["bright"].set(value=0.6)  # pushed out by 0.5 and 0.7
    g.evaluate("bright", frame=1)
    assert g.computed["bright"] == 4
