"""The arm generative model, declared on an fg_engine graph from any KinematicChain.

Per joint j (DESIGN.md section 4): intrinsic belief theta_j (AngleBelief, (2, 1): angle and
its velocity) and extrinsic belief link_j (PoseBelief, (2, 7)); the factor
link_j ~ N(g_e(theta_j, link_{j-1}), 1/pi_e) with link_{-1} the arm root; the end-effector
point ee ~ N(g_ee(link_{n-1}), 1/pi_e). Dynamics: theta_j' ~ N(joint goal + limit repulsor),
ee' ~ N(ee goal + obstacle repulsors), link_j' ~ N(obstacle repulsors); the repulsors ask the
obstacle port `<prefix>.obstacles` (models.haif.obstacle_force.ObstaclePort), so they exist
from the start and are zero while nothing is near. Sensors: the proprioceptive factor on port
`<prefix>.joints` (joint angles and velocities, and the action: joint velocity commands, whose
box the sensed angles narrow each tick). The root is either clamped to its sensed pose (fixed
base: port `<prefix>.root_pose`) or a belief predicted by the base (models.haif.whole_body).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fg_engine import Graph
from fg_engine.continuous import (Action, AngleBelief, Attractor, Clamp, Clamped, DynamicsFactor, LimitRepulsor,
                                  Proprioception)
from models.haif.beliefs import PoseBelief, PoseFactor
from models.haif.kinematic_functions import FixedOffset, OffsetJoint
from models.haif.obstacle_force import ObstaclePort, SegmentRepulsor
from models.kinematics import KinematicChain

DEFAULT_MAX_VELOCITY = 2.0      # rad/s where the chain does not know its joint's limit


@dataclass(frozen=True)
class ArmParams:
    """Precisions (pi), gains (k) and thresholds (gamma) of the arm model."""

    kinematic_precision: float = 100.0      # pi_e of every g_e factor
    position_precision: float = 1.0         # pi_p on joint angles
    velocity_precision: float = 1e-2        # pi_p on joint velocities (P gain pi_p dt / (pi_p dt^2 + this))
    joint_dynamics_precision: float = 1.0   # pi_mu_i
    ee_dynamics_precision: float = 1.0      # pi_mu_e of the end-effector
    link_dynamics_precision: float = 1.0    # pi_mu_e of the links (obstacle repulsion)
    limit_gain: float = 0.002               # k_r,theta
    limit_gamma: float = 0.12               # gamma_theta (rad)
    obstacle_gain: float = 2e-4             # k_r,obst
    obstacle_gamma: float = 0.12            # gamma_obst (m)
    ee_max_speed: float = np.inf            # saturation of the end-effector pull (m/s)


@dataclass(eq=False)
class ArmModel:
    """Handles on the arm's variables, factors and forces (all of them live in `graph`)."""

    chain: KinematicChain
    prefix: str
    level: str
    root: PoseBelief | Clamped
    thetas: list[AngleBelief]
    links: list[PoseBelief]
    ee: PoseBelief
    action: Action
    proprioception: Proprioception
    joint_goals: list[Attractor]
    ee_goal: Attractor
    obstacle_port: ObstaclePort
    kinematics: list = field(default_factory=list)       # the g_e functions, root to ee

    @property
    def joints_port(self) -> str:
        return f"{self.prefix}.joints"

    @property
    def root_port(self) -> str:
        return f"{self.prefix}.root_pose"

    @property
    def obstacles_port(self) -> str:
        return self.obstacle_port.port

    @property
    def segment_points(self) -> list:
        """The pose beliefs whose consecutive positions span the arm's segments (links, then ee)."""
        return self.links + [self.ee]

    def angles(self) -> np.ndarray:
        return np.array([t.mean[0, 0] for t in self.thetas])

    def predicted_poses(self, angles: np.ndarray, root_pose: np.ndarray) -> list[np.ndarray]:
        """Poses (7,) of every link and of the ee, by composing the g_e functions."""
        poses, prev = [], np.asarray(root_pose, float)
        for j, g in enumerate(self.kinematics[:-1]):
            prev = g(np.array([angles[j]]), prev)
            poses.append(prev)
        poses.append(self.kinematics[-1](prev))
        return poses

    def reset(self, angles: np.ndarray, root_pose: np.ndarray) -> None:
        """Beliefs at rest at the sensed configuration (velocities zero)."""
        self.root.mean[:] = 0.0
        self.root.mean[0] = root_pose
        for theta, angle in zip(self.thetas, angles):
            theta.mean[:] = 0.0
            theta.mean[0, 0] = angle
        for belief, pose in zip(self.links + [self.ee], self.predicted_poses(angles, root_pose)):
            belief.mean[:] = 0.0
            belief.mean[0] = pose
        self.action.mean[:] = 0.0


