"""The benchmark's success predicates (HAB_REFERENCE.md), as pure functions of the state."""
from __future__ import annotations

import numpy as np

from fg_engine.angles import wrap
from tasks.furniture.parts import Articulation

PLACE_RADIUS = 0.15        # m, object centre to its goal
AT_DISTANCE = 0.8          # m, base to a navigation target
AT_HEADING = 0.3           # rad


def picked(held: str | None, obj: str) -> bool:
    """The gripper holds `obj` (the correct object)."""
    return held == obj


def placed(position: np.ndarray, goal: np.ndarray, held: str | None, obj: str) -> bool:
    """`obj`'s centre lies within PLACE_RADIUS of its goal and the gripper does not hold it."""
    return bool(held != obj and float(np.linalg.norm(np.asarray(position) - np.asarray(goal))) <= PLACE_RADIUS)


def is_open(q: float, articulation: Articulation) -> bool:
    """Drawer slide >= 0.4 m, fridge hinge >= 1.42 rad."""
    return bool(q >= articulation.open_at)


def is_closed(q: float, articulation: Articulation) -> bool:
    """Drawer slide <= 0.1 m, fridge hinge <= 0.15 rad."""
    return bool(q <= articulation.closed_at)


def robot_at(base_pose: np.ndarray, target_pose: np.ndarray) -> bool:
    """Base (x, y, yaw) within AT_DISTANCE and AT_HEADING of the target pose."""
    base_pose, target_pose = np.asarray(base_pose, float), np.asarray(target_pose, float)
    heading = wrap(base_pose[2] - target_pose[2])
    return bool(np.linalg.norm(base_pose[:2] - target_pose[:2]) <= AT_DISTANCE and abs(heading) <= AT_HEADING)
