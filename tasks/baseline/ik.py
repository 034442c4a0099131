"""Differential inverse kinematics of the whole Fetch with mink: a GoalSet -> one 30 Hz action.

A robot-only MuJoCo model (robots.fetch.fetch_spec: the Fetch on a floor, no scene) is mink's
Configuration; each tick its qpos is set from the observation (base x, y, yaw from base_pose, the
7 arm angles from joint; the wheels stay at 0) and one QP is solved:

- a FrameTask on the `ee` site for ee_position (and ee_orientation when the GoalSet has one);
- a PostureTask on the GoalSet's fixed joints (NaN entries free; continuous joints the short way);
- a FrameTask on `base_link` for base_position / base_heading: x, y and yaw only. The base cannot
  slide sideways (equality constraint `NoSideSlip`), so it is turned to face a base goal farther
  than `face_radius` (driving only once it faces it within `drive_angle`) and to the goal's
  heading once there (hysteresis: back to facing the goal when it drifts past `refacing_radius`);
- a DampingTask that makes moving the base dearer than moving the arm, wheels frozen, the arm's
  joint limits (ConfigurationLimit) and every velocity bound of robots.action (VelocityLimit).

The QP's velocity (nv,) maps to the action: V = the base's x, y velocity projected on its heading,
omega = its yaw rate, the arm's 7 joint velocities; clipped to robots.action's bounds.
"""
from __future__ import annotations

from dataclasses import dataclass

import mink
import mujoco
import numpy as np

from fg_engine.angles import wrap

from models import quaternion as quat
from models.goals import GoalSet
from robots.action import MAX_FORWARD_SPEED, MAX_TURN_RATE, clip_action, make_action
from robots.fetch import ARM_JOINTS, BASE_JOINTS, WHEEL_JOINTS, fetch_spec
from robots.fetch_urdf import ARM_CONTINUOUS, ARM_MAX_VELOCITY

CONTROL_DT = 1.0 / 30.0




@dataclass(frozen=True)
class IKParams:
    """Task gains (the fraction of the error removed per tick, mink's `gain`), costs, the base's
    damping cost (per metre / radian of base motion, against the arm's), the base facing radii (m)
    (a goal closer than `reverse_radius` behind the base is reached backwards) and the fraction of the
    URDF's arm velocity limits (of robots.action's base bounds) the QP may use."""

    ee_gain: float = 0.15
    posture_gain: float = 0.15
    base_gain: float = 0.3
    position_cost: float = 1.0
    orientation_cost: float = 0.5
    posture_cost: float = 1.0
    posture_cost_with_ee: float = 0.3
    base_position_cost: float = 1.0
    base_heading_cost: float = 1.0
    base_damping: float = 1.0
    arm_damping: float = 0.01
    face_radius: float = 0.05
    refacing_radius: float = 0.1
    reverse_radius: float = 0.5
    drive_angle: float = 0.3
    arm_speed_fraction: float = 0.6
    base_speed: float = 0.5

    def __post_init__(self) -> None:
        for name in ("ee_gain", "posture_gain", "base_gain"):
            if not 0.0 < getattr(self, name) <= 1.0:
                raise ValueError(f"IKParams.{name} must lie in (0, 1], got {getattr(self, name)}")
        if not 0.0 < self.face_radius <= self.refacing_radius:
            raise ValueError(f"IKParams needs 0 < face_radius <= refacing_radius, got "
                             f"{self.face_radius}, {self.refacing_radius}")


class NoSideSlip(mink.Task):
    """The differential drive's constraint: the base's velocity along its own y axis is zero,
    -sin(yaw) vx + cos(yaw) vy = 0 (one row; error 0, so as an equality constraint A dq = 0)."""

    def __init__(self, model: mujoco.MjModel) -> None:
        super().__init__(cost=np.ones(1), gain=1.0)
        dof = [int(model.jnt_dofadr[model.joint(name).id]) for name in BASE_JOINTS]
        self._x, self._y, self._yaw_qpos = dof[0], dof[1], int(model.jnt_qposadr[model.joint(BASE_JOINTS[2]).id])
        self._row = np.zeros((1, model.nv))

    def compute_error(self, configuration: mink.Configuration) -> np.ndarray:
        return np.zeros(1)

    def compute_jacobian(self, configuration: mink.Configuration) -> np.ndarray:
        yaw = configuration.q[self._yaw_qpos]
        self._row[0, self._x], self._row[0, self._y] = -np.sin(yaw), np.cos(yaw)
        return self._row


