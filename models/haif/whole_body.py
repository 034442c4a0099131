"""Whole-body HAIF: the arm model on top of the differential-drive base, in one graph level.

Declared (DESIGN.md section 4, the paper's whole-body model):
- base: wheels (2, order 2), pose (3, order 2, heading wrapped), wheel action (2); factors
  pose ~ N(g_base(wheels), 1/pi_base) (gradient to the wheels weighted by kappa_base), wheel
  proprioception, pose dynamics (base goal).
- arm root: a pose belief predicted by the base, root ~ N(g_root(g_base(wheels)), 1/pi_root),
  its gradient to the wheels weighted by kappa_arm: the arm root's extrinsic error, pulled back
  through d(root)/d(x, y, theta) and d(x, y, theta)/d(phi_R, phi_L), moves the wheels.
- the arm (models.haif.arm) from that root.
Wheel velocities become (V, omega) with V = r (dR + dL) / 2, omega = r (dR - dL) / l.
The level runs as one compiled plan (models.haif.compiled) unless it declares obstacles.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fg_engine import Gaussian, Graph, Scheduler
from fg_engine.continuous import Action, AngleBelief, Composite, DynamicsFactor, Proprioception, Rest
from models.haif.events import GripperState
from models.haif.arm import ArmParams, build_arm
from models.haif.base import BasePoseFactor, BaseToRoot, DiffDrive, HeadingGoal
from models.haif.beliefs import PoseFactor
from models.haif.controller import FlowParams, joint_velocity_box
from models.kinematics import KinematicChain
from models.obstacles import ObstacleQuery


@dataclass(frozen=True)
class BaseParams:
    """Wheel geometry, precisions and gains of the base and of the coupling."""

    wheel_radius: float
    wheel_separation: float
    root_offset_pos: tuple = (0.0, 0.0, 0.0)       # arm root in the base frame
    root_offset_quat: tuple = (1.0, 0.0, 0.0, 0.0)
    base_precision: float = 100.0                  # pi_e of the base pose prediction
    root_precision: float = 100.0                  # pi_e of the arm root prediction
    kappa_base: float = 1.0
    kappa_arm: float = 1.0
    position_precision: float = 0.01               # wheel proprioception (rad^-2: soft, so the base takes its share)
    velocity_precision: float = 3.3e-5
    base_dynamics_precision: float = 1.0
    wheel_dynamics_precision: float = 1.0          # wheel velocity belief expected at rest unless pulled
    base_gain: float = 1.0                         # k_a of base goals
    max_speed: float = 1.0                         # m/s, the action's |V| bound
    max_turn: float = 1.5                          # rad/s, |omega|


class WholeBodyController:
    """HAIF for a mobile manipulator: one tick from proprioception to (V, omega, arm velocities).

    graph, parent: declare the level inside an existing graph under level `parent` (as ArmController).
    """

    LEVEL = "haif"

    def __init__(self, chain: KinematicChain, base: BaseParams, arm: ArmParams = ArmParams(),
                 flow: FlowParams = FlowParams(), obstacles: ObstacleQuery | None = None,
                 dt: float = 1.0 / 30.0, *, graph: Graph | None = None, parent: str | None = None) -> None:
        self.chain, self.base_params, self.flow, self.dt = chain, base, flow, dt
        g = self.graph = Graph("haif_whole_body") if graph is None else graph
        level = g.add_level(self.LEVEL, parent=parent)
        self.arm = build_arm(g, chain, self.LEVEL, arm, dt=dt, obstacles=obstacles, observe_root=False)
        self.wheels = g.add_variable(Gaussian("base.wheels", dim=2, order=2, level=self.LEVEL))
        self.pose = g.add_variable(AngleBelief("base.pose", dim=3, order=2, level=self.LEVEL,
                                               periodic=np.array([False, False, True])))
        wheel_speed = base.max_speed / base.wheel_radius
        self.wheel_action = g.add_variable(Action("base.action", dim=2, level=self.LEVEL,
                                                  low=np.full(2, -wheel_speed), high=np.full(2, wheel_speed)))
        self.drive = DiffDrive(base.wheel_radius, base.wheel_separation)
        self.to_root = BaseToRoot(np.array(base.root_offset_pos), np.array(base.root_offset_quat))
        g.add_factor(BasePoseFactor("base.g_e", self.pose, (self.wheels,), self.drive, base.base_precision,
                                    level=self.LEVEL, weights=[base.kappa_base]))
        g.add_factor(PoseFactor("base.g_root", self.arm.root, (self.wheels,), Composite(self.to_root, self.drive),
                                base.root_precision, level=self.LEVEL, weights=[base.kappa_arm]))
        self.base_proprioception = g.add_factor(Proprioception(
            "base.proprioception", "base.wheels", (self.wheels,), self.wheel_action,
            position_precision=base.position_precision, velocity_precision=base.velocity_precision, dt=dt,
            sync_action=True, level=self.LEVEL))
        g.add_factor(DynamicsFactor("base.wheel_dynamics", self.wheels, [(Rest(2), ())], base.wheel_dynamics_precision,
                                    level=self.LEVEL))
        self.base_goal = HeadingGoal()
        g.add_factor(DynamicsFactor("base.dynamics", self.pose, [(self.base_goal, ())], base.base_dynamics_precision,
                                    level=self.LEVEL))
        arm_order = [v for pair in zip(self.arm.thetas, self.arm.links) for v in pair]
        order = [self.pose, self.wheels, self.arm.root] + arm_order + [self.arm.ee]
        flow.install(level, order, obstacles, drive=self.drive, to_root=self.to_root)
        self.gripper = GripperState()
        self._sensed: tuple[np.ndarray, np.ndarray] | None = None     # (arm angles, base pose) of the last tick
        self.events: list = []                          # events emitted by the last tick
        self.scheduler = Scheduler(g, record_free_energy=False)
        self._arm_speed = self.arm.action.high.copy()
        self.waypoints: list[np.ndarray] = []
        self.active_waypoint = 0

    # --- goals -------------------------------------------------------------------------------
    def set_ee_goal(self, position: np.ndarray | None, gain: float | None = None) -> None:
        goal = self.arm.ee_goal
        goal.gain = 0.0 if position is None else (self.flow.ee_gain if gain is None else float(gain))
        if position is not None:
            goal.setpoint[:3] = np.asarray(position, float)

    def set_joint_goal(self, angles: np.ndarray | None, gain: float | None = None) -> None:
        for j, goal in enumerate(self.arm.joint_goals):
            goal.gain = 0.0 if angles is None else (self.flow.joint_gain if gain is None else float(gain))
            if angles is not None:
                goal.setpoint[0] = float(angles[j])

    def set_base_goal(self, x: float | None, y: float = 0.0, heading: float | None = None,
                      gain: float | None = None) -> None:
        """Base position goal; heading None faces the goal (updated every tick). x None clears it."""
        goal = self.base_goal
        goal.gain = 0.0 if x is None else (self.base_params.base_gain if gain is None else float(gain))
        if x is not None:
            goal.setpoint[:] = [x, y, 0.0 if heading is None else heading]
            goal.face_goal = heading is None

    def set_waypoints(self, waypoints, radius: float = 0.3, heading: float | None = None) -> None:
        """Move goal: drive through `waypoints` (k, 2), facing each; the active one advances once the
        base is within `radius` of it; `heading` (if given) is the final orientation. Pair it with
        set_joint_goal(travel configuration) so the arm holds while the base drives."""
        self.waypoints = [np.asarray(p, float) for p in waypoints]
        self.waypoint_radius, self.final_heading, self.active_waypoint = float(radius), heading, 0
        self._aim_waypoint()

    def _aim_waypoint(self) -> None:
        point = self.waypoints[self.active_waypoint]
        last = self.active_waypoint == len(self.waypoints) - 1
        self.set_base_goal(point[0], point[1], self.final_heading if last else None)

    def _advance_waypoint(self, base_pose: np.ndarray) -> None:
        if not self.waypoints or self.active_waypoint == len(self.waypoints) - 1:
            return
        if np.linalg.norm(base_pose[:2] - self.waypoints[self.active_waypoint]) < self.waypoint_radius:
            self.active_waypoint += 1
            self._aim_waypoint()

    # --- ticks -------------------------------------------------------------------------------
    def reset(self, arm_angles: np.ndarray, wheels: np.ndarray, base_pose: np.ndarray) -> None:
        self.drive.set_previous(base_pose, wheels)
        root = self.to_root(np.asarray(base_pose, float))
        self.arm.reset(np.asarray(arm_angles, float), root)
        self.wheels.mean[:] = 0.0
        self.wheels.mean[0] = wheels
        self.pose.mean[:] = 0.0
        self.pose.mean[0] = base_pose
        self.wheel_action.mean[:] = 0.0
        self._last_wheels = np.asarray(wheels, float).copy()

    def step(self, arm_angles, arm_velocities, wheels, base_pose) -> tuple[float, float, np.ndarray]:
        """One tick from the sensed state; returns (V m/s, omega rad/s, arm joint velocities (n,))."""
        wheels = np.asarray(wheels, float)
        wheel_velocity = (wheels - self._last_wheels) / self.dt
        self._last_wheels = wheels.copy()
        base_pose = np.asarray(base_pose, float)
        self._advance_waypoint(base_pose)
        self.drive.set_previous(base_pose, wheels)
        arm_angles = np.asarray(arm_angles, float)
        self._sensed = (arm_angles, base_pose)
        self.arm.action.low, self.arm.action.high = joint_velocity_box(
            self.chain, arm_angles, self._arm_speed, self.flow.limit_margin, self.dt)
        self.graph.observe(self.arm.joints_port, (arm_angles, arm_velocities))
        self.graph.observe("base.wheels", (wheels, wheel_velocity))
        self.events = self.scheduler.step()
        right, left = self.wheel_action.value
        p = self.base_params
        forward = p.wheel_radius * (right + left) / 2.0
        turn = p.wheel_radius * (right - left) / p.wheel_separation
        return (float(np.clip(forward, -p.max_speed, p.max_speed)), float(np.clip(turn, -p.max_turn, p.max_turn)),
                self.arm.action.value.copy())

    @property
    def sensed_ee(self) -> np.ndarray | None:
        """The ee point at the last sensed state, computed on demand (forward kinematics costs most of a tick)."""
        return None if self._sensed is None else self.ee_position(*self._sensed)

    def ee_position(self, arm_angles: np.ndarray, base_pose: np.ndarray) -> np.ndarray:
        """The model's own forward kinematics of the ee point (base pose + arm angles)."""
        root = self.to_root(np.asarray(base_pose, float))
        return self.arm.predicted_poses(np.asarray(arm_angles, float), root)[-1][:3]
