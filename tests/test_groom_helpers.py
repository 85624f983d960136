"""Small synthetic skins for the groom and control-file tests (and a check that they are what they say)."""

import numpy as np

from hairpass.model import Mesh
from hairpass.obj import vertex_normals


def grid(n=6, size=1.0, seam=False, colours=False) -> Mesh:
    """An n x n vertex grid in the xz plane (normal +y), UV = (x, z) / size; triangles in row order.

    ``seam``: the corners of the second triangle of every quad get UVs shifted by +2 (same place in a
    repeating texture, other numbers): every inner vertex then has two distinct UVs, like a UV seam.
    """
    xs = np.linspace(0, size, n)
    X, Z = np.meshgrid(xs, xs, indexing="xy")
    P = np.stack([X.ravel(), np.zeros(n * n), Z.ravel()], 1).astype(np.float32)
    tris = []
    for j in range(n - 1):
        for i in range(n - 1):
            a, b, c, d = j * n + i, j * n + i + 1, (j + 1) * n + i + 1, (j + 1) * n + i
            tris += [(a, d, c), (a, c, b)]  # counter-clockwise seen from +y
    tri = np.asarray(tris, np.int32)
    uv = (P[:, [0, 2]] / size)[tri].astype(np.float32)
    if seam:
        uv[1::2] += 2.0
    C = np.stack([P[:, 0] / size, P[:, 2] / size, np.full(n * n, 0.5)], 1).astype(np.float32) if colours else None
    return Mesh(P=P, N=vertex_normals(P, tri), triangles=tri, uv=uv, vertex_colour=C,
                face=np.arange(len(tri), dtype=np.int32), path="grid.obj").validate()


def bumpy(n=7) -> Mesh:
    """The grid lifted into a bump, so that normals and areas vary."""
    g = grid(n)
    P = g.P.copy()
    P[:, 1] = 0.2 * np.sin(np.pi * P[:, 0]) * np.sin(np.pi * P[:, 2])
    return Mesh(P=P, N=vertex_normals(P, g.triangles), triangles=g.triangles, uv=g.uv, face=g.face,
                path="bumpy.obj").validate()


def moved(mesh: Mesh, R: np.ndarray, t, path="moved.obj") -> Mesh:
    """The mesh moved rigidly: P -> R P + t, normals rotated."""
    P = (mesh.P.astype(np.float64) @ R.T + np.asarray(t)).astype(np.float32)
    N = (mesh.N.astype(np.float64) @ R.T).astype(np.float32)
    return Mesh(P=P, N=N, triangles=mesh.triangles, uv=mesh.uv, vertex_colour=mesh.vertex_colour,
                face=mesh.face, path=path).validate()


def rotation(axis, degrees) -> np.ndarray:
    a = np.asarray(axis, np.float64) / np.linalg.norm(axis)
    th = np.radians(degrees)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


def test_helpers_are_what_they_say():
    g = grid(4)
    assert g.P.shape == (16, 3) and g.triangles.shape == (18, 3)
    assert np.allclose(g.N, [0, 1, 0])
    R = rotation([1, 2, 3], 40)
    assert np.allclose(R @ R.T, np.eye(3)) and np.isclose(np.linalg.det(R), 1)
