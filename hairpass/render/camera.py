"""The camera's matrices as the shaders and the EXR metadata want them.

A *window* renders part of the frame (a crop) at a chosen scale: the supersampled reference of the
benchmark renders a crop at 4 x 4 the pixels. Pixel coordinates here have row 0 at the top.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class View:
    """What one render sees.

    view: (4, 4) float64 world -> camera; proj: (4, 4) float64 camera -> clip (window applied)
    eye: (3,) float64; resolution: (width, height) of the rendered image, pixels
    focal_px: pixels per world unit at distance 1 along the view axis
    """

    view: np.ndarray
    proj: np.ndarray
    eye: np.ndarray
    resolution: tuple[int, int]
    focal_px: float

    @property
    def view_proj(self) -> np.ndarray:
        return self.proj @ self.view

    @property
    def principal_px(self) -> tuple[float, float]:
        """Where the view axis meets the image, GL pixels (y up): the centre, unless a window moved it."""
        c = self.proj @ np.array([0.0, 0.0, -1.0, 1.0])
        return tuple(float((c[i] / c[3] * 0.5 + 0.5) * self.resolution[i]) for i in range(2))

    def gl_matrix(self, m: np.ndarray) -> bytes:
        """Column-major float32 bytes for a ``mat4`` uniform."""
        return np.ascontiguousarray(m.T, np.float32).tobytes()


def make_view(camera, window=None, scale: int = 1) -> View:
    """``window`` = (x0, y0, w, h) pixels of the full frame (row 0 at the top), default all of it;
    the image rendered is (w x scale, h x scale) pixels."""
    W, H = camera.resolution
    x0, y0, w, h = window if window is not None else (0, 0, W, H)
    proj = camera.projection()
    # NDC of the window's edges in the full frame (GL: y up), mapped to [-1, 1]
    ax, bx = 2.0 * x0 / W - 1.0, 2.0 * (x0 + w) / W - 1.0
    ay, by = 1.0 - 2.0 * (y0 + h) / H, 1.0 - 2.0 * y0 / H
    crop = np.eye(4)
    crop[0, 0], crop[0, 3] = 2.0 / (bx - ax), -(bx + ax) / (bx - ax)
    crop[1, 1], crop[1, 3] = 2.0 / (by - ay), -(by + ay) / (by - ay)
    # applied to clip coordinates: x' = sx x + tx w, so that x'/w = sx (x/w) + tx
    proj = crop @ proj
    res = (int(w * scale), int(h * scale))
    focal = 0.5 * res[1] * proj[1, 1]
    return View(camera.view(), proj, np.asarray(camera.position, float), res, float(focal))


def metadata(camera) -> dict:
    """``worldToCamera`` and ``worldToNDC`` as OpenEXR's standard attributes store them: Imath's
    row-vector convention (p' = p M), i.e. the transposes of the column-vector matrices
    :meth:`~hairpass.scene.Camera.view` and ``projection() @ view()``; NDC is OpenGL's [-1, 1]^3."""
    v = camera.view()
    return {"worldToCamera": np.ascontiguousarray(v.T, np.float32),
            "worldToNDC": np.ascontiguousarray((camera.projection() @ v).T, np.float32)}
