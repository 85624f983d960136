"""The shadow map's frame for one light: which world points land on which texel, at which depth.

A distant light gets an orthographic map fitted to the points it must shadow (the hair's control
points and the skin's vertices); a spot light a perspective map from its position, fitted to the same
points inside its cone. Both are one (4, 4) matrix ``M`` (world -> ``(xc, yc, depth, w)``):

* texel coordinates: ``uv = (xc / w) * 0.5 + 0.5`` in [0, 1]², times the resolution;
* ``depth``: the linear distance along the light's axis (never divided by w), so that biases and
  the deep map's nodes are in world units, the same for both kinds;
* ``w``: 1 for distant lights, the depth for spot lights.

``texel(depth) = texel0 + texel1 * depth`` is the world size of one texel at a depth (constant for a
distant light, growing with depth for a spot), the unit of the lookup's bias and filter.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError

# Texels of border kept round the fitted points: the lookup's filter reads neighbours.
BORDER_TEXELS = 3.0


@dataclass(frozen=True)
class LightFrame:
    """M: (4, 4) float64 world -> (xc, yc, depth, w); resolution: texels per side;
    zmin, zmax: the depth range the map's nodes are quantised over; texel0, texel1: see module doc;
    kind: 'distant' or 'spot'; direction: (3,) float64 unit direction the light travels."""

    M: np.ndarray
    resolution: int
    zmin: float
    zmax: float
    texel0: float
    texel1: float
    kind: str
    direction: np.ndarray

    def project(self, P: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World points (N, 3) -> (texel x, texel y, depth), each (N,) float64; texel centres at i + 0.5.

        Points behind a spot light get NaN texel coordinates."""
        P = np.asarray(P, np.float64).reshape(-1, 3)
        c = P @ self.M[:3, :3].T + self.M[:3, 3]
        w = P @ self.M[3, :3] + self.M[3, 3]
        with np.errstate(divide="ignore", invalid="ignore"):
            ok = w > 1e-9
            x = np.where(ok, (c[:, 0] / w * 0.5 + 0.5) * self.resolution, np.nan)
            y = np.where(ok, (c[:, 1] / w * 0.5 + 0.5) * self.resolution, np.nan)
        return x, y, c[:, 2]

    def texel(self, depth) -> np.ndarray:
        return self.texel0 + self.texel1 * np.asarray(depth, np.float64)


WORLD_UP = ((0.0, 1.0, 0.0), (1.0, 0.0, 0.0))


