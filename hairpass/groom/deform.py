"""The growing function: groom parameters -> the 4 Bezier CVs of a hair in its root's local frame.

The thesis shapes a straight Bezier line with Houdini's twist SOP (bend type), then orients it and copies
it onto the skin (§4.2), and admits Houdini's exact bend is unknown. Here each deformation is defined:

- The hair is a centreline ``x(s)``, ``s`` in [0, 1] from root to tip, of length ``L``.
- **Bend** (strength ``b``, roll-off ``rho_b``): the hair's direction turns from the growth direction ``z``
  toward the bend direction ``x`` by ``phi(s) = b * pi/2 * w(s; rho_b)`` with
  ``w(s; rho) = 1 - (1 - s)^(1 + rho)``: ``rho = 0`` is a circular arc (constant curvature), a larger
  roll-off bends the hair near the root and leaves it straight after (fur lying down). ``b = 1``: the tip
  points along ``x``. ``x(s) = L * integral_0^s (sin phi, 0, cos phi) du``.
- **Twist** (strength ``t`` turns, roll-off ``rho_t``): each point of the bent centreline turns about the
  hair's growth axis by ``psi(s) = 2 pi t w(s; rho_t)``, a curl.
- **Orientation** ``o`` (degrees): the whole hair turns about the root normal (local z) by ``o``.
- The centreline is sampled at 33 points and the two inner CVs are the least-squares fit with the end
  CVs pinned at the root and the tip (Bezier parameter = ``s``). A straight hair's CVs are exactly
  ``L * (0, 1/3, 2/3, 1) * z``.

``grow`` is vectorised over hairs and is what gerrycurl's parameter-space mode calls at render time.
"""

from __future__ import annotations

import numpy as np

_S = np.linspace(0.0, 1.0, 33)


def _bernstein(t: np.ndarray) -> np.ndarray:
    u = 1.0 - t
    return np.stack([u ** 3, 3 * u * u * t, 3 * u * t * t, t ** 3], axis=-1)


_B = _bernstein(_S)                                 # (33, 4)
_FIT = np.linalg.pinv(_B[:, 1:3])                   # (2, 33): least squares for CV1, CV2


def rolloff(s: np.ndarray, rho: np.ndarray) -> np.ndarray:
    """w(s; rho) = 1 - (1 - s)^(1 + rho): 0 at the root, 1 at the tip."""
    return 1.0 - (1.0 - s) ** (1.0 + rho)


def _unit(v):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.maximum(n, 1e-20)


BLOCK = 65536   # hairs grown at once: the 33-sample centrelines take ~6 KB a hair while they live


def grow(length, bend=0.0, bend_rolloff=0.0, twist=0.0, twist_rolloff=0.0, orientation=0.0,
         direction=None, bend_direction=None) -> np.ndarray:
    """(N, 4, 3) float32 Bezier CVs of N hairs in their roots' local frames, root at the origin.

    The local frame is (x = tangent, y = bitangent, z = surface normal).
    length, bend, bend_rolloff, twist, twist_rolloff, orientation: (N,) or scalars (see the module doc;
      orientation in degrees, twist in turns).
    direction: (N, 3) growth direction in the local frame (the combed normal); default +z.
    bend_direction: (N, 3) where the hair bends to; made perpendicular to ``direction``; default +x
      (if parallel to ``direction``, any perpendicular).
    """
    length = np.atleast_1d(np.asarray(length, np.float64))
    n = len(length)
    if n > BLOCK:   # in blocks, so that memory stays flat in the number of hairs
        per = lambda a: a if a is None or np.ndim(a) == 0 else np.asarray(a)  # noqa: E731
        args = [per(a) for a in (bend, bend_rolloff, twist, twist_rolloff, orientation, direction, bend_direction)]
        cut = lambda a, s: a if a is None or np.ndim(a) == 0 or len(a) != n else a[s]  # noqa: E731
        return np.concatenate([grow(length[lo:lo + BLOCK], *[cut(a, slice(lo, lo + BLOCK)) for a in args])
                               for lo in range(0, n, BLOCK)])
    b = np.broadcast_to(np.asarray(bend, np.float64), (n,))
    rb = np.broadcast_to(np.asarray(bend_rolloff, np.float64), (n,))
    tw = np.broadcast_to(np.asarray(twist, np.float64), (n,))
    rt = np.broadcast_to(np.asarray(twist_rolloff, np.float64), (n,))
    o = np.broadcast_to(np.asarray(orientation, np.float64), (n,))
    z = np.tile([0.0, 0.0, 1.0], (n, 1)) if direction is None else _unit(np.asarray(direction, np.float64))
    x = np.tile([1.0, 0.0, 0.0], (n, 1)) if bend_direction is None else np.asarray(bend_direction, np.float64)
    x = x - np.sum(x * z, axis=1, keepdims=True) * z
    bad = np.linalg.norm(x, axis=1) < 1e-9
    if bad.any():  # bend direction along the growth: take any perpendicular
        alt = np.where(np.abs(z[bad, 0:1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
        x[bad] = alt - np.sum(alt * z[bad], axis=1, keepdims=True) * z[bad]
    x = _unit(x)
    y = np.cross(z, x)

    s = _S[None, :]                                              # (1, M)
    phi = (b * (np.pi / 2))[:, None] * rolloff(s, rb[:, None])    # (N, M)
    # integrate the direction (sin phi, cos phi) along s (trapezoid): canonical (a along x, c along z)
    ds = np.diff(_S)[None, :]
    sa, ca = np.sin(phi), np.cos(phi)
    a = np.concatenate([np.zeros((n, 1)), np.cumsum(0.5 * (sa[:, 1:] + sa[:, :-1]) * ds, axis=1)], axis=1)
    c = np.concatenate([np.zeros((n, 1)), np.cumsum(0.5 * (ca[:, 1:] + ca[:, :-1]) * ds, axis=1)], axis=1)
    psi = (2 * np.pi * tw)[:, None] * rolloff(s, rt[:, None])    # twist about the growth axis
    ca_, sa_ = a * np.cos(psi), a * np.sin(psi)                   # canonical x, y after the twist
    pts = (ca_[..., None] * x[:, None, :] + sa_[..., None] * y[:, None, :] + c[..., None] * z[:, None, :])
    pts *= length[:, None, None]
    # orientation: rotate about the local z (root normal)
    th = np.radians(o)[:, None]
    co, so = np.cos(th), np.sin(th)
    px, py = pts[..., 0].copy(), pts[..., 1].copy()
    pts[..., 0], pts[..., 1] = co * px - so * py, so * px + co * py
    p0, p3 = pts[:, 0], pts[:, -1]
    resid = pts - _B[None, :, 0:1] * p0[:, None] - _B[None, :, 3:4] * p3[:, None]
    inner = np.einsum("km,nmd->nkd", _FIT, resid)               # (N, 2, 3)
    return np.concatenate([p0[:, None], inner, p3[:, None]], axis=1).astype(np.float32)
