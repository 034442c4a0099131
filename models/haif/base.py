"""The differential-drive base model: wheel rotations (intrinsic) and planar pose (extrinsic).

g_e of the base (DESIGN.md section 4), with the previous pose (x, y, theta)_{t-1} and wheel
angles phi_{t-1} the sensed constants of the tick: clamped variables fed by the base-pose and
wheel ports, inputs of the function like the wheels (so dg_e/dmu_e = 0 for the base belief):

    x = x_{t-1} + (r/2)(dphi_R + dphi_L) cos(theta_{t-1}),  y likewise with sin,
    theta = theta_{t-1} + (r/l)(dphi_R - dphi_L),            dphi = phi - phi_{t-1}.

`BaseToRoot` predicts the arm root pose [t; q] (7,) from the base pose: the root sits at the
fixed offset (p, q_rb) in the base frame, t = [x, y, 0] + R_z(theta) p, q = q_z(theta) * q_rb.
`HeadingGoal` is the base-pose attractor f = k [x* - x, y* - y, wrap(theta* - theta)] (masked),
whose heading can be refreshed every tick to face the goal: theta* = atan2(y* - y, x* - x), and
whose position setpoint is the goal seen through a `lookahead`: at most that far from the base.
"""
from __future__ import annotations

import math

import numpy as np

from fg_engine.angles import wrap_float
from fg_engine.compiled import kernel
from fg_engine.continuous import Force, GaussianFactor, GenerativeFunction, wrap
from fg_engine.fast_call import FastCall
from models import quaternion as quat
from models.binding import unicycle
from models.quaternion import axis_angle_derivative, right_matrix

Z_AXIS = np.array([0.0, 0.0, 1.0])


class DiffDrive(GenerativeFunction):
    """(wheels [phi_R, phi_L] (2,), previous pose (3,), previous wheels (2,)) -> next base pose (3,)."""

    input_dims, output_dim = (2, 3, 2), 3
    parameters = frozenset({"radius", "separation"})

    def __init__(self, radius: float, separation: float) -> None:
        self.radius, self.separation = float(radius), float(separation)

    def __call__(self, wheels: np.ndarray, previous_pose: np.ndarray, previous_wheels: np.ndarray) -> np.ndarray:
        d_right, d_left = wheels - previous_wheels
        x, y, theta = previous_pose
        forward, turn = unicycle(d_right, d_left, self.radius, self.separation)
        return np.array([x + forward * np.cos(theta), y + forward * np.sin(theta), theta + turn])

    def jacobians(self, wheels: np.ndarray, previous_pose: np.ndarray, previous_wheels: np.ndarray) -> list[np.ndarray]:
        theta = previous_pose[2]
        c, s = np.cos(theta), np.sin(theta)
        half = 0.5 * self.radius
        turn = self.radius / self.separation
        forward = half * float(np.sum(wheels - previous_wheels))
        d_wheels = np.array([[half * c, half * c], [half * s, half * s], [turn, -turn]])
        d_pose = np.array([[1.0, 0.0, -forward * s], [0.0, 1.0, forward * c], [0.0, 0.0, 1.0]])
        return [d_wheels, d_pose, -d_wheels]


class BaseToRoot(GenerativeFunction):
    """base pose [x, y, theta] (3,) -> arm root pose [t (3), q (4)] (7,)."""

    input_dims, output_dim = (3,), 7
    parameters = frozenset({"offset_pos", "offset_quat"})

    def __init__(self, offset_pos: np.ndarray, offset_quat: np.ndarray) -> None:
        self.offset_pos = np.asarray(offset_pos, float)
        self.offset_quat = np.asarray(offset_quat, float)

    def __call__(self, pose: np.ndarray) -> np.ndarray:
        q_z = quat.from_axis_angle(Z_AXIS, pose[2])
        t = np.array([pose[0], pose[1], 0.0]) + quat.rotate(q_z, self.offset_pos)
        return np.concatenate([t, quat.multiply(q_z, self.offset_quat)])

    def jacobians(self, pose: np.ndarray) -> list[np.ndarray]:
        c, s = np.cos(pose[2]), np.sin(pose[2])
        px, py, _ = self.offset_pos
        jac = np.zeros((7, 3))
        jac[0, 0] = jac[1, 1] = 1.0
        jac[0, 2], jac[1, 2] = -s * px - c * py, c * px - s * py
        jac[3:, 2] = right_matrix(self.offset_quat) @ axis_angle_derivative(Z_AXIS, pose[2])
        return [jac]


class BasePoseFactor(GaussianFactor):
    """A Gaussian factor on a planar pose [x, y, theta] whose heading error is wrapped to (-pi, pi]."""

    def residual(self, y: np.ndarray, prediction: np.ndarray) -> np.ndarray:
        eps = y - prediction
        eps[2] = wrap(eps[2])
        return eps


REVERSE_COS = np.cos(np.deg2rad(30.0))


@kernel
def _hypot_compiled(a, b):
    return np.hypot(a, b)


#: np.hypot of two Python floats without numpy's per-call cost (numba calls the same libm hypot)
_hypot = FastCall(_hypot_compiled)


def turn_first(heading_error: float, limit: float) -> float:
    """The share (0..1) of the position pull a base facing `heading_error` (rad) away from where
    it drives keeps: cos(error)^2 scaled to reach 0 at `limit` rad (beyond it, it turns on the spot)."""
    c, c_limit = math.cos(heading_error), math.cos(limit)          # libm's cos, as np.cos (every tick)
    return max(0.0, (c - c_limit) / (1.0 - c_limit)) ** 2


