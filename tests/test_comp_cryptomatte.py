import numpy as np
import pytest

from comp import GraphError, Graph
from comp.image import planes
from comp.nodes.cryptomatte import Cryptomatte
from hairpass import cryptomatte, exr

NAMES = ["body", "mane", "whiskers", "skin"]


def stream(rng, ranks=4):
    cover = rng.dirichlet(np.ones(4), size=(6, 5)).astype(np.float32) * rng.uniform(0.5, 1, (6, 5, 1))
    cover[0, 0] = [0.0, 0.0, 0.0, 0.0]
    cover[1, 1] = [0.0, 0.9, 0.0, 0.1]
    layers = cryptomatte.rank_layers("CryptoHair", NAMES, cover, ranks)
    rgba = rng.uniform(0, 1, (6, 5, 4)).astype(np.float32)
    p = planes(rgba, **layers)
    p.meta.update(cryptomatte.metadata("CryptoHair", NAMES))
    return p, cover, layers, rgba


def test_a_matte_from_names(tmp_path):
    p, cover, layers, rgba = stream(np.random.default_rng(0))
    out = Cryptomatte(names=["mane", "whiskers"]).apply(in_=p)
    np.testing.assert_allclose(out.rgba[..., 3], cover[..., 1] + cover[..., 2], rtol=1e-6)
    np.testing.assert_array_equal(out.rgba[..., :3], rgba[..., :3])
    assert out.layers["CryptoHair00"] is p.layers["CryptoHair00"]   # other layers pass through
    matte = Cryptomatte(names=["skin"], output="matte").apply(in_=p).rgba
    assert np.array_equal(matte[..., 0], matte[..., 3]) and np.allclose(matte[..., 3], cover[..., 3])
    keyed = Cryptomatte(names=["body"], output="keyed").apply(in_=p).rgba
    np.testing.assert_allclose(keyed, rgba * cover[..., :1], rtol=1e-6)
    everything = Cryptomatte(names=NAMES).apply(in_=p).rgba[..., 3]
    np.testing.assert_allclose(everything, cover.sum(-1), rtol=1e-5, atol=1e-7)


def test_fewer_ranks_keep_the_largest():
    p, cover, _, _ = stream(np.random.default_rng(1), ranks=2)
    out = Cryptomatte(names=["mane"]).apply(in_=p).rgba[..., 3]
    assert out[1, 1] == pytest.approx(0.9)
    top2 = np.sort(cover, -1)[..., -2:]
    picked = Cryptomatte(names=NAMES).apply(in_=p).rgba[..., 3]
    np.testing.assert_allclose(picked, top2.sum(-1), rtol=1e-5, atol=1e-7)


def test_names_not_in_the_manifest_and_missing_layers_are_errors():
    p, *_ = stream(np.random.default_rng(2))
    with pytest.raises(GraphError, match=r"\['tail'\] are not in CryptoHair's manifest .*body, mane, skin, whiskers"):
        Cryptomatte("c", names=["tail"]).apply(in_=p)
    with pytest.raises(GraphError, match="no rank layers CryptoAsset00.*CryptoHair"):
        Cryptomatte("c", names=["body"], layer="CryptoAsset").apply(in_=p)


def test_from_a_file_through_read(tmp_path):
    p, cover, layers, rgba = stream(np.random.default_rng(3))
    exr.write(tmp_path / "c.exr", {"": rgba, **layers}, cryptomatte.metadata("CryptoHair", NAMES))
    g = Graph()
    g.add("Read", "read", file=str(tmp_path / "c.exr"))
    g.add("Cryptomatte", "pick", {"in": "read"}, names=["whiskers"])
    np.testing.assert_allclose(g.evaluate("pick").rgba[..., 3], cover[..., 2], rtol=1e-6)
