"""Receptacle surfaces read back from a compiled model's `rcp_<name>` sites."""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from tasks.furniture.parts import Receptacle


@dataclass(frozen=True, eq=False)
class Surface:
    """A receptacle's top face in the world: `centre` (3,) the middle of the face, `rotation` (3, 3)
    its frame (columns: u, v, up), `half` (2,) its half extents along u and v, `clearance` the
    free height above it."""

    name: str
    kind: str
    centre: np.ndarray
    rotation: np.ndarray
    half: np.ndarray
    clearance: float

    def to_world(self, uvh: np.ndarray) -> np.ndarray:
        """Surface coordinates (n, 3) as (u, v, height above the face) -> world points (n, 3)."""
        return self.centre + np.asarray(uvh, float) @ self.rotation.T

    def to_local(self, points: np.ndarray) -> np.ndarray:
        """World points (n, 3) -> surface coordinates (n, 3)."""
        return (np.asarray(points, float) - self.centre) @ self.rotation

    def holds(self, point: np.ndarray, height: float, margin: float = 0.0, tolerance: float = 0.01) -> bool:
        """Whether `point` (3,) is the centre of an upright object of `height` resting on this face,
        at least `margin` inside its edges, its rest height within `tolerance`."""
        u, v, h = self.to_local(np.asarray(point, float)[None])[0]
        inside = abs(u) <= self.half[0] - margin and abs(v) <= self.half[1] - margin
        return bool(inside and abs(h - height / 2) <= tolerance)


def read_surfaces(model: mujoco.MjModel, data: mujoco.MjData, receptacles: tuple[Receptacle, ...]) -> dict[str, Surface]:
    """The surfaces of `receptacles` in their current pose (data after mj_kinematics)."""
    out = {}
    for receptacle in receptacles:
        site = model.site(receptacle.site).id
        rotation = data.site_xmat[site].reshape(3, 3).copy()
        size = model.site_size[site]
        centre = data.site_xpos[site] - rotation[:, 2] * size[2]
        out[receptacle.name] = Surface(receptacle.name, receptacle.kind, centre, rotation, size[:2].copy(), 2 * size[2])
    return out
