"""The joint velocity box: the commands of one control period that keep every joint inside its
limits, written into the action's bounds each time the joints are sensed.

low_i = max(-speed_i, min((lower_i + margin - angle_i) / dt, 0)),
high_i = min(speed_i, max((upper_i - margin - angle_i) / dt, 0)):
within +-speed, and never forcing a joint already past its margin further (the 0). Compiled,
in place: it runs every tick, and as Python floats it was 7 to 12 us of the arm's reading.
"""
from __future__ import annotations

import numpy as np

from fg_engine.compiled import kernel
from fg_engine.fast_call import FastCall
from models.kinematics import KinematicChain


@kernel(prototype="F1 F1 F1 F1 f F1 F1")
def _write_box(angles, lower, upper, speed, dt, low, high):
    # each min / max as Python's builtins do it: the first argument unless the second is
    # strictly beyond it (so equal values, signed zeros included, keep the first)
    for i in range(angles.size):
        below = (lower[i] - angles[i]) / dt
        if 0.0 < below:
            below = 0.0
        low[i] = below if below > -speed[i] else -speed[i]
        above = (upper[i] - angles[i]) / dt
        if above < 0.0:
            above = 0.0
        high[i] = above if above < speed[i] else speed[i]


class JointVelocityBox:
    """box(angles (n,), low (n,), high (n,)) writes the joint velocity bounds of `chain`'s joints
    within +-speed (n,) that keep them `margin` (rad) inside their limits after one period dt (s).
    `kernel`: the compiled function it calls (a declaration adds it to its level's kernels)."""

    kernel = _write_box

    def __init__(self, chain: KinematicChain, speed: np.ndarray, margin: float, dt: float) -> None:
        # own writable arrays: the argument types of the kernel's prototype
        self.lower = np.ascontiguousarray(np.asarray(chain.lower, float) + margin)
        self.upper = np.ascontiguousarray(np.asarray(chain.upper, float) - margin)
        self.speed = np.array(np.broadcast_to(np.asarray(speed, float), self.lower.shape), order="C")
        self.dt = float(dt)
        self._write = FastCall(_write_box)

    def __call__(self, angles: np.ndarray, low: np.ndarray, high: np.ndarray) -> None:
        self._write(angles, self.lower, self.upper, self.speed, self.dt, low, high)

    def bounds(self, angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) for `angles`, as new arrays."""
        low, high = np.empty_like(self.lower), np.empty_like(self.upper)
        self(np.ascontiguousarray(angles, dtype=float), low, high)
        return low, high
