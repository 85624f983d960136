"""The ``[camera]`` section: where the eye is and what it sees."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .. import limits
from ..errors import InputError
from ..param import COORD_MAX, Parameters, param

MAX_SIDE = 16384   # the largest texture side every OpenGL 4.x driver must allow


def frozen_array(v) -> np.ndarray:
    """``v`` as a read-only float64 array (a frozen value's vector: nothing can write into it)."""
    a = np.array(v, np.float64)
    a.flags.writeable = False
    return a


@dataclass(frozen=True)
class Camera(Parameters):
    """The ``[camera]`` section.

    position, look_at, up: (3,) float64 world space, read-only; fov: vertical field of view, degrees;
    resolution: (width, height) pixels; near, far: clipping distances.
    """

    where: ClassVar[str] = "[camera]"

    position: np.ndarray = param("vec3", (0.0, 0.5, 4.0), "eye position, world space", lo=-COORD_MAX, hi=COORD_MAX)
    look_at: np.ndarray = param("vec3", (0.0, 0.3, 0.0), "point the camera looks at", lo=-COORD_MAX, hi=COORD_MAX)
    up: np.ndarray = param("vec3", (0.0, 1.0, 0.0), "up direction")
    fov: float = param("float", 35.0, "vertical field of view, degrees", lo=0.0, hi=180.0, lo_open=True,
                       hi_open=True)
    resolution: tuple[int, int] = param("size", (1920, 1080), "width, height in pixels (at most the pixels "
                                        "limit, `--max-pixels`)", lo=1, hi=MAX_SIDE)
    near: float = param("float", 0.01, "near clipping distance", lo=0.0, lo_open=True)
    far: float = param("float", 100.0, "far clipping distance (> near)", lo=0.0, lo_open=True)

    def validate(self):
        if np.allclose(self.position, self.look_at):
            raise InputError("[camera] position and look_at are the same point; move look_at to what the "
                             "camera sees", key=("look_at",))
        if not self.far > self.near:
            raise InputError(f"[camera] far = {self.far:g} is not beyond near = {self.near:g}: far must be "
                             "greater than near", key=("far",))
        f = np.subtract(self.look_at, self.position, dtype=np.float64)
        side = np.cross(f / np.linalg.norm(f), self.up)
        if not np.linalg.norm(side) > 1e-9 * max(np.linalg.norm(self.up), 1e-300):
            raise InputError(f"[camera] up = {list(self.up)} is zero or along the view direction (look_at − "
                             "position): give an up that is not parallel to it", key=("up",))
        w, h = self.resolution
        limits.check("pixels", w * h, f"[camera] resolution = [{w}, {h}] is", key=("resolution",))

    def finish(self):
        for name in ("position", "look_at", "up"):
            object.__setattr__(self, name, frozen_array(getattr(self, name)))

    def view(self) -> np.ndarray:
        """(4, 4) float64 world → camera (right-handed, looking down −z)."""
        f = self.look_at - self.position
        f = f / np.linalg.norm(f)
        s = np.cross(f, self.up)
        s = s / np.linalg.norm(s)
        u = np.cross(s, f)
        m = np.eye(4)
        m[0, :3], m[1, :3], m[2, :3] = s, u, -f
        m[:3, 3] = -m[:3, :3] @ self.position
        return m

    def projection(self) -> np.ndarray:
        """(4, 4) float64 camera → clip (OpenGL convention)."""
        w, h = self.resolution
        t = 1.0 / np.tan(np.radians(self.fov) / 2)
        n, f = self.near, self.far
        m = np.zeros((4, 4))
        m[0, 0], m[1, 1] = t * h / w, t
        m[2, 2], m[2, 3] = (f + n) / (n - f), 2 * f * n / (n - f)
        m[3, 2] = -1.0
        return m
