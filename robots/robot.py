"""FetchRobot: the benchmark's interface to a Fetch inside any MuJoCo scene built with add_fetch.

One control step (30 Hz): clip the 10-D action, write the base and arm servo controls, apply the
gripper command (magic grasp), run 8 physics substeps of 1/240 s in C, roll the wheels by the
base's actual motion, refresh kinematics so observations match the state. All ids and addresses
are looked up once, at construction.
"""
from __future__ import annotations

import math

import mujoco
import numpy as np

from fg_engine.angles import wrap
from models.kinematics import KinematicChain
from robots.action import GRIPPER_INDEX, clip_action
from robots.base_drive import wheel_increments
from robots.cameras import RGBDCameras
from robots.chain import extract_chain
from robots.fetch import (ARM_ACTUATORS, ARM_JOINTS, BASE_ACTUATORS, BASE_JOINTS, GRASP_EQUALITY, SUBSTEPS,
                          TIMESTEP, WHEEL_JOINTS, YAW_HOLD_ACTUATOR, YAW_WINDUP)
from robots.grasp import MagicGrasp


class RobotError(ValueError):
    """A model without the Fetch's named parts, or a bad argument to the robot."""


def _index(addresses) -> slice | np.ndarray:
    """A slice when the addresses are consecutive (cheaper to read and write each step), else them."""
    addresses = np.asarray(addresses, dtype=int)
    if addresses.size and np.array_equal(addresses, np.arange(addresses[0], addresses[0] + addresses.size)):
        return slice(int(addresses[0]), int(addresses[0]) + addresses.size)
    return addresses


def _ids(model: mujoco.MjModel, kind: mujoco.mjtObj, names, what: str) -> np.ndarray:
    ids = []
    for name in names:
        index = mujoco.mj_name2id(model, kind, name)
        if index < 0:
            raise RobotError(f"the model has no {what} named {name!r} (was it built with robots.fetch.add_fetch?)")
        ids.append(index)
    return np.array(ids, dtype=int)


