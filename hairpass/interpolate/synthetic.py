"""Small control-hair sets made in memory: for tests, the benchmark and the docs' pictures.

Not a groom (that is hairpass.groom): straight or gently bent hairs along the vertex normals.
"""

from __future__ import annotations

import numpy as np

from ..model import ControlHairs


def icosphere(level: int = 1, radius: float = 1.0):
    """(V, 3) float64 unit-sphere vertices × radius and (T, 3) int32 outward-wound triangles."""
    t = (1 + 5 ** 0.5) / 2
    V = [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t], [0, -1, -t], [0, 1, -t],
         [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]]
    F = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2],
         [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5],
         [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]]
    V = [np.array(v, float) / np.linalg.norm(v) for v in V]
    for _ in range(level):
        mid: dict = {}
        out = []

        def m(i, j):
            key = (min(i, j), max(i, j))
            if key not in mid:
                p = V[i] + V[j]
                mid[key] = len(V)
                V.append(p / np.linalg.norm(p))
            return mid[key]
        for a, b, c in F:
            ab, bc, ca = m(a, b), m(b, c), m(c, a)
            out += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
        F = out
    return np.array(V) * radius, np.array(F, np.int32)


def from_mesh(P, triangles, density: float = 400.0, length: float = 0.1, bend: float = 0.0,
              root_width: float = 0.002, tip_width: float = 0.0005, seed: int = 1,
              triangle_id=None, rest_P=None) -> ControlHairs:
    """Control hairs at the vertices of a triangle mesh (one point per vertex), along the normals.

    ``bend`` tilts each hair's upper CVs sideways by a per-vertex random direction × bend × length.
    ``rest_P`` (default P) gives the rest areas and the rest normals, as a groom would.
    """
    P = np.asarray(P, np.float64)
    tri = np.asarray(triangles, np.int32)
    rest = P if rest_P is None else np.asarray(rest_P, np.float64)

    def normals(X):
        fn = np.cross(X[tri[:, 1]] - X[tri[:, 0]], X[tri[:, 2]] - X[tri[:, 0]])
        n = np.zeros_like(X)
        for j in range(3):
            np.add.at(n, tri[:, j], fn)
        return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)

    n_rest, n_now = normals(rest), normals(P)
    V = len(P)
    rng = np.random.default_rng(seed)
    side = rng.normal(size=(V, 3))
    side -= (side * n_now).sum(1, keepdims=True) * n_now
    side /= np.maximum(np.linalg.norm(side, axis=1, keepdims=True), 1e-300)
    s = np.array([0, 1 / 3, 2 / 3, 1.0])
    cvs = (P[:, None, :] + length * s[None, :, None] * n_now[:, None, :]
           + bend * length * (s ** 2)[None, :, None] * side[:, None, :])
    area = 0.5 * np.linalg.norm(np.cross(rest[tri[:, 1]] - rest[tri[:, 0]], rest[tri[:, 2]] - rest[tri[:, 0]]), axis=1)
    uv = np.stack([np.arctan2(P[:, 2], P[:, 0]) / (2 * np.pi) + 0.5,
                   P[:, 1] / max(np.abs(P[:, 1]).max(), 1e-12) * 0.5 + 0.5], axis=1)
    tid = np.arange(len(tri), dtype=np.int64) if triangle_id is None else np.asarray(triangle_id, np.int64)
    f32 = np.float32
    return ControlHairs(
        triangle_id=tid, triangles=tri, density=np.full(len(tri), density, f32), rest_area=area.astype(f32),
        cvs=cvs.astype(f32), normal=n_rest.astype(f32), uv=uv.astype(f32),
        root_width=np.full(V, root_width, f32), tip_width=np.full(V, tip_width, f32),
        root_colour=np.tile(np.array([0.25, 0.16, 0.10], f32), (V, 1)),
        tip_colour=np.tile(np.array([0.60, 0.48, 0.33], f32), (V, 1)),
        opacity=np.tile(np.array([1.0, 0.6], f32), (V, 1)), vertex=np.arange(V, dtype=np.int64)).validate()
