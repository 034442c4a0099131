"""Whole-body HAIF declared into a graph: the arm model on top of the differential-drive base.

`declare_whole_body(graph, level, prefix, chain, geometry, ...)` adds, on level `level` (created
here, under `parent`), with every name prefixed by `prefix` so that two controllers fit in one graph:
- base: wheels (2, order 2), pose (3, order 2, heading wrapped), wheel action (2); factors
  pose ~ N(g_base(wheels; sensed pose, sensed wheels), 1/pi_base) (gradient to the wheels weighted
  by kappa_base), wheel proprioception, the wheels' rest prior, the base goal;
- arm root: a pose belief predicted by the base, root ~ N(g_root(g_base(wheels)), 1/pi_root), its
  gradient to the wheels weighted by kappa_arm (an ee goal beyond reach moves the wheels);
- the arm (models.haif.arm) from that root, its obstacle repulsors and port;
- the goal-set target (models.haif.goal_target) and the events (models.haif.events).
Ports (`WholeBodyPorts`): `<prefix>.joints` (joint angles, velocities), `<prefix>.wheels` (wheel
angles; velocity by differencing in the sensor), `<prefix>.base_pose`, `<prefix>.is_holding`,
`<prefix>.obstacles` (an ObstacleQuery). Nothing is read from the world any other way. The action
variables (`WholeBodyHandles.actions`): the arm's joint velocities, the wheel velocities and the
goal set's gripper command; models.binding.ActionReader turns them into the 10-D action.
It builds no scheduler: whoever owns the graph ticks it.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from fg_engine import Gaussian, Graph
from fg_engine.continuous import Action, AngleBelief, Clamp, Clamped, Composite, DynamicsFactor, Proprioception, Rest
from fg_engine.errors import ModelError
from models.binding import ActionVariables, SensorPort
from models.goals import GoalSet
from models.haif.arm import DEFAULT_MAX_VELOCITY, ArmModel, ArmParams, build_arm
from models.haif.base import BasePoseFactor, BaseToRoot, DiffDrive, HeadingGoal
from models.haif.beliefs import PoseFactor
from models.haif.events import EventModalities, EventParams, GoalProgress, SensedState, declare_events, holding_flag
from models.haif.fast_kinematics import EEPose
from models.haif.goal_target import GoalTarget
from models.haif.schedule import FlowParams
from models.haif.velocity_box import JointVelocityBox
from models.kinematics import KinematicChain


@dataclass(frozen=True)
class BaseGeometry:
    """The robot's numbers: wheel radius and separation (m), the arm root's pose in the base frame."""

    wheel_radius: float
    wheel_separation: float
    root_offset_pos: tuple = (0.0, 0.0, 0.0)
    root_offset_quat: tuple = (1.0, 0.0, 0.0, 0.0)

    def __post_init__(self):
        if not (self.wheel_radius > 0 and self.wheel_separation > 0):
            raise ModelError(f"BaseGeometry: wheel radius and separation must be > 0, got "
                             f"{self.wheel_radius}, {self.wheel_separation}")
        if np.shape(self.root_offset_pos) != (3,) or np.shape(self.root_offset_quat) != (4,):
            raise ModelError("BaseGeometry: root_offset_pos needs 3 numbers and root_offset_quat 4")
        if abs(np.linalg.norm(self.root_offset_quat) - 1.0) > 1e-6:
            raise ModelError(f"BaseGeometry: root_offset_quat must be a unit quaternion, got {self.root_offset_quat}")


@dataclass(frozen=True)
class BaseParams:
    """Precisions and weights of the base and of the coupling; the action's bounds."""

    base_precision: float = 100.0                  # pi_e of the base pose prediction
    root_precision: float = 100.0                  # pi_e of the arm root prediction
    kappa_base: float = 1.0
    kappa_arm: float = 1.0
    position_precision: float = 0.01               # wheel proprioception (rad^-2: soft, so the base takes its share)
    velocity_precision: float = 3.3e-5
    base_dynamics_precision: float = 1.0
    wheel_dynamics_precision: float = 1.0          # wheel velocity belief expected at rest unless pulled
    max_speed: float = 1.0                         # m/s, the bound on |V| (as wheel speed)


