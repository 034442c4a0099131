"""Collision-free base poses for the Fetch with its arm at rest, on the privileged floor grid.

The rest arm reaches about 0.65 m ahead of the base at 0.9 to 1.3 m height, beyond the 0.3 m
footprint, so a start pose needs free floor under the arm too. The robot's collision geoms at
rest are summarised once, in the base frame, as discs (centre (2,), bounding radius); a pose is
clear when its cell is traversable for the footprint and every disc's centre lies farther than
its radius plus two cells from the nearest occupied cell.
"""
from __future__ import annotations

from functools import lru_cache

import mujoco
import numpy as np

from robots.fetch import ARM_JOINTS, ARM_REST, fetch_spec
from tasks.floor_grid import footprint_polygon
from tasks.reachability import Reachability

_MARGIN_CELLS = 2


@lru_cache(maxsize=1)
def rest_discs() -> tuple[np.ndarray, np.ndarray]:
    """(centres (k, 2) in the base frame, radii (k,) of their floor shadows) of the Fetch's colliding geoms other than the
    base cylinder, arm at ARM_REST."""
    model = fetch_spec().compile()
    data = mujoco.MjData(model)
    for joint, q in zip(ARM_JOINTS, ARM_REST):
        data.qpos[model.joint(joint).qposadr[0]] = q
    mujoco.mj_kinematics(model, data)
    base = model.geom("base_link_collision").id
    colliding = [g for g in range(model.ngeom) if model.geom_contype[g] and g != base
                 and model.geom_type[g] != mujoco.mjtGeom.mjGEOM_PLANE]
    origin = data.xpos[model.body("base_link").id, :2]
    centres, radii = [], []
    for g in colliding:
        hull, _ = footprint_polygon(model, data, g)
        centre = data.geom_xpos[g, :2]
        centres.append(centre - origin)
        radii.append(float(np.linalg.norm(hull - centre, axis=1).max()))
    return np.array(centres), np.array(radii)


def pose_is_clear(reach: Reachability, x: float, y: float, yaw: float) -> bool:
    """Whether the Fetch at (x, y, yaw), arm at rest, keeps clear of every occupied cell."""
    grid = reach.grid
    cell = grid.to_cell(np.array([x, y]))
    if not (grid.contains(cell) and reach.traversable[cell[0], cell[1]]):
        return False
    centres, radii = rest_discs()
    c, s = np.cos(yaw), np.sin(yaw)
    world = np.array([x, y]) + centres @ np.array([[c, s], [-s, c]])
    return bool(np.all(reach.clearance_at(world) > radii + _MARGIN_CELLS * grid.resolution))
