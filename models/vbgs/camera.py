"""RGB-D camera frames as the map consumes them: plain numpy data, world-frame points out.

Conventions are MuJoCo's (robots/cameras.py): a camera looks along its -z axis with y up; depth is
the distance along the optical axis in metres; `rotation` (3, 3) is camera-to-world (its columns
are the camera axes in the world), `position` (3,) the optical centre in the world.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fg_engine.errors import ObservationError


@dataclass(frozen=True)
class PinholeIntrinsics:
    """width, height in pixels; fx, fy focal lengths in pixels; cx, cy the principal point in
    pixels from the image's top-left corner (pixel centres at +0.5)."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @classmethod
    def from_fovy(cls, width: int, height: int, fovy_degrees: float) -> "PinholeIntrinsics":
        """Square pixels, principal point at the centre, vertical field of view `fovy_degrees` (MuJoCo's)."""
        focal = 0.5 * height / np.tan(0.5 * np.deg2rad(fovy_degrees))
        return cls(int(width), int(height), focal, focal, 0.5 * width, 0.5 * height)

    def rays(self) -> np.ndarray:
        """Per pixel the camera-frame point at unit depth, (height, width, 3)."""
        x = (np.arange(self.width) + 0.5 - self.cx) / self.fx
        y = -(np.arange(self.height) + 0.5 - self.cy) / self.fy
        xs, ys = np.meshgrid(x, y)
        return np.stack([xs, ys, -np.ones_like(xs)], axis=-1)


@dataclass(frozen=True, eq=False)
class CameraFrame:
    """One RGB-D image with its camera. rgb (h, w, 3) uint8 or float in [0, 1]; depth (h, w) metres;
    pixels at or beyond `max_depth` are empty; `exclude` (h, w) bool marks pixels to leave out
    (e.g. the robot's own links or the held object from a segmentation image)."""

    rgb: np.ndarray
    depth: np.ndarray
    intrinsics: PinholeIntrinsics
    position: np.ndarray
    rotation: np.ndarray
    max_depth: float = np.inf
    exclude: np.ndarray | None = None

    def __post_init__(self) -> None:
        shape = (self.intrinsics.height, self.intrinsics.width)
        if np.shape(self.depth) != shape or np.shape(self.rgb) != shape + (3,):
            raise ObservationError(f"camera frame: depth {np.shape(self.depth)} and rgb {np.shape(self.rgb)} must be "
                                   f"{shape} and {shape + (3,)} for these intrinsics")
        if np.shape(self.position) != (3,) or np.shape(self.rotation) != (3, 3):
            raise ObservationError("camera frame: position must be (3,) and rotation (3, 3)")
        if self.exclude is not None and np.shape(self.exclude) != shape:
            raise ObservationError(f"camera frame: exclude mask must be {shape}, got {np.shape(self.exclude)}")

    def points(self) -> np.ndarray:
        """World-frame coloured points (n, 6) [x, y, z, r, g, b] of the valid, kept pixels."""
        depth = np.asarray(self.depth, dtype=float)
        valid = np.isfinite(depth) & (depth > 0) & (depth < self.max_depth)
        if self.exclude is not None:
            valid &= ~np.asarray(self.exclude, dtype=bool)
        local = self.intrinsics.rays()[valid] * depth[valid][:, None]
        world = np.asarray(self.position, float) + local @ np.asarray(self.rotation, float).T
        rgb = np.asarray(self.rgb)[valid]
        colour = rgb.astype(float) / 255.0 if np.issubdtype(rgb.dtype, np.integer) else rgb.astype(float)
        return np.hstack([world, colour])