class FetchIK:
    """One mink QP per tick on a robot-only Fetch. `sync(obs)` then `action(goal)`; `ee_pose()`
    is the model's own forward kinematics of the synced state (the observation has no ee_quat)."""

    def __init__(self, params: IKParams = IKParams()) -> None:
        self.params = params
        model = fetch_spec().compile()
        self.model = model
        self.configuration = mink.Configuration(model)
        joint = lambda name: model.joint(name).id
        self._base_qpos = np.array([model.jnt_qposadr[joint(n)] for n in BASE_JOINTS])
        self._base_dof = np.array([model.jnt_dofadr[joint(n)] for n in BASE_JOINTS])
        self._arm_qpos = np.array([model.jnt_qposadr[joint(n)] for n in ARM_JOINTS])
        self._arm_dof = np.array([model.jnt_dofadr[joint(n)] for n in ARM_JOINTS])
        limited = model.jnt_limited[[joint(n) for n in ARM_JOINTS]].astype(bool)
        ranges = model.jnt_range[[joint(n) for n in ARM_JOINTS]]
        inside = 1e-6                                   # strictly inside: ConfigurationLimit's own check
        self._arm_lower = np.where(limited, ranges[:, 0] + inside, -np.inf)
        self._arm_upper = np.where(limited, ranges[:, 1] - inside, np.inf)
        wheel_dof = [int(model.jnt_dofadr[joint(n)]) for n in WHEEL_JOINTS]
        p = params
        self.ee_task = mink.FrameTask("ee", "site", position_cost=p.position_cost, orientation_cost=0.0, gain=p.ee_gain)
        self.base_task = mink.FrameTask("base_link", "body", position_cost=[p.base_position_cost] * 2 + [0.0],
                                        orientation_cost=[0.0, 0.0, p.base_heading_cost], gain=p.base_gain)
        self.posture_task = mink.PostureTask(model, cost=np.zeros(model.nv), gain=p.posture_gain)
        damping = np.full(model.nv, p.arm_damping)
        damping[self._base_dof] = p.base_damping
        self.damping_task = mink.DampingTask(model, damping)
        self.constraints = [mink.DofFreezingTask(model, dof_indices=wheel_dof), NoSideSlip(model)]
        speeds = {n: p.arm_speed_fraction * v for n, v in zip(ARM_JOINTS, ARM_MAX_VELOCITY)}
        planar = p.base_speed * MAX_FORWARD_SPEED
        speeds.update({BASE_JOINTS[0]: planar, BASE_JOINTS[1]: planar, BASE_JOINTS[2]: p.base_speed * MAX_TURN_RATE})
        self.limits = [mink.ConfigurationLimit(model), mink.VelocityLimit(model, speeds)]
        self._facing = True
        self._goal: GoalSet | None = None

    # --- state -----------------------------------------------------------------------------------
    def sync(self, obs: dict) -> None:
        """Set the model's state to the observed base pose (3,) and arm angles (7,); an angle pushed
        past its joint limit (a contact) is read at the limit, which keeps the QP feasible."""
        q = self.configuration.q.copy()
        q[self._base_qpos] = np.asarray(obs["base_pose"], float)
        q[self._arm_qpos] = np.clip(np.asarray(obs["joint"], float), self._arm_lower, self._arm_upper)
        self.configuration.update(q)

    @property
    def base_pose(self) -> np.ndarray:
        return self.configuration.q[self._base_qpos].copy()

    @property
    def arm(self) -> np.ndarray:
        return self.configuration.q[self._arm_qpos].copy()

    def ee_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """(position (3,), w-x-y-z quaternion (4,)) of the `ee` site in the world."""
        transform = self.configuration.get_transform_frame_to_world("ee", "site")
        return transform.translation().copy(), transform.rotation().wxyz.copy()

    # --- the QP ----------------------------------------------------------------------------------
    def velocity(self, goal: GoalSet) -> np.ndarray:
        """The QP's joint velocity (nv,) for one tick towards `goal` (zeros for a goal with no term)."""
        if goal is not self._goal:                      # a new goal set: face its base goal first
            self._goal, self._facing = goal, True
        tasks = [self.damping_task]
        if goal.ee_position is not None:
            tasks.append(self._ee(goal))
        if goal.joints is not None:
            tasks.append(self._posture(goal))
        if goal.base_position is not None or goal.base_heading is not None:
            tasks.append(self._base(goal))
        if len(tasks) == 1:
            return np.zeros(self.model.nv)
        return mink.solve_ik(self.configuration, tasks, CONTROL_DT, solver="daqp", damping=1e-6,
                             limits=self.limits, constraints=self.constraints)

    def action(self, goal: GoalSet) -> np.ndarray:
        """The (10,) action [V, omega, 7 arm velocities, gripper] for one tick towards `goal`."""
        v = self.velocity(goal)
        yaw = self.configuration.q[self._base_qpos[2]]
        vx, vy, omega = v[self._base_dof]
        forward = vx * np.cos(yaw) + vy * np.sin(yaw)
        return clip_action(make_action(forward, omega, v[self._arm_dof], goal.gripper))

    def _ee(self, goal: GoalSet) -> mink.FrameTask:
        _, current = self.ee_pose()
        rotation = current if goal.ee_orientation is None else goal.ee_orientation
        self.ee_task.set_orientation_cost(0.0 if goal.ee_orientation is None else self.params.orientation_cost)
        self.ee_task.set_target(mink.SE3.from_rotation_and_translation(mink.SO3(np.asarray(rotation, float)),
                                                                       np.asarray(goal.ee_position, float)))
        return self.ee_task

    def _posture(self, goal: GoalSet) -> mink.PostureTask:
        fixed = ~np.isnan(goal.joints)
        arm = self.arm
        target_arm = np.where(ARM_CONTINUOUS, arm + wrap(goal.joints - arm), goal.joints)   # the short way round
        target = self.configuration.q.copy()
        target[self._arm_qpos] = np.where(fixed, target_arm, arm)
        weight = self.params.posture_cost_with_ee if goal.ee_position is not None else self.params.posture_cost
        cost = np.zeros(self.model.nv)
        cost[self._arm_dof] = np.where(fixed, weight, 0.0)
        self.posture_task.set_cost(cost)
        self.posture_task.set_target(target)
        return self.posture_task

    def _base(self, goal: GoalSet) -> mink.FrameTask:
        x, y, yaw = self.base_pose
        goal_xy = np.array([x, y]) if goal.base_position is None else np.asarray(goal.base_position, float)
        distance = float(np.hypot(*(goal_xy - [x, y])))
        if self._facing and distance <= self.params.face_radius:
            self._facing = False
        elif not self._facing and distance > self.params.refacing_radius:
            self._facing = True
        if self._facing and distance > self.params.face_radius:
            heading = float(np.arctan2(goal_xy[1] - y, goal_xy[0] - x))
            if distance < self.params.reverse_radius and abs(wrap(heading - yaw)) > np.pi / 2:
                heading = float(wrap(heading + np.pi))      # a short way back: reverse, do not turn round
        else:
            heading = yaw if goal.base_heading is None else goal.base_heading
        # turn first, then drive: no forward pull while the base faces far off the way to its goal
        aligned = not self._facing or abs(wrap(heading - yaw)) <= self.params.drive_angle
        self.base_task.set_position_cost([self.params.base_position_cost * aligned] * 2 + [0.0])
        rotation = quat.from_axis_angle(np.array([0.0, 0.0, 1.0]), heading)
        self.base_task.set_target(mink.SE3.from_rotation_and_translation(mink.SO3(rotation),
                                                                         np.array([goal_xy[0], goal_xy[1], 0.0])))
        return self.base_task
