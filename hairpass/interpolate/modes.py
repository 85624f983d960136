"""The modes beyond the thesis, applied to a block of interpolated hairs (numpy, vectorised).

- smooth roots (§5.4 faceting): roots on a curved patch through the corners with their vertex normals
  instead of the flat triangle. ``"pn"``: the cubic Bezier triangle of Vlachos et al. 2001 (curved PN
  triangles); ``"phong"``: Phong tessellation (Boubekeur & Alexa 2008) with shape factor alpha. The
  whole hair moves with its root. Vertex normals come from the control roots of *this* frame.
- clumping (§4.5, Bredow 2000): each hair's CVs are pulled toward its clump's centre hair,
  ``P_i += s · (i/3)^rate · (C_i − P_i)``, s = strength × (1 − noise × u_clump). Clump centres lie on a
  barycentric lattice of n × n sub-triangles per triangle (n from the clump size), so a hair's clump
  depends only on its barycentric coordinates: the same on every frame.
- level of detail (§4.1, TressFX, Cook et al. 2007): keep hairs whose rank (a per-hair uniform that
  never changes) is below ``f + band/2``, widen them by ``1/f`` and thin the ones in the band
  ``|rank − f| < band/2`` linearly to zero width, so the expected hair area is exactly kept and hairs
  fade in and out one by one as f changes with the camera instead of popping.
"""

from __future__ import annotations

import numpy as np

from .. import random as rnd


# ---- smooth roots ---------------------------------------------------------------------------------

def vertex_normals(ch) -> np.ndarray:
    """(N, 3) float32 unit normals at the control roots of this frame: area-weighted face normals,
    summed over every triangle sharing the skin vertex (``ch.vertex``; seam duplicates agree), each face
    oriented to agree with the rest normals of its corners."""
    X = ch.cvs[:, 0, :].astype(np.float64)
    tri = ch.triangles
    fn = np.cross(X[tri[:, 1]] - X[tri[:, 0]], X[tri[:, 2]] - X[tri[:, 0]])
    rest = ch.normal[tri].sum(axis=1)
    fn *= np.where((fn * rest).sum(1) < 0, -1.0, 1.0)[:, None]
    key = ch.vertex if ch.vertex is not None else np.arange(ch.n_points)
    uniq, inv = np.unique(key, return_inverse=True)
    acc = np.zeros((len(uniq), 3))
    for j in range(3):
        np.add.at(acc, inv[tri[:, j]], fn)
    n = acc[inv]
    length = np.linalg.norm(n, axis=1, keepdims=True)
    fallback = ch.normal.astype(np.float64)
    n = np.where(length > 0, n / np.maximum(length, 1e-300), fallback)
    return n.astype(np.float32)


def smooth_root_offset(X: np.ndarray, N: np.ndarray, bary: np.ndarray, method: str = "pn",
                       alpha: float = 0.5) -> np.ndarray:
    """(H, 3) displacement from the flat root ``Σ w_i X_i`` to the curved patch.

    X, N: (H, 3, 3) corner roots and unit vertex normals per hair; bary (H, 3).
    """
    X = X.astype(np.float64)
    N = N.astype(np.float64)
    w = bary.astype(np.float64)
    p = np.einsum("hi,hij->hj", w, X)
    if method == "phong":
        d = np.einsum("hij,hij->hi", p[:, None, :] - X, N)
        proj = p[:, None, :] - d[:, :, None] * N
        return (alpha * (np.einsum("hi,hij->hj", w, proj) - p)).astype(np.float32)
    if method != "pn":
        raise ValueError(f"smooth_roots = {method!r}: expected 'pn' or 'phong'")
    b = _pn_points(X, N)
    u, v, t = w[:, 0:1], w[:, 1:2], w[:, 2:3]
    q = (b[300] * u ** 3 + b[30] * v ** 3 + b[3] * t ** 3 + 3 * b[210] * u * u * v + 3 * b[120] * u * v * v
         + 3 * b[201] * u * u * t + 3 * b[21] * v * v * t + 3 * b[102] * u * t * t + 3 * b[12] * v * t * t
         + 6 * b[111] * u * v * t)
    return (q - p).astype(np.float32)


def _pn_points(X: np.ndarray, N: np.ndarray) -> dict[int, np.ndarray]:
    """The ten control points b_ijk of the PN triangle (Vlachos et al. 2001) over corners X with unit
    normals N, (..., 3, 3) float64 each, by their index ijk as a number (b210 -> 210, b021 -> 21)."""
    P1, P2, P3 = X[..., 0, :], X[..., 1, :], X[..., 2, :]
    N1, N2, N3 = N[..., 0, :], N[..., 1, :], N[..., 2, :]

    def edge(Pi, Pj, Ni):  # control point 1/3 along the edge, projected to Pi's tangent plane
        return (2 * Pi + Pj - ((Pj - Pi) * Ni).sum(-1, keepdims=True) * Ni) / 3

    b = {300: P1, 30: P2, 3: P3, 210: edge(P1, P2, N1), 120: edge(P2, P1, N2), 21: edge(P2, P3, N2),
         12: edge(P3, P2, N3), 102: edge(P3, P1, N3), 201: edge(P1, P3, N1)}
    E = (b[210] + b[120] + b[21] + b[12] + b[102] + b[201]) / 6
    b[111] = E + (E - (P1 + P2 + P3) / 3) / 2
    return b


