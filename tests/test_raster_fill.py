"""The compute rasterisers' fill rule (glsl/raster_triangles.glsl, the walk both compute passes use:
render_ribbon_raster.comp.glsl and shadow_deep_raster.comp.glsl), against an exact count in integers.

A triangle strip of quads (each the triangles (aL, aR, bL) and (aR, bR, bL), as a ribbon's) with
integer vertices, so that many pixel centres (at half-integers) lie exactly on the edges the
triangles share: each quad's diagonal and the row edge between two quads. A pixel centre inside the
strip, or on an edge two of its triangles share, is given by exactly one quad's walk; one outside is
given by none; one on the strip's outline by at most one. The weights the walk returns are the
centre's barycentric ones (they rebuild it, they are >= 0, they sum to 1). Both windings."""

import numpy as np
import pytest

from test_shading import run_harness


def strip(rng, n=24, mirror=False):
    """(n + 1) rows of a strip, L (n + 1, 2) and R (n + 1, 2) integer points, every quad convex."""
    while True:
        y = np.cumsum(rng.integers(3, 6, n + 1))
        xl = rng.integers(0, 7, n + 1)
        L = np.stack([xl, y + rng.integers(-1, 2, n + 1)], 1)
        R = np.stack([xl + rng.integers(2, 8, n + 1), y + rng.integers(-1, 2, n + 1)], 1)
        if mirror:   # the other winding: every triangle's orientation flips
            L, R = L * [-1, 1] + [20, 0], R * [-1, 1] + [20, 0]
        quads = [(L[k], R[k], R[k + 1], L[k + 1]) for k in range(n)]
        if all(convex(q) for q in quads):
            return L, R


def cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def convex(q) -> bool:
    turns = [np.sign(cross(q[(i + 1) % 4] - q[i], q[(i + 2) % 4] - q[(i + 1) % 4])) for i in range(4)]
    return all(t == turns[0] for t in turns) and turns[0] != 0


def in_closed(tri, c) -> np.ndarray:
    """Whether the points c (N, 2) lie in the closed triangle (exact: integers)."""
    v0, v1, v2 = tri
    o = np.sign(cross(v1 - v0, v2 - v0))
    return ((o * cross(v1 - v0, c - v0) >= 0) & (o * cross(v2 - v1, c - v1) >= 0)
            & (o * cross(v0 - v2, c - v2) >= 0))


def on_segment(p, q, c) -> np.ndarray:
    lo, hi = np.minimum(p, q), np.maximum(p, q)
    return (cross(q - p, c - p) == 0) & (c >= lo).all(1) & (c <= hi).all(1)


@pytest.mark.parametrize("mirror", [False, True])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_each_pixel_centre_of_a_strip_is_given_once_and_the_weights_rebuild_it(gl, seed, mirror):
    rng = np.random.default_rng(seed)
    L, R = strip(rng, mirror=mirror)
    n = len(L) - 1
    lo = np.minimum(L.min(0), R.min(0)) - 2
    hi = np.maximum(L.max(0), R.max(0)) + 2
    W, H = hi - lo + 1
    counts = gl.buffer(np.zeros(W * H, np.uint32).tobytes())

    def bind(cs):
        counts.bind_to_storage_buffer(2)
        cs["hp_clip_lo"] = tuple(int(v) for v in lo)
        cs["hp_clip_hi"] = tuple(int(v) for v in hi)
        cs["hp_count_w"] = int(W)

    quads = np.array([[[*L[k], *R[k]], [*L[k + 1], *R[k + 1]]] for k in range(n)], np.float32)
    try:
        out = run_harness(gl, "raster_triangles", quads, 1, bind)[:, 0]
        got = np.frombuffer(counts.read(), np.uint32).reshape(H, W)
    finally:
        counts.release()

    # the reference, in integers: every pixel centre of the window, doubled (vertices even, centres odd)
    ys, xs = np.mgrid[lo[1]:hi[1] + 1, lo[0]:hi[0] + 1]
    c2 = np.stack([2 * xs + 1, 2 * ys + 1], -1).reshape(-1, 2)
    L2, R2 = 2 * L, 2 * R
    tris = [t for k in range(n) for t in ((L2[k], R2[k], L2[k + 1]), (R2[k], R2[k + 1], L2[k + 1]))]
    covered = np.zeros(len(c2), bool)
    for t in tris:
        covered |= in_closed(t, c2)
    outline = [(L2[0], R2[0]), (L2[n], R2[n])] + [(S[k], S[k + 1]) for S in (L2, R2) for k in range(n)]
    on_outline = np.zeros(len(c2), bool)
    for p, q in outline:
        on_outline |= on_segment(p, q, c2)
    shared = [(R2[k], L2[k + 1]) for k in range(n)] + [(L2[k], R2[k]) for k in range(1, n)]
    on_shared = np.zeros(len(c2), bool)
    for p, q in shared:
        on_shared |= on_segment(p, q, c2) & ~on_outline

    g = got.reshape(-1)
    assert on_shared.sum() >= 10   # the ties this is about: centres exactly on shared edges
    assert (g[covered & ~on_outline] == 1).all(), "a centre inside the strip given twice or not at all"
    assert (g[on_shared] == 1).all(), "a centre on a shared edge given twice or not at all"
    assert (g[~covered] == 0).all(), "a centre outside the strip given"
    assert (g[on_outline] <= 1).all()
    assert out[:, 0].sum() == g.sum()
    assert out[:, 1].max() < 1e-4                       # sum k v = the pixel's centre
    assert out[:, 2].min() >= -1e-6                     # no negative weight
    assert out[:, 3].max() < 1e-5                       # they sum to 1
