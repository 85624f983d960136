"""Cubic Bezier hairs flattened adaptively into 3-D polylines, with rigorous error bounds.

A hair is its four control points P (world), its diameter width(t) and opacity(t), both linear in the
Bezier parameter t (RenderMan Curves' ``width``: root at t = 0, tip at t = 1). The curve is cut by de
Casteljau halving until every piece satisfies, with ``tol`` the hair's own tolerance:

- **chord error** ≤ tol: a piece lies in the convex hull of its control points, so its distance from
  its chord P0P3 is at most max(dist(P1, P0P3), dist(P2, P0P3)) — the bound tested (in 3-D, or in the
  image for the camera: its image lies in the hull of its control points' images). Every ray's
  distance to the polyline therefore differs from its distance to the true centre curve by ≤ tol.
- **parameter**: the curve point at the piece's local parameter τ projects on the chord at
  u(τ) = Σ B_i(τ) u_i, u_i = (P_i − P0)·(P3 − P0)/|P3 − P0|², a cubic with Bernstein coefficients
  (0, u1, u2, 1). Pieces are cut until ε_τ = max(|u1 − 1/3|, |u2 − 2/3|) ≤ 0.1, which makes u(τ)
  increasing; a ray's closest point on the chord, at u, is then mapped back to the curve's t by
  inverting u(τ) (Newton, 4 steps from τ = u: exact to ~1e-12), and the radius and opacity are taken
  there, exactly as linear in t. (Left out: the closest points on the chord and on the curve differ
  along the chord by the order of the chord error times its slope.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MAX_PARAM_ERROR = 0.1


@dataclass(frozen=True)
class Segments:
    """The flattened hairs, one row per chord, ordered by hair then t.

    A, B: (S, 3) float64 chord ends, on the curve; tA, tB: (S,) float64 their Bezier parameters;
    u1, u2: (S,) float64 the inner control points' places along the chord (see above);
    rA, rB: (S,) float64 radius (half the width) at A and B; aA, aB: (S,) float64 opacity at A and B;
    hair: (S,) int64 the hair's index; near0, near1: (S,) bool the chord lies within twice the hair's
    largest radius of its root / tip, where the ends are cut (``geometry``); ends: (H, 2, 2, 3) float64
    per hair, the root's and the tip's (point, unit tangent into the hair) — not indexed by chord;
    chord_error: (S,) float64 the bound above (in the units of ``tol``); param_error: (S,) float64 ε_τ.
    """

    A: np.ndarray
    B: np.ndarray
    tA: np.ndarray
    tB: np.ndarray
    u1: np.ndarray
    u2: np.ndarray
    rA: np.ndarray
    rB: np.ndarray
    aA: np.ndarray
    aB: np.ndarray
    hair: np.ndarray
    near0: np.ndarray
    near1: np.ndarray
    ends: np.ndarray
    chord_error: np.ndarray
    param_error: np.ndarray

    def __len__(self):
        return len(self.hair)

    def select(self, m) -> "Segments":
        return Segments(*(getattr(self, f) if f == "ends" else getattr(self, f)[m]
                          for f in self.__dataclass_fields__))

    def t_at(self, sg, u):
        """The hair's Bezier parameter t at place u in [0, 1] along chords sg."""
        return self.tA[sg] + chord_to_curve(np.where, u, self.u1[sg], self.u2[sg]) * (self.tB[sg] - self.tA[sg])

    def radius(self, sg, t):
        return lerp(self.rA[sg], self.rB[sg], self.tA[sg], self.tB[sg], t)

    def opacity(self, sg, t):
        return lerp(self.aA[sg], self.aB[sg], self.tA[sg], self.tB[sg], t)


def lerp(vA, vB, tA, tB, t):
    """The value at t of what is linear in t with vA at tA and vB at tB (numpy or Dr.Jit)."""
    return vA + (t - tA) / (tB - tA) * (vB - vA)