def build_arm(graph: Graph, chain: KinematicChain, level: str, params: ArmParams = ArmParams(), *,
              prefix: str = "arm", dt: float = 1.0 / 30.0, observe_root: bool = True,
              action_box=None) -> ArmModel:
    """Declare the arm on `level` of `graph` and return its handles.

    dt: the control period (the action's sensitivity, velocity control). observe_root: add the
    root-pose sensor (fixed base); the whole-body model instead predicts the root from the base.
    action_box: (sensed angles (n,), low (n,), high (n,)) -> None, writes the action's bounds for the
    tick (Proprioception; e.g. `models.haif.velocity_box.JointVelocityBox`).
    """
    n = chain.n_joints
    add_v, add_f = graph.add_variable, graph.add_factor
    root = add_v(Clamped(f"{prefix}.root", dim=7, order=2, level=level) if observe_root
                 else PoseBelief(f"{prefix}.root", level=level))
    limited = np.isfinite(chain.lower) | np.isfinite(chain.upper)
    thetas = [add_v(AngleBelief(f"{prefix}.theta{j}", dim=1, order=2, level=level,
                                periodic=np.array([not limited[j]]))) for j in range(n)]
    links = [add_v(PoseBelief(f"{prefix}.link{j}", level=level)) for j in range(n)]
    ee = add_v(PoseBelief(f"{prefix}.ee", level=level))
    vmax = np.where(np.isfinite(chain.max_velocity), chain.max_velocity, DEFAULT_MAX_VELOCITY)
    action = add_v(Action(f"{prefix}.action", dim=n, level=level, low=-vmax, high=vmax))

    kinematics: list = []
    prev = root
    for j in range(n):
        g = OffsetJoint(chain.offset_pos[j], chain.offset_quat[j], chain.axis[j])
        add_f(PoseFactor(f"{prefix}.g_e{j}", links[j], (thetas[j], prev), g, params.kinematic_precision, level=level))
        kinematics.append(g)
        prev = links[j]
    g_ee = FixedOffset(chain.ee_pos, chain.ee_quat)
    add_f(PoseFactor(f"{prefix}.g_ee", ee, (links[-1],), g_ee, params.kinematic_precision, level=level))
    kinematics.append(g_ee)
    if observe_root:
        add_f(Clamp(f"{prefix}.root_sensor", f"{prefix}.root_pose", root, level=level))
    proprioception = add_f(Proprioception(
        f"{prefix}.proprioception", f"{prefix}.joints", thetas, action, position_precision=params.position_precision,
        velocity_precision=params.velocity_precision, dt=dt, periodic=~limited, sync_action=True, action_box=action_box,
        level=level))

    joint_goals = []
    for j in range(n):
        goal = Attractor(1, 0.0)
        limits = LimitRepulsor(chain.lower[j:j + 1], chain.upper[j:j + 1], params.limit_gain, params.limit_gamma)
        add_f(DynamicsFactor(f"{prefix}.joint_dynamics{j}", thetas[j], [(goal, ()), (limits, ())],
                             params.joint_dynamics_precision, level=level))
        joint_goals.append(goal)

    # The goal target (models.haif.goal_target) sets its gain and per-component weights.
    ee_goal = Attractor(7, 0.0, max_speed=params.ee_max_speed)
    ee_goal.weights[:] = 0.0
    port = add_f(ObstaclePort(f"{prefix}.obstacle_sensor", f"{prefix}.obstacles", ee, level=level))
    points = links + [ee]
    segment_forces: list[list] = [[] for _ in points]
    for a in range(len(points) - 1):
        for own, other in ((a, a + 1), (a + 1, a)):
            force = SegmentRepulsor(port, params.obstacle_gain, params.obstacle_gamma)
            segment_forces[own].append((force, (points[other],)))
    for a in range(len(links)):
        add_f(DynamicsFactor(f"{prefix}.link_dynamics{a}", links[a], segment_forces[a],
                             params.link_dynamics_precision, level=level))
    add_f(DynamicsFactor(f"{prefix}.ee_dynamics", ee, [(ee_goal, ())] + segment_forces[-1],
                         params.ee_dynamics_precision, level=level))
    return ArmModel(chain, prefix, level, root, thetas, links, ee, action, proprioception, joint_goals, ee_goal,
                    port, kinematics)