class FetchRobot:
    """The Fetch in `model`/`data`: step(action), observe(), teleports, cameras, arm chain.

    graspable: names of free bodies the magic grasp may attach; handles: sites `handle_<link>`.
    Fault hooks (tasks.faults): perturb_base() -> (2,) added to the executed (V, omega) of each
    step; refuse_grasp(name) -> bool, see robots.grasp.MagicGrasp.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, graspable=(), handles=(), image_size: int = 128,
                 perturb_base=None, refuse_grasp=None):
        if not math.isclose(model.opt.timestep, TIMESTEP, rel_tol=1e-9):
            raise RobotError(f"model timestep is {model.opt.timestep} s; the Fetch runs at {TIMESTEP} s "
                             "(8 substeps per 30 Hz control step); build the scene with add_fetch")
        self.model, self.data = model, data
        base_joints = _ids(model, mujoco.mjtObj.mjOBJ_JOINT, BASE_JOINTS, "joint")
        self._base_qpos = _index(model.jnt_qposadr[base_joints])
        self._base_dof = _index(model.jnt_dofadr[base_joints])
        wheel_joints = _ids(model, mujoco.mjtObj.mjOBJ_JOINT, WHEEL_JOINTS, "joint")
        self._wheel_qpos, self._wheel_dof = _index(model.jnt_qposadr[wheel_joints]), _index(model.jnt_dofadr[wheel_joints])
        self._right_wheel, self._left_wheel = (int(a) for a in model.jnt_qposadr[wheel_joints])
        arm_joints = _ids(model, mujoco.mjtObj.mjOBJ_JOINT, ARM_JOINTS, "joint")
        self._arm_qpos, self._arm_dof = _index(model.jnt_qposadr[arm_joints]), _index(model.jnt_dofadr[arm_joints])
        base_actuators = _ids(model, mujoco.mjtObj.mjOBJ_ACTUATOR, BASE_ACTUATORS, "actuator")
        arm_actuators = _ids(model, mujoco.mjtObj.mjOBJ_ACTUATOR, ARM_ACTUATORS, "actuator")
        self._arm_act = model.actuator_actadr[arm_actuators]
        # an arm servo's torque saturates once its target leads the joint by (effort + kv v) / kp
        # (rad; at the joint's top speed v the damping kv v takes its share)
        kp, kv = model.actuator_gainprm[arm_actuators, 0], -model.actuator_biasprm[arm_actuators, 2]
        top_speed = model.actuator_ctrlrange[arm_actuators, 1]
        self._arm_windup = (model.actuator_forcerange[arm_actuators, 1] + kv * top_speed) / kp
        # ctrl[self._ctrl_ids] = action[:9]: forward, yaw rate, 7 arm velocities (lateral stays 0).
        self._ctrl_ids = np.concatenate([base_actuators[[0, 2]], arm_actuators])
        self._lateral_ctrl = int(base_actuators[1])
        yaw_hold = int(_ids(model, mujoco.mjtObj.mjOBJ_ACTUATOR, [YAW_HOLD_ACTUATOR], "actuator")[0])
        self._yaw_hold_ctrl, self._yaw_hold_act = yaw_hold, int(model.actuator_actadr[yaw_hold])
        self._yaw_qpos = int(model.jnt_qposadr[base_joints[2]])
        self._ee_site = int(_ids(model, mujoco.mjtObj.mjOBJ_SITE, ["ee"], "site")[0])
        # The ee frame's orientation is its body's when the site is not rotated (cheaper to read).
        self._ee_body = int(model.site_bodyid[self._ee_site]) if np.array_equal(model.site_quat[self._ee_site], [1, 0, 0, 0]) else -1
        # Arm joints without limits are the continuous ones, wrapped in observe().
        self._continuous = tuple(int(k) for k in np.flatnonzero(model.jnt_limited[arm_joints] == 0))
        self._grasp = MagicGrasp(model, data, graspable, handles, equality=GRASP_EQUALITY, refuse=refuse_grasp)
        self.perturb_base = perturb_base              # public: an environment may install it after settling
        self._cameras = RGBDCameras(model, data, size=image_size)
        self._control_dt = SUBSTEPS * TIMESTEP
        self._sync_servos()
        mujoco.mj_forward(model, data)
        self._last_base = self._base_pose_tuple()

    # --- state ---------------------------------------------------------------------------------
    def _base_pose_tuple(self) -> tuple[float, float, float]:
        x, y, yaw = self.data.qpos[self._base_qpos].tolist()
        return x, y, yaw

    def _sync_servos(self) -> None:
        """Integrated-velocity servos hold their activation: set it to the current arm angles and yaw."""
        self.data.act[self._arm_act] = self.data.qpos[self._arm_qpos]
        self.data.act[self._yaw_hold_act] = self.data.qpos[self._yaw_qpos]

    @property
    def held(self) -> str | None:
        """Name of the held body (object or handle's link), None when the hand is empty."""
        return self._grasp.held

    # --- teleports -----------------------------------------------------------------------------
    def set_base_pose(self, x: float, y: float, yaw: float) -> None:
        """Teleport the base (privileged, for resets); a held object comes along, a held handle is let go."""
        pose = np.array([x, y, yaw], dtype=float)
        if pose.shape != (3,) or not np.all(np.isfinite(pose)):
            raise RobotError(f"base pose must be three finite numbers, got {(x, y, yaw)}")
        self.data.qpos[self._base_qpos] = pose
        self.data.qvel[self._base_dof] = 0.0
        self.data.act[self._yaw_hold_act] = pose[2]
        self._after_teleport()
        self._last_base = self._base_pose_tuple()

    def set_arm(self, q7) -> None:
        """Teleport the arm to the 7 joint angles `q7` (radians) at rest, servos holding them."""
        q7 = np.asarray(q7, dtype=float)
        if q7.shape != (7,) or not np.all(np.isfinite(q7)):
            raise RobotError(f"arm configuration must be 7 finite angles, got shape {q7.shape}")
        self.data.qpos[self._arm_qpos] = q7
        self.data.qvel[self._arm_dof] = 0.0
        self.data.act[self._arm_act] = q7
        self._after_teleport()

    def _after_teleport(self) -> None:
        mujoco.mj_kinematics(self.model, self.data)
        if self._grasp.holding_object():
            self._grasp.snap_held()
        elif self._grasp.held is not None:
            self._grasp.release()
        mujoco.mj_forward(self.model, self.data)

    # --- control -------------------------------------------------------------------------------
    def step(self, action) -> None:
        """One 30 Hz control step with the (10,) action [V, omega, 7 arm velocities, gripper]."""
        action = clip_action(action)
        data = self.data
        if self.perturb_base is not None:
            action[:2] += self.perturb_base()
        data.ctrl[self._ctrl_ids] = action[:GRIPPER_INDEX]
        data.ctrl[self._lateral_ctrl] = 0.0
        data.ctrl[self._yaw_hold_ctrl] = action[1]
        # Anti-wind-up: the yaw integral stays within YAW_WINDUP of the actual heading (when the base
        # is blocked, it does not store a turn to release later).
        yaw = data.qpos[self._yaw_qpos]
        data.act[self._yaw_hold_act] = yaw + min(max(data.act[self._yaw_hold_act] - yaw, -YAW_WINDUP), YAW_WINDUP)
        # The same for the arm: a joint held back at its torque limit (the base's turn swinging the
        # arm, a push against furniture) must not store the commanded travel and release it as an
        # overshoot; it did, and the shoulder pan settled into a 1.2 rad swing at its top speed
        # while the base drove (SetTable val 1, the drive to the fridge).
        angles = data.qpos[self._arm_qpos]
        data.act[self._arm_act] = angles + np.clip(data.act[self._arm_act] - angles, -self._arm_windup, self._arm_windup)
        self._grasp.command(action[GRIPPER_INDEX])
        mujoco.mj_step(self.model, data, nstep=SUBSTEPS)
        self._roll_wheels()
        mujoco.mj_kinematics(self.model, data)

    def _roll_wheels(self) -> None:
        pose = self._base_pose_tuple()
        right, left = wheel_increments(*self._last_base, *pose)
        qpos = self.data.qpos
        qpos[self._right_wheel] += right
        qpos[self._left_wheel] += left
        self.data.qvel[self._wheel_dof] = 0.0      # the wheels are kinematic: rolled here, not by physics
        self._last_base = pose

    # --- sensors -------------------------------------------------------------------------------
    def observe(self) -> dict:
        """Proprioception (world frame): joint (7, wrapped to (-pi, pi]), joint_vel (7), wheel_pos (2)
        [right, left], base_pose (3) x, y, yaw, ee_pos (3), ee_quat (4) w-x-y-z, is_holding (1,), held."""
        data = self.data
        joint = data.qpos[self._arm_qpos].copy()
        for k in self._continuous:
            angle = joint[k]
            if not -math.pi < angle <= math.pi:
                joint[k] = wrap(angle)
        if self._ee_body >= 0:
            ee_quat = data.xquat[self._ee_body].copy()
        else:
            ee_quat = np.empty(4)
            mujoco.mju_mat2Quat(ee_quat, data.site_xmat[self._ee_site])
        base_pose = data.qpos[self._base_qpos].copy()
        base_pose[2] = wrap(base_pose[2])
        return {
            "joint": joint,
            "joint_vel": data.qvel[self._arm_dof].copy(),
            "wheel_pos": data.qpos[self._wheel_qpos].copy(),
            "base_pose": base_pose,
            "ee_pos": data.site_xpos[self._ee_site].copy(),
            "ee_quat": ee_quat,
            "is_holding": np.array([0.0 if self._grasp.held is None else 1.0]),
            "held": self._grasp.held,
        }

    def rgbd(self, camera: str) -> tuple[np.ndarray, np.ndarray]:
        """(rgb uint8 (128, 128, 3), depth float32 (128, 128) metres) from `camera`; renders now."""
        return self._cameras.rgbd(camera)

    def point_cloud(self, camera: str) -> np.ndarray:
        """World-frame coloured points (n, 6) from `camera`'s depth image: xyz, rgb in [0, 1]."""
        return self._cameras.point_cloud(camera)

    def arm_chain(self) -> KinematicChain:
        """The arm's hinge chain from torso_lift_link to the `ee` site, at the current base pose."""
        return extract_chain(self.model, "ee", root="torso_lift_link", data=self.data)

    def close(self) -> None:
        """Free the rendering context (if one was opened)."""
        self._cameras.close()

    def __enter__(self) -> "FetchRobot":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
