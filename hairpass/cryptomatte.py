"""ID mattes in the Cryptomatte 1.2 layout (Friedman & Jones 2015, Psyop's specification), so that Nuke's
and Gaffer's Cryptomatte tools pick a groom by its name.

A Cryptomatte of name ``N`` (here ``CryptoHair``) is a set of rank layers ``N00``, ``N01``, … of four
float32 channels each: ``R`` = the id of rank 2k, ``G`` its coverage, ``B`` = the id of rank 2k + 1,
``A`` its coverage, ranks ordered by coverage, largest first; an unused rank is id 0 with coverage 0.
An id is the 32 bits of MurmurHash3_32 (x86, seed 0) of the object's UTF-8 name read as a float32,
with the exponent bits nudged where they would make a denormal, an infinity or a NaN (the
specification's ``uint32_to_float32``). The file's header says, for the key ``k`` = the first 7 hex
digits of the hash of ``N``: ``cryptomatte/k/name`` = N, ``…/hash`` = ``MurmurHash3_32``,
``…/conversion`` = ``uint32_to_float32``, ``…/manifest`` = a JSON object name → the id's 8 hex digits.

Here the names are the scene's hair groups and ``skin``; the coverage of a group in a pixel is the
weight of its fragments in the renderer's blend (the same w_i as the beauty), so a pixel's hair
coverages sum to its ``A``, and the skin's is what the comp's Over lets through, (1 − A) · skin.A.
"""

from __future__ import annotations

import json
import struct

import numpy as np

HAIR = "CryptoHair"
HASH = "MurmurHash3_32"
CONVERSION = "uint32_to_float32"


def murmur3_32(data: bytes, seed: int = 0) -> int:
    """MurmurHash3's x86 32-bit hash (Austin Appleby, public domain) of ``data``, as an unsigned int."""
    c1, c2, mask = 0xCC9E2D51, 0x1B873593, 0xFFFFFFFF
    h = seed & mask
    n = len(data) // 4 * 4
    for (k,) in struct.iter_unpack("<I", data[:n]):
        k = (k * c1) & mask
        k = ((k << 15) | (k >> 17)) & mask
        h ^= (k * c2) & mask
        h = ((h << 13) | (h >> 19)) & mask
        h = (h * 5 + 0xE6546B64) & mask
    tail = data[n:]
    if tail:
        k = int.from_bytes(tail, "little")
        k = (k * c1) & mask
        k = ((k << 15) | (k >> 17)) & mask
        h ^= (k * c2) & mask
    h ^= len(data)
    h ^= h >> 16
    h = (h * 0x85EBCA6B) & mask
    h ^= h >> 13
    h = (h * 0xC2B2AE35) & mask
    return h ^ (h >> 16)


def id_bits(name: str) -> int:
    """The 32 bits of ``name``'s id: its hash with the exponent moved off 0 and 255 (uint32_to_float32)."""
    h = murmur3_32(name.encode("utf-8"))
    if (h >> 23) & 0xFF in (0, 255):
        h ^= 1 << 23
    return h


def id_float(name: str) -> np.float32:
    """``name``'s id as the float32 stored in the rank layers."""
    return np.frombuffer(struct.pack("<I", id_bits(name)), np.float32)[0]


def key(layer: str) -> str:
    """The metadata key of a Cryptomatte: the first 7 hex digits of its name's id."""
    return f"{id_bits(layer):08x}"[:7]


def manifest(names) -> str:
    """The ``manifest`` attribute: JSON, name → the id's 8 hex digits."""
    return json.dumps({n: f"{id_bits(n):08x}" for n in names}, sort_keys=True)


def metadata(layer: str, names) -> dict[str, str]:
    """The four header attributes of the Cryptomatte ``layer`` over ``names``."""
    k = f"cryptomatte/{key(layer)}/"
    return {k + "name": layer, k + "hash": HASH, k + "conversion": CONVERSION, k + "manifest": manifest(names)}


def layer_names(layer: str, ranks: int) -> list[str]:
    """The rank layers holding ``ranks`` ranks: ``CryptoHair00``, ``CryptoHair01``, …"""
    return [f"{layer}{i:02d}" for i in range((ranks + 1) // 2)]


def rank_layers(layer: str, names, cover: np.ndarray, ranks: int) -> dict[str, np.ndarray]:
    """The rank layers (name → (H, W, 4) float32) of the coverages ``cover`` (H, W, len(names)): per
    pixel the ``ranks`` largest, largest first (ties in the names' order); id 0, coverage 0 beyond."""
    cover = np.asarray(cover, np.float32)
    H, W, n = cover.shape
    ids = np.array([id_float(x) for x in names], np.float32)
    order = np.argsort(-cover, axis=-1, kind="stable")[..., :ranks]
    cov = np.take_along_axis(cover, order, axis=-1)
    rid = np.where(cov > 0, ids[order], np.float32(0.0))
    cov = np.where(cov > 0, cov, np.float32(0.0))
    out = {}
    for i, name in enumerate(layer_names(layer, ranks)):
        a = np.zeros((H, W, 4), np.float32)
        for j in range(2):
            r = 2 * i + j
            if r < order.shape[-1]:
                a[..., 2 * j] = rid[..., r]
                a[..., 2 * j + 1] = cov[..., r]
        out[name] = a
    return out


def find(meta: dict, layer: str | None = None) -> tuple[str, dict[str, str]] | None:
    """(the Cryptomatte's name, its manifest name → hex) from an EXR header: the one named ``layer``,
    or the first; None when there is none."""
    for k, v in sorted(meta.items()):
        if k.startswith("cryptomatte/") and k.endswith("/name") and (layer is None or v == layer):
            base = k[: -len("name")]
            try:   # a file's header: any text at all (not JSON, not an object, nested without end)
                names = json.loads(meta.get(base + "manifest", "{}"))
            except (ValueError, TypeError, RecursionError):
                names = {}
            if not isinstance(names, dict):
                names = {}
            return str(v), {str(a): str(b) for a, b in names.items()}
    return None


def matte(ranks: list[np.ndarray], names, planar: bool = False) -> np.ndarray:
    """The matte of ``names`` (each one's coverage summed over every rank that holds its id) from the
    rank layers, in rank order, as (h, w, 4) arrays ((4, h, w) if ``planar``); ids are matched by
    their float32 bits."""
    want = np.array([id_bits(n) for n in names], np.uint32)
    out = None
    for a in ranks:
        a = np.asarray(a, np.float32)
        chans = [a[c] for c in range(4)] if planar else [a[..., c] for c in range(4)]
        if out is None:
            out = np.zeros(chans[0].shape, np.float32)
        for j in (0, 2):
            hit = np.isin(chans[j].view(np.uint32), want)
            out += np.where(hit, chans[j + 1], np.float32(0.0))
    return out
