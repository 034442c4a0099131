"""Approach parameters of a pick or a place: where the base stands, how the hand comes in.

An `Approach` is plain data: the stand angle (rad) about the target, measured from the target's
`front` direction (the horizontal direction from the target towards open floor: a receptacle's
front, or the way the robot came), the stand distance (m) of the base centre from the target, the
grasp (from the top, or from the side along the stand direction) and the pre-grasp clearance (m):
how far before the target the hand waits (above it for a top grasp, in front of it for a side one).
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np


class Grasp(Enum):
    TOP = "top"
    SIDE = "side"


class ApproachError(ValueError):
    """A malformed approach or approach list."""


@dataclass(frozen=True)
class Approach:
    stand_angle: float = 0.0
    stand_distance: float = 0.65
    grasp: Grasp = Grasp.TOP
    pregrasp: float = 0.08

    def __post_init__(self) -> None:
        if not (np.isfinite(self.stand_angle) and abs(self.stand_angle) <= np.pi):
            raise ApproachError(f"stand_angle must lie in [-pi, pi], got {self.stand_angle}")
        if not (0.2 <= self.stand_distance <= 1.5):
            raise ApproachError(f"stand_distance must lie in [0.2, 1.5] m, got {self.stand_distance}")
        if not isinstance(self.grasp, Grasp):
            raise ApproachError(f"grasp must be a Grasp, got {self.grasp!r}")
        if not (0.0 < self.pregrasp <= 0.5):
            raise ApproachError(f"pregrasp clearance must lie in (0, 0.5] m, got {self.pregrasp}")

    def stand_direction(self, front: float) -> np.ndarray:
        """Unit vector (2,) from the target to the stand position, for a target front heading (rad)."""
        angle = front + self.stand_angle
        return np.array([np.cos(angle), np.sin(angle)])

    def stand(self, target: np.ndarray, front: float) -> np.ndarray:
        """Base stand pose (3,) x, y, heading (facing the target) for a target centre (3,)."""
        direction = self.stand_direction(front)
        xy = np.asarray(target, float)[:2] + self.stand_distance * direction
        return np.array([xy[0], xy[1], np.arctan2(-direction[1], -direction[0])])

    def pregrasp_point(self, target: np.ndarray, front: float) -> np.ndarray:
        """Where the end-effector waits before the grasp (3,): above the target for a top grasp,
        between the target and the stand for a side grasp."""
        target = np.asarray(target, float)
        if self.grasp is Grasp.TOP:
            return target + np.array([0.0, 0.0, self.pregrasp])
        return target + np.append(self.pregrasp * self.stand_direction(front), 0.0)


def default_approaches() -> tuple[Approach, ...]:
    """The retry order: straight in from the front with a top grasp, the same once more (a refused
    grasp is retried from where the base stands: a new stand costs a drive and a turn on the spot
    beside the furniture), then 35 degrees to either side, then a side grasp from the front, then
    a higher top pre-grasp from the front."""
    side = np.deg2rad(35.0)
    return (Approach(0.0), Approach(0.0), Approach(side), Approach(-side),
            Approach(0.0, grasp=Grasp.SIDE, pregrasp=0.12), Approach(0.0, stand_distance=0.55, pregrasp=0.12))
