"""The deep map's resolve and compression (glsl/shadow_resolve.comp.glsl) on fragment lists given
directly: V(z) never increases, the compressed V is within its tolerance of the exact V, nothing is
truncated however long a texel's list."""

import numpy as np
import pytest

from hairpass.shadow import deep
from hairpass.shadow.lightspace import LightFrame

RES = 16
Q = float(deep.Z_LEVELS)   # quantised depth levels


def frame():
    return LightFrame(np.eye(4), RES, 0.0, 1.0, 1.0 / RES, 0.0, "distant", np.array([0.0, 0.0, 1.0]))


def random_lists(seed, long_texels=3):
    rng = np.random.default_rng(seed)
    counts = rng.integers(0, 40, RES * RES)
    counts[rng.choice(RES * RES, long_texels, replace=False)] = 150   # longer than the sort's batch
    texel = np.repeat(np.arange(RES * RES), counts)
    rng.shuffle(texel)
    F = len(texel)
    depth = rng.uniform(0.1, 0.9, F).astype(np.float32)
    depth[rng.random(F) < 0.1] = 0.5   # ties
    alpha = rng.uniform(0.05, 1.0, F)
    mask = rng.integers(1, 1 << 16, F).astype(np.uint32)
    mask[rng.random(F) < 0.2] = 0xFFFF
    skin = np.full((RES, RES), 1e30, np.float32)
    has = rng.random((RES, RES)) < 0.3
    skin[has] = rng.uniform(0.3, 0.95, has.sum())
    return texel, depth, alpha, mask, skin


def exact(texel, depth, alpha, mask, skin, t):
    """The texel's exact V as (quantised depths, V before, V after) at each distinct depth."""
    sel = np.nonzero(texel == t)[0]
    zs = skin.reshape(-1)[t]
    sel = sel[depth[sel] < zs]
    zq = np.floor(depth[sel].astype(np.float64) * Q + 0.5)
    a16 = np.round(alpha[sel] * 65535) / 65535
    order = np.argsort(zq, kind="stable")
    T = np.ones(16)
    out = {}
    for k in order:
        before = T.mean()
        bits = (int(mask[sel][k]) >> np.arange(16)) & 1
        T = np.where(bits == 1, T * (1 - a16[k]), T)
        z = zq[k]
        out.setdefault(z, [before, None])
        out[z][1] = T.mean()
    if zs < 1e29:
        z = np.floor(np.float64(zs) * Q + 0.5)
        out.setdefault(z, [T.mean(), None])
        out[z][1] = 0.0
    keys = sorted(out)
    return np.array(keys), np.array([out[k][0] for k in keys]), np.array([out[k][1] for k in keys])


def evaluate(nodes, zq, side):
    """The stored V at quantised depth zq, just before ('left') or just past ('right') it: nodes are
    depth23 << 9 | step << 8 | value8, linear from a node to the next unless the next is a step (then V
    holds up to it), 1 before the first, the last value past it."""
    z = (nodes >> 9).astype(np.float64)
    v = (nodes & 255).astype(np.float64) / 255
    i = np.searchsorted(z, zq, side=side)
    if i == 0:
        return 1.0
    if i == len(z):
        return v[-1]
    if nodes[i] & 256:
        return v[i - 1]
    return v[i - 1] + (v[i] - v[i - 1]) * (zq - z[i - 1]) / (z[i] - z[i - 1])


def check_texels(index, pool, lists, eps):
    worst = 0.0
    for t in range(RES * RES):
        off, cnt = index.reshape(-1, 2)[t]
        nodes = pool[off:off + cnt]
        zq, vb, va = exact(*lists, t)
        if len(zq) == 0:
            assert cnt == 0
            continue
        # the stored function: depths non-decreasing, values never increasing
        assert np.all(np.diff((nodes >> 9).astype(np.int64)) >= 0)
        assert np.all(np.diff((nodes & 255).astype(np.int64)) <= 0), f"texel {t}: V increases"
        # error at every vertex of the exact function, both sides of each step, and between them
        mids = 0.5 * (zq[:-1] + zq[1:])
        # the GPU rounds depth * (2^23 - 1) in float32: a vertex may sit a quantum off the reference's, so
        # each step is checked two quanta either side of it
        for z, ref_left, ref_right in zip(zq, vb, va):
            worst = max(worst, abs(evaluate(nodes, z - 2, "left") - ref_left),
                        abs(evaluate(nodes, z + 2, "right") - ref_right))
        for z, ref in zip(mids, va[:-1]):
            worst = max(worst, abs(evaluate(nodes, z, "right") - ref))
        worst = max(worst, abs(evaluate(nodes, zq[-1] + 100, "right") - va[-1]))
    return worst