def smooth_root_reach(X: np.ndarray, N: np.ndarray, method: str = "pn",
                      alpha: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """(T, 3) lo, hi float64: a box per triangle holding every displacement :func:`smooth_root_offset`
    makes over it, for any barycentric point. The displacement is itself a Bezier triangle — cubic for
    PN (control points b_ijk − (i X1 + j X2 + k X3)/3, the flat triangle raised to degree 3), quadratic
    for Phong (zero at the corners, α[(π_i(X_j) + π_j(X_i))/2 − (X_i + X_j)/2] on the edges, π_i the
    projection on corner i's tangent plane) — so its values lie in the hull of those control points.

    X, N: (T, 3, 3) corner roots and unit vertex normals per triangle.
    """
    X = X.astype(np.float64)
    N = N.astype(np.float64)
    if method == "phong":
        def proj(q, i):   # q onto corner i's tangent plane
            return q - ((q - X[:, i]) * N[:, i]).sum(1, keepdims=True) * N[:, i]
        pts = [np.zeros_like(X[:, 0])]
        for i, j in ((0, 1), (1, 2), (0, 2)):
            pts.append(alpha * ((proj(X[:, j], i) + proj(X[:, i], j)) / 2 - (X[:, i] + X[:, j]) / 2))
    elif method == "pn":
        b = _pn_points(X, N)
        pts = [b[k] - (k // 100 * X[:, 0] + k // 10 % 10 * X[:, 1] + k % 10 * X[:, 2]) / 3 for k in b]
    else:
        raise ValueError(f"smooth_roots = {method!r}: expected 'pn' or 'phong'")
    d = np.stack(pts, axis=1)
    return d.min(axis=1), d.max(axis=1)


# ---- clumping -------------------------------------------------------------------------------------

def clump_lattice(bary: np.ndarray, n: np.ndarray) -> np.ndarray:
    """(H, 3) int64 the nearest point (i, j, k), i + j + k = n, of the barycentric lattice of step 1/n."""
    s = bary.astype(np.float64) * n[:, None]
    r = np.floor(s + 0.5)
    excess = (r.sum(1) - n).astype(np.int64)     # -1, 0 or +1 (rarely ±2)
    err = r - s
    order = np.argsort(-err, axis=1)                 # most rounded-up first
    rows = np.arange(len(s))
    for step in range(2):
        take = excess > 0
        r[rows[take], order[take, step]] -= 1
        excess[take] -= 1
        give = excess < 0
        r[rows[give], order[give, 2 - step]] += 1
        excess[give] += 1
    return r.astype(np.int64)


def clump_n(rest_area: np.ndarray, size: float) -> np.ndarray:
    """Lattice steps per triangle edge: the edge of an equilateral triangle of the rest area / size."""
    edge = np.sqrt(4.0 * np.maximum(rest_area.astype(np.float64), 0) / np.sqrt(3.0))
    return np.maximum(1, np.round(edge / max(size, 1e-12))).astype(np.int64)


def clump(P: np.ndarray, corner_cvs: np.ndarray, bary: np.ndarray, n: np.ndarray, fid: np.ndarray,
          seed: int, strength: float, rate: float, noise: float) -> np.ndarray:
    """Pull the hairs P (H, 4, 3) toward their clump centres; corner_cvs (H, 3, 4, 3) the triangle's
    control hairs, n (H,) lattice steps, fid (H,) folded triangle ids."""
    lat = clump_lattice(bary, n)
    wc = (lat / n[:, None]).astype(np.float32)
    centre = np.einsum("hi,hicd->hcd", wc, corner_cvs)
    cid = (lat[:, 0] * (n + 1) + lat[:, 1]).astype(np.uint32)
    u = rnd.unit(rnd.pcg4d(fid, np.uint32(seed & 0xFFFFFFFF), cid, np.uint32(rnd.STREAM_CLUMP))[0])
    s = (strength * (1.0 - noise * u)).astype(np.float32)
    along = (np.arange(4, dtype=np.float32) / 3) ** np.float32(rate)
    return P + (s[:, None] * along[None, :])[:, :, None] * (centre - P)


# ---- level of detail ------------------------------------------------------------------------------

def lod_weight(rank: np.ndarray, f: np.ndarray, band: float) -> np.ndarray:
    """Width multiplier per hair (0: dropped): ramp(rank) / f, the ramp 1 below f − b/2, 0 above
    f + b/2, linear between, with b = min(band, 2f, 2(1 − f)) so E[ramp] = f exactly."""
    f = np.clip(np.asarray(f, np.float64), 1e-6, 1.0)
    b = np.minimum(band, np.minimum(2 * f, 2 * (1 - f)))
    hi = f + b / 2
    ramp = np.where(b > 0, np.clip((hi - rank) / np.maximum(b, 1e-12), 0.0, 1.0), (rank < f).astype(np.float64))
    return (ramp / f).astype(np.float32)


def lod_fraction_camera(roots: np.ndarray, density: np.ndarray, camera, hairs_per_pixel: float) -> np.ndarray:
    """Per triangle f = min(1, target / (hairs per pixel²)): density / (pixels per unit)² at the
    triangle's view depth, pixels per unit = (height / 2) / (depth · tan(fov / 2)).

    roots: (T, 3) a point of each triangle (e.g. the centroid of its roots), world space.
    """
    V = camera.view()
    depth = -(roots.astype(np.float64) @ V[:3, :3].T + V[:3, 3])[:, 2]
    depth = np.maximum(depth, camera.near)
    ppu = (camera.resolution[1] / 2.0) / (depth * np.tan(np.radians(camera.fov) / 2))
    per_pixel = density.astype(np.float64) / ppu ** 2
    return np.minimum(1.0, hairs_per_pixel / np.maximum(per_pixel, 1e-30))
