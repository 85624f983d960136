"""The reference's own pinhole camera, from the scene file's camera keys (none of the renderer's maths).

Camera frame: forward f = normalize(look_at - position), right r = normalize(f x up), image-up
u = r x f. A world point X with c = X - position projects to the pixel

    x = W/2 + F (c.r)/(c.f),    y = H/2 - F (c.u)/(c.f),    F = (H/2) / tan(fov/2)

(pixels, row 0 at the top; pixel (i, j) is the square [i, i+1] x [j, j+1]; F is the focal length in
pixels, the same for both axes: square pixels). ``depth`` is c.f, the distance along the view axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Camera:
    """position, look_at, up: (3,) float64 world; fov: vertical field of view, degrees;
    resolution: (width, height) pixels."""

    position: np.ndarray
    look_at: np.ndarray
    up: np.ndarray
    fov: float
    resolution: tuple[int, int]

    @staticmethod
    def make(position, look_at, up=(0.0, 1.0, 0.0), fov=35.0, resolution=(1920, 1080)) -> "Camera":
        return Camera(np.asarray(position, np.float64), np.asarray(look_at, np.float64),
                      np.asarray(up, np.float64), float(fov), (int(resolution[0]), int(resolution[1])))

    @staticmethod
    def from_scene(scene) -> "Camera":
        """From a loaded scene (``hairpass.scene.load``): only its numbers are read."""
        c = scene.camera
        return Camera.make(c.position, c.look_at, c.up, c.fov, c.resolution)

    @property
    def focal_px(self) -> float:
        return 0.5 * self.resolution[1] / np.tan(np.radians(self.fov) / 2.0)

    @property
    def basis(self) -> np.ndarray:
        """(3, 3) rows: right, image-up, forward (orthonormal)."""
        f = self.look_at - self.position
        f = f / np.linalg.norm(f)
        r = np.cross(f, self.up)
        r = r / np.linalg.norm(r)
        u = np.cross(r, f)
        return np.stack([r, u, f])

    def to_camera(self, X: np.ndarray) -> np.ndarray:
        """(..., 3) world -> (..., 3) camera coordinates (right, image-up, forward)."""
        X = np.asarray(X, np.float64)
        # einsum, not BLAS: OpenBLAS' threads thrash on a loaded machine for (N, 3) x (3, 3)
        c = np.einsum("ij,kj->ik", X.reshape(-1, 3) - self.position, self.basis)
        return c.reshape(X.shape)

    def project(self, X: np.ndarray):
        """(..., 3) world -> (pixels (..., 2) float64, depth (...,) float64)."""
        c = self.to_camera(X)
        W, H = self.resolution
        F = self.focal_px
        z = c[..., 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            px = np.stack([0.5 * W + F * c[..., 0] / z, 0.5 * H - F * c[..., 1] / z], -1)
        return px, z

    def image(self, c: np.ndarray) -> np.ndarray:
        """(..., 3) camera coordinates -> (..., 2) pixels."""
        W, H = self.resolution
        F = self.focal_px
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.stack([0.5 * W + F * c[..., 0] / c[..., 2], 0.5 * H - F * c[..., 1] / c[..., 2]], -1)

    def image_components(self, x, y, z):
        """``image`` on component arrays: camera coordinates (x, y, z) -> pixels (u, v)."""
        W, H = self.resolution
        F = self.focal_px
        return 0.5 * W + F * x / z, 0.5 * H - F * y / z

    def camera_directions(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Unit directions (N, 3), in camera coordinates, of the rays through pixel positions (x, y)."""
        W, H = self.resolution
        d = np.stack([np.ravel(x) - 0.5 * W, 0.5 * H - np.ravel(y), np.full(np.size(x), self.focal_px)],
                     -1).astype(np.float64)
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    def directions(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Unit world directions (N, 3) of the rays through pixel positions (x, y) (pixel units)."""
        W, H = self.resolution
        F = self.focal_px
        d = np.stack([np.ravel(x) - 0.5 * W, 0.5 * H - np.ravel(y),
                      np.full(np.size(x), F)], -1).astype(np.float64)
        d = np.einsum("ij,jk->ik", d, self.basis)
        return d / np.linalg.norm(d, axis=-1, keepdims=True)
