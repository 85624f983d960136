"""The two exact tests the reference is made of, in float64: ray against tube chord, ray against triangle.

**Ray against a tube chord.** A hair's surface is the set of points within r(t) of its centre curve
(here: of its polyline, see ``curves``). A ray meets it where its distance to the centre line is at
most the radius there, which is what ``closest`` computes: the closest points of the ray's span
o + s d (s in [s_lo, s_hi], d unit) and the chord A + t (B − A) (t in [0, 1]), as Ericson,
*Real-Time Collision Detection* §5.1.9 (ClosestPtSegmentSegment), and the radius r(t) there
(``curves`` gives it exactly at the curve's parameter). Consecutive chords of a hair join round (their
capsules overlap). The hair's root and tip are cut as a ribbon facing the ray's origin is (RenderMan's
Curves): such a ribbon holds, at each point P(t), the segment across it perpendicular to both the
tangent and the ray, so the ray meets it where its closest approach to the centre line is — and past
the root exactly when its closest approach to the root's tangent line P(0) + τ T(0) has τ < 0. That
test (``end_ok``) uses the end's own point and tangent, not the chords', so it does not depend on the
flattening (a cut by the chords' own closest points did: with chords shorter than the radius it let
the solid tube's end disc in, seen face-on where the hair points at the eye — up to π r² an end,
+8 % on a foreshortened hair). It is applied on the chords within twice the hair's largest radius of
that end; on a hair seen within ~15° of end-on, chords a little farther along still image beside its
root, so its coverage still moves by ~0.2 % from 1e-3 to 3e-4 px of tolerance (0.07 % for hairs
within 45°, 0.002 % for the rest: measured on point 1's fur).

What a ray that meets the tube within r sees is the tube's silhouette from the ray's origin — the
exact silhouette, with no small-angle or constant-depth approximation of the projected width (the
projected-radius formula r·F/depth is exact only at the centre of the image; off axis, a tube whose
projected axis runs tangentially is 1/cos(angle off axis) wider).

**Ray against a triangle**: Möller & Trumbore (1997), two-sided.
"""

from __future__ import annotations

import numpy as np


def _dot(a, b):
    return np.einsum("ij,ij->i", a, b)


def closest(where, o, d, s_lo, s_hi, A, B):
    """The closest points of ray spans o + s d (d unit, s in [s_lo, s_hi]) and chords A + t (B − A)
    (t in [0, 1]), Ericson's ClosestPtSegmentSegment, on components: o, d, A, B are (x, y, z) triples of
    numpy arrays or of Dr.Jit arrays alike (``where`` is ``np.where`` or ``dr.select``), so both
    backends run this one definition. Returns (dist2, s, t): the squared distance and both parameters."""
    ex, ey, ez = B[0] - A[0], B[1] - A[1], B[2] - A[2]
    rx, ry, rz = o[0] - A[0], o[1] - A[1], o[2] - A[2]
    b = d[0] * ex + d[1] * ey + d[2] * ez
    c = d[0] * rx + d[1] * ry + d[2] * rz
    ee = ex * ex + ey * ey + ez * ez
    ee = where(ee > 1e-300, ee, 1e-300)
    f = ex * rx + ey * ry + ez * rz
    den = ee - b * b                                     # |d|²|e|² − (d·e)² ≥ 0
    s = where(den > 1e-14 * ee, (b * f - c * ee) / where(den > 0, den, 1.0), s_lo)
    clamp_s = lambda x: where(x < s_lo, s_lo, where(x > s_hi, s_hi, x))
    s = clamp_s(s)
    t_free = (b * s + f) / ee
    t = where(t_free < 0.0, 0.0, where(t_free > 1.0, 1.0, t_free))
    s = where(t_free < 0.0, clamp_s(-c), where(t_free > 1.0, clamp_s(b - c), s))
    qx, qy, qz = rx + s * d[0] - t * ex, ry + s * d[1] - t * ey, rz + s * d[2] - t * ez
    return qx * qx + qy * qy + qz * qz, s, t


def end_ok(o, d, P, T):
    """Whether the ray o + s d (d unit) passes the end (point P, unit tangent T into the hair): its
    closest approach to the line P + τ T has τ ≥ 0, i.e. T·w − (d·T)(d·w) ≥ 0 with w = o − P (the
    denominator 1 − (d·T)² ≥ 0 dropped)."""
    wx, wy, wz = o[0] - P[0], o[1] - P[1], o[2] - P[2]
    b = d[0] * T[0] + d[1] * T[1] + d[2] * T[2]
    return (T[0] * wx + T[1] * wy + T[2] * wz) - b * (d[0] * wx + d[1] * wy + d[2] * wz) >= 0.0


def tube_verdict(dist2, r, near0, near1, ok0, ok1):
    """Whether the ray meets the tube: within r (the radius at the closest approach), and past each end
    it is near (``end_ok`` results ok0, ok1)."""
    return (dist2 <= r * r) & (~near0 | ok0) & (~near1 | ok1)


def _cols(a):
    a = np.asarray(a, np.float64)
    return tuple(a[..., i] for i in range(a.shape[-1]))


def ray_chord(o, d, s_lo, s_hi, A, B):
    """``closest`` on numpy (N, 3) arrays (o may be (1, 3)); s_lo, s_hi scalars or (N,)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return closest(np.where, _cols(o), _cols(d), s_lo, s_hi, _cols(A), _cols(B))


def ray_tube_hit(o, d, s_lo, s_hi, seg, sg):
    """Whether rays o + s d (numpy (N, 3); o may be (1, 3)) meet the tubes of chords ``sg`` (N,) of
    ``seg`` (``curves.Segments``). Returns (hit, s, t): (N,) bool, and the ray parameter and the hair's
    Bezier parameter at the closest approach."""
    dist2, s, u = ray_chord(o, d, s_lo, s_hi, seg.A[sg], seg.B[sg])
    t = seg.t_at(sg, u)
    r = seg.radius(sg, t)
    e = seg.ends[seg.hair[sg]]
    oc, dc = _cols(o), _cols(d)
    ok0 = end_ok(oc, dc, _cols(e[:, 0, 0]), _cols(e[:, 0, 1]))
    ok1 = end_ok(oc, dc, _cols(e[:, 1, 0]), _cols(e[:, 1, 1]))
    return tube_verdict(dist2, r, seg.near0[sg], seg.near1[sg], ok0, ok1), s, t


def ray_triangle(o, d, V0, V1, V2):
    """Möller–Trumbore, two-sided: the ray parameter s > 0 of each ray's hit on its triangle, +inf for a
    miss. All (N, 3)."""
    e1 = V1 - V0
    e2 = V2 - V0
    p = np.cross(d, e2)
    det = _dot(e1, p)
    ok = np.abs(det) > 1e-300
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    tv = o - V0
    u = _dot(tv, p) * inv
    q = np.cross(tv, e1)
    v = _dot(d, q) * inv
    s = _dot(e2, q) * inv
    hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (s > 0)
    return np.where(hit, s, np.inf)
