"""Where the base can stand for a pick or a place: the footprint on free floor and the folded arm
clear of the furniture.

The folded (rest) arm's wrist is about 0.6 m before the base centre and 0.24 m to its right, at
1.1 to 1.3 m: a stand that the floor grid allows can still put the forearm into a fridge or a wall
beside the target, and the stand step then times out pushing against it. `StandCheck` tests a
stand pose against the scene's static boxes (TaskFacts' obstacle boxes, privileged like the floor
map) with points along the folded arm's links; `feasible_approach` turns an approach whose stand
fails into the nearest one about the same target that passes (other stand angles, then distances).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from fg_engine.angles import wrap
from models.kinematics import KinematicChain, forward_kinematics
from models.navigation import FreeSpace
from models.pick_place.approaches import Approach


def box_distances(points: np.ndarray, centres: np.ndarray, halves: np.ndarray, rotations: np.ndarray) -> np.ndarray:
    """Signed distances (m, n) from points (m, 3) to oriented boxes (centres (n, 3), half extents
    (n, 3), rotations (n, 3, 3) world from box): negative inside."""
    local = np.einsum("nji,mnj->mni", rotations, points[:, None, :] - centres[None])
    q = np.abs(local) - halves[None]
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=-1)
    return outside + np.minimum(q.max(axis=-1), 0.0)


def arm_points(chain: KinematicChain, joints: np.ndarray, root_pos: np.ndarray, root_quat: np.ndarray,
               per_link: int = 4) -> np.ndarray:
    """Points (k, 3) in the base frame along the links of `chain` at `joints` (7,), the chain's root
    at (root_pos (3,), root_quat (4,)) in the base frame: `per_link` per segment between joint
    frames, up to the last one (the hand beyond it hangs over the work surface by design: at a
    counter's stand the folded hand is a centimetre above its top)."""
    positions, _ = forward_kinematics(chain, np.asarray(joints, float), np.asarray(root_pos, float),
                                      np.asarray(root_quat, float))
    links = positions[:-1]
    s = np.linspace(0.0, 1.0, per_link, endpoint=False)[:, None, None]
    segments = links[:-1][None] + s * (links[1:] - links[:-1])[None]
    return np.vstack([segments.reshape(-1, 3), links[-1:]])


@dataclass(frozen=True)
class StandCheck:
    """space: the footprint's free space; boxes: (centres (n, 3), halves (n, 3), rotations (n, 3, 3));
    arm (k, 3): folded-arm points in the base frame; radius (m): the links' thickness plus room."""

    space: FreeSpace
    centres: np.ndarray
    halves: np.ndarray
    rotations: np.ndarray
    arm: np.ndarray
    radius: float = 0.08

    def arm_margin(self, pose: np.ndarray) -> float:
        """Smallest distance (m) from the folded arm at base pose (3,) to a box, less `radius`."""
        if len(self.centres) == 0:
            return np.inf
        c, s = np.cos(pose[2]), np.sin(pose[2])
        world = self.arm @ np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]]) + np.array([pose[0], pose[1], 0.0])
        return float(box_distances(world, self.centres, self.halves, self.rotations).min() - self.radius)

    def clear(self, pose: np.ndarray) -> bool:
        """The footprint on traversable floor and the folded arm clear of every box."""
        return bool(self.space.is_traversable(np.asarray(pose[:2], float))) and self.arm_margin(pose) >= 0.0


#: tried in order after the approach itself: stand angles either side, then nearer and farther
ANGLE_STEPS = np.deg2rad([20.0, -20.0, 40.0, -40.0, 60.0, -60.0, 80.0, -80.0])
DISTANCE_STEPS = (0.55, 0.75)


def feasible_approach(check: StandCheck, approach: Approach, target: np.ndarray, front: float) -> Approach:
    """`approach` when its stand about `target` (3,) (front heading `front`) passes `check`, else the
    first passing variant (ANGLE_STEPS, then DISTANCE_STEPS at each angle); when none passes, the
    variant on free floor whose arm keeps the largest margin (or the approach itself)."""
    variants = [approach] + [replace(approach, stand_angle=float(wrap(approach.stand_angle + d))) for d in ANGLE_STEPS]
    variants += [replace(v, stand_distance=d) for v in variants for d in DISTANCE_STEPS]
    best, best_margin = approach, -np.inf
    for variant in variants:
        pose = variant.stand(target, front)
        if not check.space.is_traversable(pose[:2]):
            continue
        margin = check.arm_margin(pose)
        if margin >= 0.0:
            return variant
        if margin > best_margin:
            best, best_margin = variant, margin
    return best
