"""Reach random targets with the HAIF arm controller on any MJCF arm.

1. Load the MJCF, find the hinge chain from --root (default: the world) to the body or site --ee.
2. Declare the HAIF arm (models.haif.fixed_arm.declare_arm) from that KinematicChain, in a graph
   of its own with its own scheduler (models.haif.standalone).
3. For each of --targets targets: the target is the position of --ee at a random joint
   configuration inside the limits (+-pi for unlimited joints); the controller only gets the position.
4. From the home configuration (qpos0 clipped into the limits), run at most 300 control steps at
   30 Hz: the target is the controller's goal set; each step feeds {"joint", "joint_vel"} to its
   ports and reads the joint velocities from its action variables, clipped to the chain's
   max_velocity (2 rad/s where unknown), integrated into qpos (no clipping of qpos), then
   `mj_forward` refreshes the model.
   Success: the ee point within 0.01 m of the target.

    python examples/reach.py --mjcf arm.xml --ee tip [--root base] [--targets 50] [--seed 0] [--json]
"""
from __future__ import annotations

import argparse
import json
import sys

import robots  # noqa: F401  (chooses the GL backend before mujoco is imported)
import mujoco
import numpy as np

from models.goals import GoalSet
from models.haif.arm import DEFAULT_MAX_VELOCITY, ArmParams
from models.haif.standalone import Standalone, standalone_arm
from robots.chain import extract_chain

DT = 1.0 / 30.0
MAX_STEPS = 300
TOLERANCE = 0.01


class KinematicArm:
    """The arm of `model` driven kinematically: qpos += qdot dt, then mj_forward."""

    def __init__(self, model: mujoco.MjModel, ee: str, chain) -> None:
        self.model, self.data = model, mujoco.MjData(model)
        joints = [model.joint(name).id for name in chain.names]
        self.qpos_ids = model.jnt_qposadr[joints]
        self.site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, ee)
        self.body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, ee)

    def set(self, q: np.ndarray) -> None:
        self.data.qpos[self.qpos_ids] = q
        mujoco.mj_forward(self.model, self.data)

    @property
    def q(self) -> np.ndarray:
        return self.data.qpos[self.qpos_ids].copy()

    def ee(self) -> np.ndarray:
        return (self.data.site_xpos[self.site] if self.site >= 0 else self.data.xpos[self.body]).copy()


def ideal_actuator_controller(chain) -> Standalone:
    """The HAIF arm for joints that follow their velocity command exactly (this script's kinematic
    arm): a low velocity precision, i.e. a stiff position channel in the action's free energy."""
    return standalone_arm(chain, arm=ArmParams(velocity_precision=1e-4))


def limit_violation(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> float:
    return float(np.max(np.maximum(np.maximum(lower - q, q - upper), 0.0)))


def run(mjcf: str, ee: str, root: str | None = None, targets: int = 50, seed: int = 0,
        controller_factory=ideal_actuator_controller) -> dict:
    model = mujoco.MjModel.from_xml_path(mjcf)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    chain = extract_chain(model, ee, root=root, data=data)
    arm = KinematicArm(model, ee, chain)
    lower = np.where(np.isfinite(chain.lower), chain.lower, -np.pi)
    upper = np.where(np.isfinite(chain.upper), chain.upper, np.pi)
    vmax = np.where(np.isfinite(chain.max_velocity), chain.max_velocity, DEFAULT_MAX_VELOCITY)
    home = np.clip(model.qpos0[arm.qpos_ids], lower, upper)
    rng = np.random.default_rng(seed)
    controller = controller_factory(chain)
    errors, steps, violation = [], [], 0.0
    for _ in range(targets):
        arm.set(rng.uniform(lower, upper))
        target = arm.ee()
        arm.set(home)
        controller.reset({"joint": home})
        controller.write_goal(GoalSet(ee_position=target))
        velocity = np.zeros(chain.n_joints)
        error, used = float(np.linalg.norm(arm.ee() - target)), 0
        while error >= TOLERANCE and used < MAX_STEPS:
            controller.step({"joint": arm.q, "joint_vel": velocity})
            command = np.clip(controller.arm_command(), -vmax, vmax)
            arm.set(arm.q + command * DT)
            velocity = command
            used += 1
            error = float(np.linalg.norm(arm.ee() - target))
            violation = max(violation, limit_violation(arm.q, chain.lower, chain.upper))
        errors.append(error)
        steps.append(used)
    errors = np.array(errors)
    return {"targets": targets, "success_rate": float(np.mean(errors < TOLERANCE)), "mean_err_m": float(errors.mean()),
            "max_err_m": float(errors.max()), "mean_steps": float(np.mean(steps)),
            "max_limit_violation_rad": violation}


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--mjcf", required=True)
    parser.add_argument("--ee", required=True, help="body or site name of the end-effector point")
    parser.add_argument("--root", default=None, help="root body of the chain (default: the world)")
    parser.add_argument("--targets", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    result = run(args.mjcf, args.ee, args.root, args.targets, args.seed)
    if args.json:
        print(json.dumps(result))
    else:
        for key, value in result.items():
            print(f"{key:>24}: {value}")
    return result


if __name__ == "__main__":
    main(sys.argv[1:])