def _basis(forward: np.ndarray, helpers=WORLD_UP) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors completing ``forward`` to a right-handed frame (s, u, forward): ``s`` at a
    right angle to the first of ``helpers`` that is not within ~25 degrees of ``forward``."""
    helper = np.asarray(helpers[0], np.float64)
    helper = helper / np.linalg.norm(helper)
    if abs(helper @ forward) >= 0.9:
        helper = np.asarray(helpers[1], np.float64)
        helper = helper / np.linalg.norm(helper)
    s = np.cross(helper, forward)
    s /= np.linalg.norm(s)
    u = np.cross(forward, s)
    return s, u


def fit(light, points: np.ndarray, pad: float = 0.0, helpers=WORLD_UP) -> LightFrame:
    """The frame of ``light`` (a :class:`hairpass.scene.Light`, its keys checked there) fitted to
    ``points`` (N, 3).

    ``pad``: world distance every point may reach beyond itself (half the widest hair).
    ``helpers``: two directions that orient the map's texel grid round the light's axis (the first
    unless it is near the axis): the renderer passes the camera's up and view direction, so that the
    grid turns with the shot and a rigid motion of camera, lights and creature changes no texel
    (the fit is then the same box in the light's own frame). Default: world y, then x.
    """
    res = int(light.shadow_resolution)
    f = np.asarray(light.direction, np.float64)
    f = f / np.linalg.norm(f)
    s, u = _basis(f, helpers)
    P = np.asarray(points).reshape(-1, 3)
    if len(P) == 0:
        P = np.zeros((1, 3))
    if light.type == "distant":
        (a0, b0, d0), (a1, b1, d1) = _extremes(P, lambda Q: (Q @ s, Q @ u, Q @ f))
        cs, cu = 0.5 * (a1 + a0), 0.5 * (b1 + b0)
        half = 0.5 * max(a1 - a0, b1 - b0) + pad
        half = max(half, 1e-6)
        # keep BORDER_TEXELS texels free on each side: half * (1 - 2 B / res) = fitted half
        half = half / (1.0 - 2.0 * BORDER_TEXELS / res)
        zmin, zmax = d0 - pad, d1 + pad
        span = max(zmax - zmin, 1e-6)
        zmin, zmax = zmin - 0.01 * span - 1e-6, zmax + 0.01 * span + 1e-6
        M = np.zeros((4, 4))
        M[0, :3], M[0, 3] = s / half, -cs / half
        M[1, :3], M[1, 3] = u / half, -cu / half
        M[2, :3], M[2, 3] = f, -zmin   # depth measured from zmin: the map's depths start at 0
        M[3, 3] = 1.0
        return LightFrame(M, res, 0.0, zmax - zmin, 2.0 * half / res, 0.0, "distant", f)
    return _fit_spot(light, f, s, u, P, pad, res)


CHUNK = 1 << 18   # points the fit projects at once (3M hairs' 12M points at once: 0.9 GB of float64)


def _extremes(P: np.ndarray, project) -> tuple[tuple, tuple]:
    """((min, ...), (max, ...)) of each array ``project(Q)`` gives, over float64 chunks Q of ``P``'s
    rows (each value as the whole array's projection gives it: a row's products are its own)."""
    lo = hi = None
    for i in range(0, len(P), CHUNK):
        vals = project(np.asarray(P[i:i + CHUNK], np.float64))
        if lo is None:
            lo, hi = [v.min() for v in vals], [v.max() for v in vals]
        else:
            lo = [min(a, v.min()) for a, v in zip(lo, vals)]
            hi = [max(a, v.max()) for a, v in zip(hi, vals)]
    return tuple(lo), tuple(hi)


def _fit_spot(light, f, s, u, P, pad: float, res: int) -> LightFrame:
    """:func:`fit` for a spot: a perspective frame from the light's position along ``f``."""
    pos = np.asarray(light.position, np.float64)
    outer = np.radians(0.5 * light.cone_angle + light.penumbra)
    if not 0 < outer < np.radians(89.0):
        raise InputError(f"[[light]] {light.name}: cone_angle/2 + penumbra = {np.degrees(outer):.1f} "
                         "degrees: must be below 89 for a perspective shadow map")
    t_cone = np.tan(outer)

    def reach(Q):   # the points in front: their depth, and the widest they reach as a tangent (pad
        rel = Q - pos   # widens the near ones most); those behind give +inf / -inf, never an extreme
        d = rel @ f
        front = d > 1e-6
        dd = np.where(front, d, 1.0)
        t = np.maximum(np.abs(rel @ s) + pad, np.abs(rel @ u) + pad) / dd
        return np.where(front, d, np.inf), np.where(front, d, -np.inf), np.where(front, t, -np.inf)
    (dmin, _, _), (_, dmax, tmax) = _extremes(P, reach)
    if np.isfinite(dmin):
        t_fit = float(tmax)
        zmin, zmax = float(dmin - pad), float(dmax + pad)
    else:
        t_fit, zmin, zmax = t_cone, 0.01, 1.0
    t = min(t_cone, t_fit) / (1.0 - 2.0 * BORDER_TEXELS / res)
    zmin = max(zmin, 1e-3 * max(zmax, 1e-3))
    span = max(zmax - zmin, 1e-6)
    zmin, zmax = max(zmin - 0.01 * span, 1e-4), zmax + 0.01 * span + 1e-6
    M = np.zeros((4, 4))
    M[0, :3], M[0, 3] = s / t, -(s @ pos) / t
    M[1, :3], M[1, 3] = u / t, -(u @ pos) / t
    M[2, :3], M[2, 3] = f, -(f @ pos)
    M[3, :3], M[3, 3] = f, -(f @ pos)
    return LightFrame(M, res, zmin, zmax, 0.0, 2.0 * t / res, "spot", f)

