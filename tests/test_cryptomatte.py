"""Cryptomatte 1.2: MurmurHash3_32 against the specification's published ids, the id conversion, the
metadata key, the manifest, and the rank layers."""

import json
import struct

import numpy as np

from hairpass import cryptomatte

# Psyop/Cryptomatte, nuke/cryptomatte_utilities_tests.py: the float ids of these names
SPEC = {"hello": 6.0705627102400005616e-17, "cube": -4.08461912519e+15, "sphere": 2.79018604383e+15,
        "plane": 3.66557617593e-11, "равнина": -1.3192631212399999468e-25, "mädchen": 6.2361298211599995797e+25}


def test_ids_are_the_specifications():
    for name, value in SPEC.items():
        assert cryptomatte.id_float(name) == np.float32(value), name


def test_murmur3_reference_values():
    # smhasher's MurmurHash3_x86_32 with seed 0 (and the tail cases of 1, 2, 3 bytes)
    assert cryptomatte.murmur3_32(b"") == 0
    assert cryptomatte.murmur3_32(b"", 1) == 0x514E28B7
    assert cryptomatte.murmur3_32(b"hello") == 0x248BFA47
    assert cryptomatte.murmur3_32(b"a") == 0x3C2569B2
    assert cryptomatte.murmur3_32(b"ab") == 0x9BBFD75F
    assert cryptomatte.murmur3_32(b"abc") == 0xB3DD93FA


def test_ids_are_never_denormal_infinite_or_nan():
    names = [f"group{i}" for i in range(5000)]
    exps = np.array([(cryptomatte.id_bits(n) >> 23) & 0xFF for n in names])
    assert exps.min() > 0 and exps.max() < 255
    assert np.isfinite([cryptomatte.id_float(n) for n in names]).all()


def test_key_manifest_and_metadata():
    # the key is the first 7 hex digits of the layer name's id
    bits = struct.unpack("<I", struct.pack("<f", cryptomatte.id_float("CryptoHair")))[0]
    assert cryptomatte.key("CryptoHair") == f"{bits:08x}"[:7]
    meta = cryptomatte.metadata("CryptoHair", ["body", "skin"])
    k = f"cryptomatte/{cryptomatte.key('CryptoHair')}/"
    assert meta[k + "name"] == "CryptoHair" and meta[k + "hash"] == "MurmurHash3_32"
    assert meta[k + "conversion"] == "uint32_to_float32"
    man = json.loads(meta[k + "manifest"])
    assert man == {"body": f"{cryptomatte.id_bits('body'):08x}", "skin": f"{cryptomatte.id_bits('skin'):08x}"}
    assert cryptomatte.find(meta) == ("CryptoHair", man)


def test_rank_layers_order_by_coverage_and_decode():
    names = ["a", "b", "c"]
    cover = np.array([[[0.2, 0.5, 0.0], [0.0, 0.0, 0.0]], [[0.1, 0.1, 0.7], [0.3, 0.0, 0.0]]], np.float32)
    layers = cryptomatte.rank_layers("CryptoHair", names, cover, 3)
    assert list(layers) == ["CryptoHair00", "CryptoHair01"]
    r0, r1 = layers["CryptoHair00"], layers["CryptoHair01"]
    ida, idb, idc = (cryptomatte.id_float(n) for n in names)
    assert list(r0[0, 0]) == [idb, 0.5, ida, np.float32(0.2)] and list(r1[0, 0]) == [0, 0, 0, 0]
    assert list(r0[1, 0]) == [idc, np.float32(0.7), ida, np.float32(0.1)]   # a tie: the names' order
    assert list(r1[1, 0][:2]) == [idb, np.float32(0.1)]
    assert list(r0[0, 1]) == [0, 0, 0, 0]                                 # nothing: id 0, coverage 0
    for i, n in enumerate(names):
        np.testing.assert_array_equal(cryptomatte.matte([r0, r1], [n]), cover[..., i])
    np.testing.assert_allclose(cryptomatte.matte([r0, r1], names), cover.sum(-1), rtol=1e-6)