@dataclass(frozen=True)
class WholeBodyPorts:
    joints: str
    wheels: str
    base_pose: str
    is_holding: str
    obstacles: str


@dataclass(eq=False)
class WholeBodyHandles:
    """What a whole-body declaration put in the graph, by role."""

    level: str
    prefix: str
    ports: WholeBodyPorts
    goal: GoalTarget
    actions: ActionVariables
    events: EventModalities
    geometry: BaseGeometry
    arm: ArmModel
    wheels: Gaussian
    pose: AngleBelief
    wheel_action: Action
    gripper: Clamped
    sensed_base_pose: Clamped
    sensed_wheels: Clamped
    base_proprioception: Proprioception
    to_root: BaseToRoot
    ee_pose: EEPose

    def write_goal(self, goal: GoalSet) -> bool:
        """Shorthand for `goal.write(goal)` (True when it is a new goal)."""
        return self.goal.write(goal)

    def sensors(self) -> list[SensorPort]:
        """The observation dict's keys (DESIGN.md section 9) bound to this controller's ports
        (obstacles come from an ObstacleFeed, not from the dict)."""
        ports = self.ports
        return [SensorPort(("joint", "joint_vel"), ports.joints), SensorPort("wheel_pos", ports.wheels),
                SensorPort("base_pose", ports.base_pose), SensorPort("is_holding", ports.is_holding)]

    def reset(self, observation: Mapping[str, np.ndarray]) -> None:
        """Beliefs at rest at the observed state (keys `joint`, `wheel_pos`, `base_pose`), no goal,
        events re-armed, the wheel sensor's differencing restarted: an episode's start."""
        angles = np.asarray(observation["joint"], float)
        wheels = np.asarray(observation["wheel_pos"], float)
        pose = np.asarray(observation["base_pose"], float)
        self.sensed_base_pose.mean[0], self.sensed_wheels.mean[0] = pose, wheels
        self.arm.reset(angles, self.to_root(pose))
        for belief, value in ((self.wheels, wheels), (self.pose, pose)):
            belief.mean[:] = 0.0
            belief.mean[0] = value
        self.wheel_action.mean[:] = 0.0
        self.base_proprioception.forget()
        self.goal.write(GoalSet())
        for listener in self.goal.listeners:
            listener.reset()

    def ee_position(self, arm_angles: np.ndarray, base_pose: np.ndarray) -> np.ndarray:
        """The model's own forward kinematics of the ee point (base pose (3,) + arm angles (n,))."""
        return self.arm.predicted_poses(np.asarray(arm_angles, float), self.to_root(np.asarray(base_pose, float)))[-1][:3]

    def sensed_state(self, ee: bool = True) -> SensedState | None:
        """The state this tick's readings imply (None before the first joint reading); ee: whether
        to compute the ee pose (forward kinematics) too."""
        sensed = self.arm.proprioception.sensed
        if sensed is None:
            return None
        n = self.arm.chain.n_joints
        pose = self.sensed_base_pose.mean[0].copy()
        if not ee:
            return SensedState(None, None, sensed[:n].copy(), pose)
        pose_ee = self.ee_pose.on_base(sensed[:n], pose, self.to_root.offset_pos, self.to_root.offset_quat)
        return SensedState(pose_ee[:3], pose_ee[3:], sensed[:n].copy(), pose)


