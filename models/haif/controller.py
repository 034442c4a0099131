"""The arm controller: one fg_engine graph (the arm model on level "haif") and its scheduler.

One control tick: feed the sensed joints (and root pose) to the observation ports, let the
scheduler run the level (GaussNewtonFlow: `iterations` linearly implicit predictive-coding
steps of size `step`; then ActionFlow on the action; or both fused into one compiled plan,
models.haif.compiled), read the action (joint velocity commands). Before the tick the action's
box is narrowed so that no joint can cross its limit within one control period (the action
variable's admissible set; the limit repulsors keep the beliefs away from the limits).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fg_engine import Gaussian, Graph, Scheduler
from fg_engine.continuous import Action, ActionFlow, GaussNewtonFlow
from models.haif.compiled import CompiledFlow, Done
from models.haif.events import GripperState
from models.haif.arm import ArmModel, ArmParams, build_arm
from models.kinematics import KinematicChain
from models.obstacles import ObstacleQuery


@dataclass(frozen=True)
class FlowParams:
    """Schedule of the level: gradient steps per tick and their size; goal gains."""

    iterations: int = 2
    step: float = 100.0           # h of the implicit flow (large: each step lands near the flow's fixed point)
    ee_gain: float = 2.0          # k_a of the end-effector attractor
    joint_gain: float = 1.0       # k_a of joint-configuration attractors
    limit_margin: float = 2e-4    # rad kept between a joint and its limit by the action box
    fused: bool = True            # run the level as one compiled plan (models.haif.compiled) when it lowers
    obstacle_step: float = 1.0    # h when obstacle repulsors are declared: their 1/d^4 curvature makes long steps overshoot

    def install(self, level, order: list, obstacles: ObstacleQuery | None, **plan) -> None:
        """Set `level`'s rules: the compiled plan over the beliefs in `order` when it lowers (no
        obstacles), else the general implicit flow and action rules. plan: CompiledFlow's extras."""
        if self.fused and obstacles is None:
            level.rules[Gaussian] = CompiledFlow(order, self.step, self.iterations, **plan)
            level.rules[Action] = Done()
        else:
            step = self.step if obstacles is None else self.obstacle_step
            level.rules[Gaussian] = GaussNewtonFlow(step=step, iterations=self.iterations)
            level.rules[Action] = ActionFlow()


def joint_velocity_box(chain: KinematicChain, angles: np.ndarray, speed: np.ndarray, margin: float,
                       dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) joint velocity commands (n,) within +-speed that keep every joint `margin`
    inside its limits after one control period dt (never forcing a joint that is already outside)."""
    low = np.maximum(-speed, np.minimum((chain.lower + margin - angles) / dt, 0.0))
    high = np.minimum(speed, np.maximum((chain.upper - margin - angles) / dt, 0.0))
    return low, high


class ArmController:
    """HAIF on a fixed-base arm. dt: control period (s).

    graph, parent: declare the level inside an existing graph (e.g. one built with fg_engine's
    DSL) under level `parent`, so that the controller's scheduler ticks the levels above it too
    and links from them (models.haif.links) write its goals; by default it gets a graph of its own.
    """

    LEVEL = "haif"

    def __init__(self, chain: KinematicChain, params: ArmParams = ArmParams(), flow: FlowParams = FlowParams(),
                 obstacles: ObstacleQuery | None = None, dt: float = 1.0 / 30.0, *,
                 graph: Graph | None = None, parent: str | None = None) -> None:
        self.chain, self.params, self.flow, self.dt = chain, params, flow, dt
        self.graph = Graph("haif") if graph is None else graph
        level = self.graph.add_level(self.LEVEL, parent=parent)
        self.arm: ArmModel = build_arm(self.graph, chain, self.LEVEL, params, dt=dt, obstacles=obstacles)
        order = [self.arm.root] + [v for pair in zip(self.arm.thetas, self.arm.links) for v in pair] + [self.arm.ee]
        flow.install(level, order, obstacles)
        self.gripper = GripperState()
        self._sensed_angles: np.ndarray | None = None
        self.events: list = []                          # events emitted by the last tick
        self.scheduler = Scheduler(self.graph, record_free_energy=False)
        self._speed = self.arm.action.high.copy()
        self.root_pose = np.concatenate([chain.root_pos, chain.root_quat])

    # --- goals -------------------------------------------------------------------------------
    def set_ee_goal(self, position: np.ndarray | None, gain: float | None = None) -> None:
        """End-effector position goal (3,) in the world; None removes it."""
        goal = self.arm.ee_goal
        if position is None:
            goal.gain = 0.0
            return
        goal.setpoint[:3] = np.asarray(position, float)
        goal.gain = self.flow.ee_gain if gain is None else float(gain)

    def set_joint_goal(self, angles: np.ndarray | None, gain: float | None = None) -> None:
        """Joint-configuration goal (n,); None removes it."""
        for j, goal in enumerate(self.arm.joint_goals):
            if angles is None:
                goal.gain = 0.0
            else:
                goal.setpoint[0] = float(angles[j])
                goal.gain = self.flow.joint_gain if gain is None else float(gain)

    # --- ticks -------------------------------------------------------------------------------
    def reset(self, angles: np.ndarray, root_pose: np.ndarray | None = None) -> None:
        if root_pose is not None:
            self.root_pose = np.asarray(root_pose, float)
        self.arm.reset(np.asarray(angles, float), self.root_pose)

    def _bound_action(self, angles: np.ndarray) -> None:
        self.arm.action.low, self.arm.action.high = joint_velocity_box(
            self.chain, angles, self._speed, self.flow.limit_margin, self.dt)

    def step(self, angles: np.ndarray, velocities: np.ndarray, root_pose: np.ndarray | None = None) -> np.ndarray:
        """One tick from sensed joint angles/velocities (n,); returns joint velocity commands (n,)."""
        angles = np.asarray(angles, float)
        if root_pose is not None:
            self.root_pose = np.asarray(root_pose, float)
        self._bound_action(angles)
        self._sensed_angles = angles
        self.graph.observe(self.arm.joints_port, (angles, velocities))
        self.graph.observe(self.arm.root_port, self.root_pose)
        self.events = self.scheduler.step()
        return self.arm.action.value.copy()

    @property
    def sensed_ee(self) -> np.ndarray | None:
        """The ee point at the last sensed configuration (computed on demand, e.g. by events)."""
        return None if self._sensed_angles is None else self.ee_position(self._sensed_angles)

    def ee_position(self, angles: np.ndarray) -> np.ndarray:
        """Forward kinematics of the ee point at `angles` through the model's own g_e chain."""
        return self.arm.predicted_poses(np.asarray(angles, float), self.root_pose)[-1][:3]

    def ee_error(self, angles: np.ndarray) -> float:
        """Distance from the ee point (at `angles`) to the ee goal, inf without a goal."""
        goal = self.arm.ee_goal
        return float(np.linalg.norm(self.ee_position(angles) - goal.setpoint[:3])) if goal.gain > 0 else np.inf

