"""The data that flows between the stages: frozen dataclasses of numpy arrays.

Shapes and dtypes are part of the contract; ``validate()`` checks them. Stages never mutate their
inputs; they return new objects (``dataclasses.replace``).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from .errors import InputError
from .param import COORD_MAX
from .random import uniform


def _check(obj, spec: dict[str, tuple]):
    """``spec``: field -> (dtype, shape) with ints or names for free dimensions; None field allowed."""
    dims: dict[str, int] = {}
    for name, (dtype, shape) in spec.items():
        a = getattr(obj, name)
        if a is None:
            continue
        if not isinstance(a, np.ndarray):
            raise TypeError(f"{type(obj).__name__}.{name}: expected a numpy array, got {type(a).__name__}")
        if a.dtype != np.dtype(dtype):
            raise TypeError(f"{type(obj).__name__}.{name}: dtype {a.dtype}, expected {np.dtype(dtype)}")
        if a.ndim != len(shape):
            raise ValueError(f"{type(obj).__name__}.{name}: shape {a.shape}, expected {shape}")
        for n, s in zip(a.shape, shape):
            if isinstance(s, str):
                if dims.setdefault(s, n) != n:
                    raise ValueError(f"{type(obj).__name__}.{name}: dimension {s}={n}, elsewhere {dims[s]}")
            elif n != s:
                raise ValueError(f"{type(obj).__name__}.{name}: shape {a.shape}, expected {shape}")


@dataclass(frozen=True)
class Mesh:
    """A triangulated skin, vertices exactly in the file's order (never welded or sorted).

    P: (V, 3) float32 positions
    N: (V, 3) float32 unit vertex normals (area-weighted from the faces; ``vn`` where the file has them)
    triangles: (T, 3) int32 vertex indices, polygons fan-triangulated in file order
    uv: (T, 3, 2) float32 per-corner UVs (seams: one vertex may have several); zeros where the file has none
    vertex_colour: (V, 3) float32 or None, the optional colour after ``v x y z``
    face: (T,) int32 index of the source polygon of each triangle
    path: the file it came from ("" if made in memory)
    """

    P: np.ndarray
    N: np.ndarray
    triangles: np.ndarray
    uv: np.ndarray
    vertex_colour: np.ndarray | None = None
    face: np.ndarray | None = None
    path: str = ""

    @property
    def vertex_ids(self) -> np.ndarray:
        """(V,) int64 point ids as in the file: the 0-based order of the ``v`` lines."""
        return np.arange(len(self.P), dtype=np.int64)

    def validate(self) -> "Mesh":
        _check(self, {"P": ("float32", ("V", 3)), "N": ("float32", ("V", 3)),
                      "triangles": ("int32", ("T", 3)), "uv": ("float32", ("T", 3, 2)),
                      "vertex_colour": ("float32", ("V", 3)), "face": ("int32", ("T",))})
        return self

    def same_topology(self, other: "Mesh") -> bool:
        return len(self.P) == len(other.P) and np.array_equal(self.triangles, other.triangles)


@dataclass(frozen=True)
class ControlHairs:
    """Control hairs of one frame: the control-hair file (thesis table 5.1) in memory.

    Points are stored once and triangles index them (the compact form). A vertex on a UV seam gives one
    point per distinct UV (same CVs, same ``vertex``).

    triangle_id: (T,) int64 the triangle's id (stable across frames; seeds its random stream)
    triangles: (T, 3) int32 indices into the point arrays, in the triangle's vertex order
    density: (T,) float32 hairs per unit rest area
    rest_area: (T,) float32 area in the rest pose
    cvs: (N, 4, 3) float32 the 4 Bezier control points of each control hair, in this frame's pose
    normal: (N, 3) float32 rest-pose (uncombed) surface normal, for shading
    uv: (N, 2) float32 surface UV at the root
    root_width, tip_width: (N,) float32 object-space widths
    root_colour, tip_colour: (N, 3) float32 linear RGB
    opacity: (N, 2) float32 root/tip opacity, or None (= 1)
    vertex: (N,) int64 the skin vertex id each point grows from, or None
    params: per-point groom parameters for parameter-space interpolation, name -> (N,) or (N, k) float32
    guard: guard hairs that bypass interpolation, or None
    meta: free-form attributes written to / read from the file's root element
    path: the file it was read from ("" if made in memory), for errors found later (interpolation)
    """

    triangle_id: np.ndarray
    triangles: np.ndarray
    density: np.ndarray
    rest_area: np.ndarray
    cvs: np.ndarray
    normal: np.ndarray
    uv: np.ndarray
    root_width: np.ndarray
    tip_width: np.ndarray
    root_colour: np.ndarray
    tip_colour: np.ndarray
    opacity: np.ndarray | None = None
    vertex: np.ndarray | None = None
    params: dict = field(default_factory=dict)
    guard: "Hairs | None" = None
    meta: dict = field(default_factory=dict)
    path: str = field(default="", compare=False)

    @property
    def n_triangles(self) -> int:
        return len(self.triangle_id)

    @property
    def n_points(self) -> int:
        return len(self.cvs)

    def validate(self) -> "ControlHairs":
        _check(self, {"triangle_id": ("int64", ("T",)), "triangles": ("int32", ("T", 3)),
                      "density": ("float32", ("T",)), "rest_area": ("float32", ("T",)),
                      "cvs": ("float32", ("N", 4, 3)), "normal": ("float32", ("N", 3)),
                      "uv": ("float32", ("N", 2)), "root_width": ("float32", ("N",)),
                      "tip_width": ("float32", ("N",)), "root_colour": ("float32", ("N", 3)),
                      "tip_colour": ("float32", ("N", 3)), "opacity": ("float32", ("N", 2)),
                      "vertex": ("int64", ("N",))})
        if len(self.triangles) and (self.triangles.min() < 0 or self.triangles.max() >= self.n_points):
            raise ValueError("ControlHairs.triangles: index out of range of the points")
        return self

    def bound(self) -> np.ndarray:
        """(2, 3) float32 box holding every hair the plain interpolation makes (the convex hull of the CVs),
        widths included: the control file's ``bound``. Smooth roots, level of detail and parameter space
        reach beyond it: :func:`hairpass.interpolate.bound` is the box of any mode (RunProgram's)."""
        if self.n_points == 0:
            return np.zeros((2, 3), np.float32)
        pad = float(max(self.root_width.max(initial=0), self.tip_width.max(initial=0))) * 0.5
        lo, hi = self.cvs.reshape(-1, 3).min(0) - pad, self.cvs.reshape(-1, 3).max(0) + pad
        if self.guard is not None and len(self.guard):
            g = self.guard.bound()
            lo, hi = np.minimum(lo, g[0]), np.maximum(hi, g[1])
        return np.stack([lo, hi]).astype(np.float32)


def check_hair_values(h: "Hairs", path=None, what: str = "hair") -> "Hairs":
    """Refuse hair read from a file (RIB, HAIR, USD) whose geometry is not finite (or beyond ±COORD_MAX),
    whose widths are negative or whose opacities leave [0, 1]: an InputError naming the file and the
    first bad hair."""
    checks = (("P", "point", f"finite and within ±{COORD_MAX:g}", lambda a: ~(np.abs(a) <= COORD_MAX)),
              ("width", "width", "finite and >= 0", lambda a: ~(np.isfinite(a) & (a >= 0))),
              ("opacity", "opacity", "in [0, 1]", lambda a: ~((a >= 0) & (a <= 1))),
              ("colour", "colour", "finite and >= 0", lambda a: ~(np.isfinite(a) & (a >= 0))),
              ("surface_normal", "surface normal", "finite", lambda a: ~np.isfinite(a)),
              ("surface_uv", "surface uv", "finite", lambda a: ~np.isfinite(a)),
              ("rand", "random number", "in [0, 1]", lambda a: ~((a >= 0) & (a <= 1))))
    for name, label, want, bad_of in checks:
        a = getattr(h, name)
        if not len(a):
            continue
        bad = bad_of(a).reshape(len(a), -1).any(axis=1)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise InputError(f"{what} {i}: {label} {np.asarray(a[i]).tolist()} is not {want}", path)
    return h


@dataclass(frozen=True)
class Hairs:
    """Hair as a struct of arrays: H cubic Bezier curves of 4 control points.

    P: (H, 4, 3) float32 control points, root first
    width: (H, 2) float32 root and tip width (object space)
    colour: (H, 2, 3) float32 root and tip colour, linear RGB
    opacity: (H, 2) float32 root and tip opacity in [0, 1]
    surface_normal: (H, 3) float32 unit skin normal at the root (rest pose, uncombed)
    surface_uv: (H, 2) float32 skin UV at the root
    triangle_id: (H,) int64 the triangle a hair grew on; -1 for guard hairs and hair from other tools
    rand: (H,) float32 a per-hair uniform random number in [0, 1): stable across frames
          (shading variation, level-of-detail rank)
    """

    P: np.ndarray
    width: np.ndarray
    colour: np.ndarray
    opacity: np.ndarray
    surface_normal: np.ndarray
    surface_uv: np.ndarray
    triangle_id: np.ndarray
    rand: np.ndarray

    def __len__(self) -> int:
        return len(self.P)

    def validate(self) -> "Hairs":
        _check(self, {"P": ("float32", ("H", 4, 3)), "width": ("float32", ("H", 2)),
                      "colour": ("float32", ("H", 2, 3)), "opacity": ("float32", ("H", 2)),
                      "surface_normal": ("float32", ("H", 3)), "surface_uv": ("float32", ("H", 2)),
                      "triangle_id": ("int64", ("H",)), "rand": ("float32", ("H",))})
        return self

    def bound(self) -> np.ndarray:
        """(2, 3) float32 bounding box of the control points, half the widest width added."""
        if len(self) == 0:
            return np.zeros((2, 3), np.float32)
        pad = float(self.width.max()) * 0.5
        pts = self.P.reshape(-1, 3)
        return np.stack([pts.min(0) - pad, pts.max(0) + pad]).astype(np.float32)

    def take(self, index) -> "Hairs":
        """A subset (or reordering) of the hairs."""
        return Hairs(**{f.name: getattr(self, f.name)[index] for f in fields(self)})

    @staticmethod
    def concat(parts: list["Hairs"]) -> "Hairs":
        """The hairs of ``parts`` one after the other (None parts skipped); one part is returned as it is,
        not copied (nothing here writes into a Hairs' arrays)."""
        parts = [p for p in parts if p is not None]
        if not parts:
            return Hairs.empty()
        if len(parts) == 1:
            return parts[0]
        return Hairs(**{f.name: np.concatenate([getattr(p, f.name) for p in parts]) for f in fields(Hairs)})

    @staticmethod
    def empty() -> "Hairs":
        return Hairs(P=np.zeros((0, 4, 3), np.float32), width=np.zeros((0, 2), np.float32),
                     colour=np.zeros((0, 2, 3), np.float32), opacity=np.zeros((0, 2), np.float32),
                     surface_normal=np.zeros((0, 3), np.float32), surface_uv=np.zeros((0, 2), np.float32),
                     triangle_id=np.zeros((0,), np.int64), rand=np.zeros((0,), np.float32))

    @staticmethod
    def from_arrays(P, width=None, colour=None, opacity=None, surface_normal=None, surface_uv=None,
                    triangle_id=None, rand=None) -> "Hairs":
        """Build hairs from whatever a source has, filling the rest with neutral values.

        Without ``rand`` each hair gets a stable uniform number from its index (``hairpass.random``).
        """
        P = np.ascontiguousarray(P, np.float32).reshape(-1, 4, 3)
        H = len(P)

        def arr(a, shape, fill, dtype=np.float32):
            if a is None:
                return np.full((H,) + shape, fill, dtype)
            return np.ascontiguousarray(np.broadcast_to(np.asarray(a, dtype), (H,) + shape))

        n = surface_normal
        if n is None:
            t = P[:, 1] - P[:, 0]
            n = t / np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-12)
        return Hairs(P=P, width=arr(width, (2,), 0.001), colour=arr(colour, (2, 3), 0.5),
                     opacity=arr(opacity, (2,), 1.0), surface_normal=arr(n, (3,), 0.0),
                     surface_uv=arr(surface_uv, (2,), 0.0), triangle_id=arr(triangle_id, (), -1, np.int64),
                     rand=arr(rand, (), 0.5) if rand is not None else uniform(np.arange(H), "curves"))
