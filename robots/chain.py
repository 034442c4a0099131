"""Extract the hinge chain from a root body down to an end-effector body or site of any MjModel."""
from __future__ import annotations

import mujoco
import numpy as np

from models import quaternion as quat
from models.kinematics import ChainError, KinematicChain, compose

_JOINT_TYPE_NAMES = {          # keyed by int: model.jnt_type holds numpy integers, not enum members
    int(mujoco.mjtJoint.mjJNT_FREE): "free",
    int(mujoco.mjtJoint.mjJNT_BALL): "ball",
    int(mujoco.mjtJoint.mjJNT_SLIDE): "slide",
    int(mujoco.mjtJoint.mjJNT_HINGE): "hinge",
}


def _is_velocity_servo(model: mujoco.MjModel, a: int) -> bool:
    """A velocity servo (ctrl is a joint velocity): plain (gain kv, bias -kv qdot) or integrated
    (activation integrates ctrl, position servo to it: gain kp, bias -kp q - kv qdot)."""
    if model.actuator_biastype[a] != mujoco.mjtBias.mjBIAS_AFFINE or model.actuator_gainprm[a, 0] <= 0:
        return False
    gain, bias = model.actuator_gainprm[a], model.actuator_biasprm[a]
    plain = model.actuator_dyntype[a] == mujoco.mjtDyn.mjDYN_NONE and bias[1] == 0 and bias[2] < 0
    integrated = model.actuator_dyntype[a] == mujoco.mjtDyn.mjDYN_INTEGRATOR and bias[1] == -gain[0]
    return bool(plain or integrated)


def _velocity_limits(model: mujoco.MjModel) -> np.ndarray:
    """Per joint: the largest |ctrl| of a limited velocity servo driving it, else inf."""
    limits = np.full(model.njnt, np.inf)
    for a in range(model.nu):
        is_joint = model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
        if is_joint and _is_velocity_servo(model, a) and model.actuator_ctrllimited[a]:
            joint = model.actuator_trnid[a, 0]
            limits[joint] = min(limits[joint], float(np.max(np.abs(model.actuator_ctrlrange[a]))))
    return limits


def _body_path(model: mujoco.MjModel, tip_body: int, root_body: int, tip_name: str, root_name: str) -> list[int]:
    """Bodies strictly below root_body down to tip_body (inclusive), top first."""
    path, body = [], tip_body
    while body != root_body:
        if body == 0:
            raise ChainError(f"body {root_name!r} is not an ancestor of {tip_name!r}")
        path.append(body)
        body = int(model.body_parentid[body])
    return path[::-1]


def extract_chain(model: mujoco.MjModel, ee: str, root: str | None = None,
                  data: mujoco.MjData | None = None) -> KinematicChain:
    """The hinge chain from `root` (a body; default the world) down to `ee` (a site or body name).

    The root's world pose is read from `data` (default: the model at qpos0). A slide, ball or
    free joint on the path raises ChainError naming it.
    """
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, ee)
    tip_body = int(model.site_bodyid[site]) if site >= 0 else mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, ee)
    if tip_body < 0:
        raise ChainError(f"no site or body named {ee!r} in the model")
    root_body = 0 if root is None else mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, root)
    if root_body < 0:
        raise ChainError(f"no body named {root!r} in the model")
    if data is None:
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)

    velocity_limits = _velocity_limits(model)
    names, offset_pos, offset_quat, axes, lower, upper, max_velocity = [], [], [], [], [], [], []
    pending_pos, pending_quat = np.zeros(3), quat.IDENTITY.copy()   # transform since the last joint frame
    for body in _body_path(model, tip_body, root_body, ee, root or "world"):
        pending_pos, pending_quat = compose(pending_pos, pending_quat, model.body_pos[body], model.body_quat[body])
        for joint in range(model.body_jntadr[body], model.body_jntadr[body] + model.body_jntnum[body]):
            joint_name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, joint) or f"joint#{joint}"
            kind = model.jnt_type[joint]
            if kind != mujoco.mjtJoint.mjJNT_HINGE:
                raise ChainError(f"joint {joint_name!r} on the chain to {ee!r} is a {_JOINT_TYPE_NAMES[int(kind)]} joint; "
                                 "only hinge joints are supported")
            anchor = model.jnt_pos[joint]
            joint_pos, joint_quat = compose(pending_pos, pending_quat, anchor, quat.IDENTITY)
            names.append(joint_name)
            offset_pos.append(joint_pos)
            offset_quat.append(joint_quat)
            axis = model.jnt_axis[joint]
            axes.append(axis / np.linalg.norm(axis))
            limited = bool(model.jnt_limited[joint])
            lower.append(model.jnt_range[joint, 0] if limited else -np.inf)
            upper.append(model.jnt_range[joint, 1] if limited else np.inf)
            max_velocity.append(velocity_limits[joint])
            # The next frame is measured from the rotated body frame, i.e. back off the anchor.
            pending_pos, pending_quat = -anchor.copy(), quat.IDENTITY.copy()
    if not names:
        raise ChainError(f"no hinge joint between {root or 'world'!r} and {ee!r}")
    if site >= 0:
        pending_pos, pending_quat = compose(pending_pos, pending_quat, model.site_pos[site], model.site_quat[site])
    return KinematicChain(
        names=tuple(names), offset_pos=np.array(offset_pos), offset_quat=np.array(offset_quat),
        axis=np.array(axes), lower=np.array(lower), upper=np.array(upper), max_velocity=np.array(max_velocity),
        ee_pos=pending_pos, ee_quat=pending_quat,
        root_pos=data.xpos[root_body].copy(), root_quat=data.xquat[root_body].copy(),
    )