@pytest.mark.parametrize("eps", [0.0, 0.02, 0.08])
def test_compression_within_tolerance_and_monotone(gl, eps):
    lists = random_lists(7)
    index, pool = deep.resolve_fragments(gl, frame(), *lists[:4], eps=eps, skin_depth=lists[4])
    worst = check_texels(index, pool, lists, eps)
    # stored values are rounded to 1/255 after the compressor runs with eps - 0.5/255; the exact V
    # (not quantised) is within half a quantum of what the compressor saw
    assert worst <= eps + 0.5 / 255 + 1e-4, f"error {worst:.4f} over tolerance {eps}"


def test_compression_saves_nodes(gl):
    lists = random_lists(3)
    n = {eps: len(deep.resolve_fragments(gl, frame(), *lists[:4], eps=eps, skin_depth=lists[4])[1])
         for eps in (0.0, 0.05)}
    assert n[0.05] < 0.7 * n[0.0]


def test_long_list_not_truncated(gl):
    """One texel with 500 fragments (31 sort batches): every one counts."""
    F = 500
    rng = np.random.default_rng(1)
    depth = rng.permutation(np.linspace(0.1, 0.9, F)).astype(np.float32)
    alpha = np.full(F, 0.01)
    t = np.full(F, 5)
    index, pool = deep.resolve_fragments(gl, frame(), t, depth, alpha, np.full(F, 0xFFFF), eps=0.0)
    nodes = pool[index.reshape(-1, 2)[5, 0]:][: index.reshape(-1, 2)[5, 1]]
    assert (nodes & 255)[-1] == round(0.99 ** F * 255)
    # the last node sits at the deepest fragment (quantised V stops changing before it, so at or before)
    assert (nodes >> 9)[-1] <= int(0.9 * Q + 0.5)


def test_full_opacity_ends_the_function(gl):
    """Opaque full coverage: V is 0 after it, whatever lies behind."""
    t = np.zeros(3, int)
    depth = np.array([0.2, 0.4, 0.6], np.float32)
    index, pool = deep.resolve_fragments(gl, frame(), t, depth, [0.5, 1.0, 0.5], [0xFFFF] * 3, eps=0.0)
    off, cnt = index.reshape(-1, 2)[0]
    nodes = pool[off:off + cnt]
    # V: 1, a step to 0.5 at 0.2, held, a step to 0 at 0.4: two step nodes; the third fragment adds nothing
    assert list(nodes & 255) == [127, 0] and all(nodes & 256)
    assert evaluate(nodes, 0.1 * Q, "right") == 1.0
    assert evaluate(nodes, 0.3 * Q, "right") == pytest.approx(127 / 255)
    assert evaluate(nodes, 0.5 * Q, "right") == 0.0


def test_result_does_not_depend_on_fragment_order(gl):
    """The GPU links a texel's fragments in whatever order its atomics ran: ties of depth are broken
    by the fragment's own data, so any order gives the same nodes, bit for bit."""
    texel, depth, alpha, mask, skin = random_lists(11)
    rng = np.random.default_rng(2)
    alpha = np.round(alpha, 1)                    # many exact ties of depth and opacity
    mask[rng.random(len(mask)) < 0.5] = 0xFFFF    # ... and of coverage
    first = deep.resolve_fragments(gl, frame(), texel, depth, alpha, mask, eps=0.02, skin_depth=skin)
    for seed in (3, 4):
        p = np.random.default_rng(seed).permutation(len(texel))
        again = deep.resolve_fragments(gl, frame(), texel[p], depth[p], alpha[p], mask[p], eps=0.02,
                                       skin_depth=skin)
        assert np.array_equal(first[0], again[0]) and np.array_equal(first[1], again[1])


@pytest.mark.parametrize("batch", [4, 7])
def test_batch_size_does_not_change_nodes(gl, monkeypatch, batch):
    """A batch is sorted by rank; a list longer than a batch has its rest inserted and the next batch
    starts past the last taken key. A small batch sends the same lists through many batches (ties of
    depth, opacity and coverage straddling their boundaries) that one batch of 64 sorts by rank
    alone: the nodes are the same, bit for bit."""
    texel, depth, alpha, mask, skin = random_lists(5, long_texels=0)
    rng = np.random.default_rng(6)
    alpha = np.round(alpha, 1)
    mask[rng.random(len(mask)) < 0.5] = 0xFFFF
    depth[rng.random(len(depth)) < 0.3] = 0.25   # runs of equal keys longer than a batch
    lists = (texel, depth, alpha, mask)
    monkeypatch.setattr(deep, "BATCH", 64)   # every list (< 40) in one batch
    whole = deep.resolve_fragments(gl, frame(), *lists, eps=0.02, skin_depth=skin)
    monkeypatch.setattr(deep, "BATCH", batch)
    split = deep.resolve_fragments(gl, frame(), *lists, eps=0.02, skin_depth=skin)
    assert np.array_equal(whole[0], split[0]) and np.array_equal(whole[1], split[1])
    assert len(whole[1]) > RES * RES   # the lists made nodes