class HeadingGoal(Force):
    """Attractor on the base pose belief (3,): f = gain [x* - x, y* - y, wrap(theta* - theta)] * mask
    (mask (3,) real weights: the position and heading gains of a goal set).

    face_goal: every refresh sets theta* = atan2(y* - y, x* - x) from the current belief (a
    constant of the tick), so the base turns to face the goal while it drives; within
    `face_radius` (m) of the goal the last heading is kept (the direction of a vanishing offset
    is noise, and chasing it spins the base on the spot), or, for a goal set that starts there
    (`fresh`), the belief's own heading.

    final_heading: a goal pose (position and heading) for a base that cannot move sideways: while
    the base is farther than `drive_radius` (m) from the goal position it faces the goal and drives
    there, then it turns to final_heading (and keeps it until it is pushed back beyond twice the
    radius: hysteresis, so the two headings do not alternate at the boundary). A goal within
    `reverse_radius` (m) and within 30 degrees of straight behind the final heading is backed
    into, keeping the heading (turning on the spot next to furniture is what a retreat avoids);
    once backing it goes on while the goal stays anywhere behind (hysteresis again: a base that
    turned a little while backing would otherwise turn round to face a goal a few cm away).

    target (2,): the goal position; setpoint (3,): what the force pulls to this tick. While driving,
    the position setpoint is x + clip(target - x, lookahead) (the pull saturates, as the hand's
    does, so the base neither races at far goals nor swings wide arcs) blended by
    s = `turn_first(heading error, turn_limit)` with the `anchor`: s (x + clip(...)) + (1 - s) anchor,
    the heading error the sensed one (a blocked base's belief has turned where the base has not).

    anchor: the variable holding the sensed base pose (3,) (mean row 0; the controller's
    declaration binds it), or None (then the position pull is scaled by s instead). A base that
    turns on the spot holds where it is: the belief's lead from driving (wheel angles ahead of the
    sensed ones) is pulled back, where scaling the pull left it commanding forward speed, and a base
    that had run into furniture pressed on against it and could not turn.
    """

    input_dims, output_dim = (3,), 3
    parameters = frozenset({"gain", "setpoint", "weights"})

    def __init__(self) -> None:
        _hypot(0.0, 0.0)            # loads the kernel now, not at the first tick that faces a goal
        self.gain = 0.0
        self.target = np.zeros(2)
        self.setpoint = np.zeros(3)
        self.mask = np.array([1.0, 1.0, 1.0])
        #: the mask the force uses this tick: while the base turns to face where it drives, its
        #: position pull is scaled by turn_first, so it turns on the spot first (a diff drive that
        #: drives while facing away swings into furniture)
        self.weights = self.mask.copy()
        self.lookahead = 0.8
        self.turn_limit = 0.8
        self.anchor = None
        self.face_goal = False
        self.face_radius = 0.15
        self.fresh = True
        self.final_heading: float | None = None
        self.drive_radius = 0.1
        self.reverse_radius = 1.0
        self._arrived = False
        self._backing = False

    @property
    def active(self) -> bool:
        return self.gain != 0.0 and any(self.mask.tolist())      # read every tick: Python's any is cheaper

    def refresh(self, pose: np.ndarray) -> None:
        # on Python floats (every tick of a driving base): numpy's operations in the same order
        # (math's atan2 and cos are the same libm calls; np.hypot's, compiled, replaces math.hypot,
        # which rounds otherwise)
        x, y, theta = pose.tolist()
        tx, ty = self.target.tolist()
        ox, oy = tx - x, ty - y
        heading, driving, distance = self._refresh_heading(ox, oy, theta)
        mx, my, mtheta = self.mask.tolist()
        sx, sy = tx, ty
        if driving:
            if distance is None:
                distance = _hypot(ox, oy)
            if distance > self.lookahead:
                scale = self.lookahead / distance
                sx, sy = x + ox * scale, y + oy * scale
            if self.anchor is None:
                share = turn_first(wrap_float(heading - theta), self.turn_limit)
                mx, my = mx * share, my * share
            else:
                ax, ay, atheta = self.anchor.mean[0].tolist()
                share = turn_first(wrap_float(heading - atheta), self.turn_limit)
                sx, sy = share * sx + (1.0 - share) * ax, share * sy + (1.0 - share) * ay
        setpoint, weights = self.setpoint, self.weights
        setpoint[0], setpoint[1], setpoint[2] = sx, sy, heading
        weights[0], weights[1], weights[2] = mx, my, mtheta

    def _refresh_heading(self, dx: float, dy: float, theta: float) -> tuple[float, bool, float | None]:
        """This tick's heading setpoint from the offset (dx, dy) to the target and the belief's
        heading; whether the heading is the direction of travel; the distance to the target when
        it was needed here (else None)."""
        heading = float(self.setpoint[2])
        if self.final_heading is not None:
            distance = _hypot(dx, dy)
            self._arrived = distance <= (2.0 if self._arrived else 1.0) * self.drive_radius
            bearing = math.atan2(dy, dx)
            behind = -math.cos(wrap_float(bearing - self.final_heading))
            self._backing = distance <= self.reverse_radius and behind > (0.0 if self._backing else REVERSE_COS)
            if self._arrived or self._backing:       # there, or a short way straight back: keep the heading
                return float(self.final_heading), False, distance
            return bearing, True, distance
        if self.face_goal:
            driving = dx * dx + dy * dy > self.face_radius ** 2
            if driving:
                heading = math.atan2(dy, dx)
            elif self.fresh:
                heading = theta
            if self.fresh:
                self.fresh = False
            return heading, driving, None
        return heading, False, None

    def __call__(self, pose: np.ndarray) -> np.ndarray:
        error = self.setpoint - pose
        error[2] = wrap(error[2])
        return self.gain * self.weights * error

    def jacobians(self, pose: np.ndarray) -> list[np.ndarray]:
        return [-self.gain * np.diag(self.weights)]
