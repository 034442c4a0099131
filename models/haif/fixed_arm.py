"""The fixed-base arm declared into a graph: models.haif.arm with a clamped, sensed root.

`declare_arm(graph, level, prefix, chain, ...)` adds level `level` (under `parent`) with the arm,
its goal-set target, events and obstacle port, every name prefixed by `prefix`. Ports
(`ArmPorts`): `<prefix>.joints` (angles, velocities), `<prefix>.root_pose` (7: position and
w-x-y-z quaternion; clamped to the chain's root pose at declaration until fed), `<prefix>.is_holding`,
`<prefix>.obstacles`. Action variables: the joint velocities and the goal set's gripper command.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from fg_engine import Graph
from fg_engine.continuous import Clamped
from fg_engine.errors import ModelError
from models.binding import ActionVariables, SensorPort
from models.goals import GoalSet
from models.haif.arm import DEFAULT_MAX_VELOCITY, ArmModel, ArmParams, build_arm
from models.haif.events import EventModalities, EventParams, GoalProgress, SensedState, declare_events, holding_flag
from models.haif.fast_kinematics import EEPose
from models.haif.goal_target import GoalTarget
from models.haif.schedule import FlowParams
from models.haif.velocity_box import JointVelocityBox
from models.kinematics import KinematicChain


@dataclass(frozen=True)
class ArmPorts:
    joints: str
    root_pose: str
    is_holding: str
    obstacles: str


@dataclass(eq=False)
class ArmHandles:
    """What an arm declaration put in the graph, by role."""

    level: str
    prefix: str
    ports: ArmPorts
    goal: GoalTarget
    actions: ActionVariables
    events: EventModalities
    arm: ArmModel
    gripper: Clamped
    ee_pose: EEPose

    def write_goal(self, goal: GoalSet) -> bool:
        return self.goal.write(goal)

    def sensors(self, root_pose: bool = False) -> list[SensorPort]:
        """Observation keys bound to this arm's ports (`root_pose` (7,) only when the root moves)."""
        sensors = [SensorPort(("joint", "joint_vel"), self.ports.joints)]
        return sensors + ([SensorPort("root_pose", self.ports.root_pose)] if root_pose else [])

    def reset(self, observation: Mapping[str, np.ndarray]) -> None:
        """Beliefs at rest at the observed `joint` angles (and `root_pose` (7,) if given), no goal."""
        if "root_pose" in observation:
            self.arm.root.mean[0] = np.asarray(observation["root_pose"], float)
        self.arm.reset(np.asarray(observation["joint"], float), self.arm.root.mean[0].copy())
        self.goal.write(GoalSet())
        for listener in self.goal.listeners:
            listener.reset()

    def ee_position(self, angles: np.ndarray) -> np.ndarray:
        """The model's forward kinematics of the ee point at `angles` from the current root pose."""
        return self.arm.predicted_poses(np.asarray(angles, float), self.arm.root.mean[0].copy())[-1][:3]

    def sensed_state(self, ee: bool = True) -> SensedState | None:
        """The state this tick's readings imply (None before the first joint reading); ee: whether
        to compute the ee pose (forward kinematics) too."""
        sensed = self.arm.proprioception.sensed
        if sensed is None:
            return None
        n = self.arm.chain.n_joints
        if not ee:
            return SensedState(None, None, sensed[:n].copy(), None)
        pose = self.ee_pose(sensed[:n], self.arm.root.mean[0])
        return SensedState(pose[:3], pose[3:], sensed[:n].copy(), None)


def declare_arm(graph: Graph, level: str, prefix: str, chain: KinematicChain, *, arm: ArmParams = ArmParams(),
                flow: FlowParams = FlowParams(), events: EventParams = EventParams(), parent: str | None = None,
                dt: float = 1.0 / 30.0) -> ArmHandles:
    """Declare the fixed-base arm controller on a new level `level` (under `parent`) of `graph`."""
    if flow.obstacle_range < arm.obstacle_gamma:
        raise ModelError(f"controller {prefix!r}: FlowParams.obstacle_range {flow.obstacle_range} is below the "
                         f"repulsors' range ArmParams.obstacle_gamma {arm.obstacle_gamma}")
    lv = graph.add_level(level, parent=parent)
    speed = np.where(np.isfinite(chain.max_velocity), chain.max_velocity, DEFAULT_MAX_VELOCITY)
    box = JointVelocityBox(chain, speed, flow.limit_margin, dt)
    model = build_arm(graph, chain, level, arm, prefix=prefix, dt=dt, observe_root=True, action_box=box)
    model.root.mean[0] = np.concatenate([chain.root_pos, chain.root_quat])
    flow.install(lv, model.obstacle_port, model.segment_points)
    gripper = graph.add_variable(Clamped(f"{prefix}.gripper", dim=1, order=1, level=level))
    target = GoalTarget(model.ee_goal, model.joint_goals, None, gripper, model.ee)
    holding, holding_port = holding_flag(graph, level, prefix)
    ports = ArmPorts(model.joints_port, model.root_port, holding_port, model.obstacles_port)
    handles = ArmHandles(level, prefix, ports, target, ActionVariables(arm=model.action.name, gripper=gripper.name),
                         EventModalities.for_prefix(prefix), model, gripper, EEPose(chain))
    lv.kernels += [box.kernel, handles.ee_pose.kernel]
    datum = lambda: (model.proprioception.data_count, model.root.mean[0].tobytes())        # noqa: E731
    progress = GoalProgress(target, datum, handles.sensed_state, events)
    declare_events(graph, level, prefix, target, progress, holding, events)
    return handles