def chord_to_curve(where, u, u1, u2, steps: int = 4):
    """τ in [0, 1] with u(τ) = u, u(τ) = 3(1−τ)²τ u1 + 3(1−τ)τ² u2 + τ³ (increasing where
    ε_τ ≤ 0.1), by Newton from τ = u; numpy or Dr.Jit arrays (``where``: np.where or dr.select)."""
    tau = u
    for _ in range(steps):
        m = 1.0 - tau
        f = 3.0 * m * m * tau * u1 + 3.0 * m * tau * tau * u2 + tau * tau * tau - u
        df = 3.0 * (m * m * u1 + 2.0 * m * tau * (u2 - u1) + tau * tau * (1.0 - u2))
        tau = tau - f / where(df > 1e-3, df, 1e-3)
        tau = where(tau < 0.0, 0.0, where(tau > 1.0, 1.0, tau))
    return tau


def bezier(P: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Points of cubic Beziers P (..., 4, 3) at t (...,): (..., 3)."""
    t = np.asarray(t, np.float64)[..., None]
    s = 1.0 - t
    return (s ** 3 * P[..., 0, :] + 3 * s * s * t * P[..., 1, :] + 3 * s * t * t * P[..., 2, :]
            + t ** 3 * P[..., 3, :])


def _dist_to_chord(X, A, B):
    """Distance of points X from segments A-B, all tuples of component arrays (2 or 3 of them)."""
    e = [b - a for a, b in zip(A, B)]
    ee = sum(c * c for c in e)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(ee > 0, sum((x - a) * c for x, a, c in zip(X, A, e)) / ee, 0.0)
    u = np.clip(u, 0.0, 1.0)
    return np.sqrt(sum((x - a - u * c) ** 2 for x, a, c in zip(X, A, e)))


def _chord_places(C):
    """u1, u2 and ε_τ of pieces C (4, 3, N) (component-major control points); ε_τ is inf for a
    point-like chord whose inner control points stand off it (split it), 0 for a point."""
    e = C[3] - C[0]
    ee = (e * e).sum(0)
    with np.errstate(divide="ignore", invalid="ignore"):
        u1 = ((C[1] - C[0]) * e).sum(0) / ee
        u2 = ((C[2] - C[0]) * e).sum(0) / ee
        eps_t = np.maximum(np.abs(u1 - 1 / 3), np.abs(u2 - 2 / 3))
    off = (np.abs(C[1] - C[0]).sum(0) + np.abs(C[2] - C[0]).sum(0)) > 0
    point = ee == 0
    return (np.where(point, 1 / 3, u1), np.where(point, 2 / 3, u2),
            np.where(point, np.where(off, np.inf, 0.0), eps_t))


def _unit(v):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0, n, 1.0)


def _ends(P, width, hair, A, B):
    """Per hair the root's and the tip's (point, unit tangent pointing into the hair); per chord
    whether it comes within twice the hair's largest radius of each end (in 3-D)."""
    def tangent(a, b, c):            # the first of b − a, c − a that is not zero
        v = b - a
        return _unit(np.where((np.abs(v).sum(1) > 0)[:, None], v, c - a))

    ends = np.stack([np.stack([P[:, 0], tangent(P[:, 0], P[:, 1], P[:, 2])], 1),
                     np.stack([P[:, 3], tangent(P[:, 3], P[:, 2], P[:, 1])], 1)], 1)
    reach = width.max(1)[hair]                       # twice the largest radius
    e = B - A
    ee = (e * e).sum(1)
    near = []
    for k in (0, 1):
        X = ends[hair, k, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.clip(np.where(ee > 0, ((X - A) * e).sum(1) / ee, 0.0), 0, 1)
        near.append(np.linalg.norm(X - (A + u[:, None] * e), axis=1) <= reach)
    return ends, near[0], near[1]


def flatten(P, width, opacity, tol, project=None, max_depth: int = 30) -> Segments:
    """Flatten hairs P (H, 4, 3) with diameters ``width`` (H, 2) and ``opacity`` (H, 2) (root, tip; linear
    in t) until each piece's chord error is within ``tol`` (H,) and its ε_τ ≤ 0.1 (module docstring).

    ``project`` (optional, (x, y, z) component arrays -> (u, v)): measure the chord error in that
    projection instead of in 3-D, ``tol`` in its units. Sound for the camera's perspective and any
    linear map: the image of a piece lies in the convex hull of its control points' images when they
    are in front of the eye. ``max_depth`` only stops runaway subdivision (a piece still over
    tolerance there keeps its honest ``chord_error``)."""
    P = np.asarray(P, np.float64)
    width = np.asarray(width, np.float64)
    opacity = np.asarray(opacity, np.float64)
    tol = np.broadcast_to(np.asarray(tol, np.float64), (len(P),))
    H = len(P)
    C = np.ascontiguousarray(P.transpose(1, 2, 0))       # (4, 3, N): control point, component, piece
    t0 = np.zeros(H)
    t1 = np.ones(H)
    hair = np.arange(H, dtype=np.int64)
    done = []
    for depth in range(max_depth + 1):
        if C.shape[2] == 0:
            break
        if project is None:
            Q = [tuple(C[i]) for i in range(4)]
        else:
            Q = [project(*C[i]) for i in range(4)]
        chord = np.maximum(_dist_to_chord(Q[1], Q[0], Q[3]), _dist_to_chord(Q[2], Q[0], Q[3]))
        u1, u2, eps_t = _chord_places(C)
        ok = (chord <= tol[hair]) & (eps_t <= MAX_PARAM_ERROR)
        if depth == max_depth:
            ok[:] = True
        done.append((C[:, :, ok], t0[ok], t1[ok], hair[ok], chord[ok], eps_t[ok], u1[ok], u2[ok]))
        C, t0, t1, hair = C[:, :, ~ok], t0[~ok], t1[~ok], hair[~ok]
        # de Casteljau at 1/2: the left half (P0, L1, L2, M), the right (M, R1, R2, P3)
        P0, P1, P2, P3 = C
        L1, R2, Q12 = 0.5 * (P0 + P1), 0.5 * (P2 + P3), 0.5 * (P1 + P2)
        L2, R1 = 0.5 * (L1 + Q12), 0.5 * (Q12 + R2)
        M = 0.5 * (L2 + R1)
        C = np.concatenate([np.stack([P0, L1, L2, M]), np.stack([M, R1, R2, P3])], axis=2)
        tm = 0.5 * (t0 + t1)
        t0, t1 = np.concatenate([t0, tm]), np.concatenate([tm, t1])
        hair = np.concatenate([hair, hair])
    C = np.concatenate([x[0] for x in done], axis=2)
    t0, t1, hair, chord, eps_t, u1, u2 = (np.concatenate(x) for x in list(zip(*done))[1:])
    order = np.lexsort((t0, hair))
    C = C[:, :, order]
    t0, t1, hair, chord, eps_t, u1, u2 = (x[order] for x in (t0, t1, hair, chord, eps_t, u1, u2))
    r = lambda t: 0.5 * (width[hair, 0] + t * (width[hair, 1] - width[hair, 0]))
    a = lambda t: opacity[hair, 0] + t * (opacity[hair, 1] - opacity[hair, 0])
    A, B = np.ascontiguousarray(C[0].T), np.ascontiguousarray(C[3].T)
    ends, near0, near1 = _ends(P, width, hair, A, B)
    return Segments(A=A, B=B, tA=t0, tB=t1, u1=u1, u2=u2, rA=r(t0), rB=r(t1), aA=a(t0), aB=a(t1), hair=hair,
                    near0=near0, near1=near1, ends=ends, chord_error=chord, param_error=eps_t)