def declare_whole_body(graph: Graph, level: str, prefix: str, chain: KinematicChain, geometry: BaseGeometry, *,
                       arm: ArmParams = ArmParams(ee_max_speed=0.3), base: BaseParams = BaseParams(),
                       flow: FlowParams = FlowParams(), events: EventParams = EventParams(),
                       parent: str | None = None, dt: float = 1.0 / 30.0) -> WholeBodyHandles:
    """Declare the whole-body controller on a new level `level` (under `parent`) of `graph`."""
    g = graph
    if flow.obstacle_range < arm.obstacle_gamma:
        raise ModelError(f"controller {prefix!r}: FlowParams.obstacle_range {flow.obstacle_range} is below the "
                         f"repulsors' range ArmParams.obstacle_gamma {arm.obstacle_gamma}")
    lv = g.add_level(level, parent=parent)
    speed = np.where(np.isfinite(chain.max_velocity), chain.max_velocity, DEFAULT_MAX_VELOCITY)
    box = JointVelocityBox(chain, speed, flow.limit_margin, dt)
    arm_model = build_arm(g, chain, level, arm, prefix=f"{prefix}.arm", dt=dt, observe_root=False, action_box=box)
    add_v, add_f = g.add_variable, g.add_factor
    wheels = add_v(Gaussian(f"{prefix}.wheels", dim=2, order=2, level=level))
    pose = add_v(AngleBelief(f"{prefix}.base_pose", dim=3, order=2, level=level, periodic=np.array([False, False, True])))
    wheel_speed = base.max_speed / geometry.wheel_radius
    wheel_action = add_v(Action(f"{prefix}.wheel_action", dim=2, level=level,
                                low=np.full(2, -wheel_speed), high=np.full(2, wheel_speed)))
    sensed_pose = add_v(Clamped(f"{prefix}.sensed_base_pose", dim=3, order=1, level=level))
    sensed_wheels = add_v(Clamped(f"{prefix}.sensed_wheels", dim=2, order=1, level=level))
    gripper = add_v(Clamped(f"{prefix}.gripper", dim=1, order=1, level=level))
    ports = WholeBodyPorts(arm_model.joints_port, f"{prefix}.wheels", f"{prefix}.base_pose", f"{prefix}.is_holding",
                           arm_model.obstacles_port)
    add_f(Clamp(f"{prefix}.base_pose_sensor", ports.base_pose, sensed_pose, level=level))
    add_f(Clamp(f"{prefix}.wheel_sensor", ports.wheels, sensed_wheels, level=level))
    drive = DiffDrive(geometry.wheel_radius, geometry.wheel_separation)
    to_root = BaseToRoot(np.array(geometry.root_offset_pos), np.array(geometry.root_offset_quat))
    drive_inputs = (wheels, sensed_pose, sensed_wheels)
    add_f(BasePoseFactor(f"{prefix}.g_base", pose, drive_inputs, drive, base.base_precision, level=level,
                         weights=[base.kappa_base, 0.0, 0.0]))
    add_f(PoseFactor(f"{prefix}.g_root", arm_model.root, drive_inputs, Composite(to_root, drive), base.root_precision,
                     level=level, weights=[base.kappa_arm, 0.0, 0.0]))
    proprioception = add_f(Proprioception(
        f"{prefix}.wheel_proprioception", ports.wheels, (wheels,), wheel_action,
        position_precision=base.position_precision, velocity_precision=base.velocity_precision, dt=dt,
        sync_action=True, differenced=True, level=level))
    add_f(DynamicsFactor(f"{prefix}.wheel_dynamics", wheels, [(Rest(2), ())], base.wheel_dynamics_precision, level=level))
    base_goal = HeadingGoal()
    base_goal.anchor = sensed_pose
    add_f(DynamicsFactor(f"{prefix}.base_dynamics", pose, [(base_goal, ())], base.base_dynamics_precision, level=level))
    flow.install(lv, arm_model.obstacle_port, arm_model.segment_points, drive=drive, to_root=to_root)
    target = GoalTarget(arm_model.ee_goal, arm_model.joint_goals, base_goal, gripper, arm_model.ee)
    holding, _ = holding_flag(g, level, prefix)
    actions = ActionVariables(arm=arm_model.action.name, base=wheel_action.name, base_form="wheels",
                              gripper=gripper.name)
    handles = WholeBodyHandles(level, prefix, ports, target, actions, EventModalities.for_prefix(prefix), geometry,
                               arm_model, wheels, pose, wheel_action, gripper, sensed_pose, sensed_wheels,
                               proprioception, to_root, EEPose(chain, base=True))
    lv.kernels += [box.kernel, handles.ee_pose.kernel]
    datum = lambda: (arm_model.proprioception.data_count, sensed_pose.mean[0].tobytes())   # noqa: E731
    progress = GoalProgress(target, datum, handles.sensed_state, events)
    declare_events(g, level, prefix, target, progress, holding, events)
    return handles
