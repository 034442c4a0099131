"""A Fetch mobile manipulator built in code with mujoco.MjSpec from the URDF numbers.

`add_fetch(spec)` adds the robot under `spec.worldbody` of any scene; `fetch_spec()` is the robot
alone on a floor. What is modelled, and why:

- base: planar joints `base_x_joint`, `base_y_joint` (world slides) and `base_yaw_joint` (hinge z).
  Velocity servos act in the base frame through the site `base_drive`: one drives forward speed V,
  one holds the lateral speed at zero (the non-holonomic constraint), and a PI pair (`base_yaw`,
  `base_yaw_hold`) drives the yaw rate.
  Contacts with walls and furniture push back against the (force-limited) servos. The base never
  touches the floor (there is no vertical degree of freedom), so there is no floor friction to fight.
- wheels `r_wheel_joint`, `l_wheel_joint`: hinges about y, rotated by FetchRobot from the base's
  actual motion (see robots.base_drive), so wheel proprioception is consistent with the pose.
- torso_lift_link fixed at 0.15 m (habitat), head fixed with a downward pitch, camera `head_camera`.
- arm: the URDF's 7 revolute joints with their limits; each is driven by an integrated-velocity
  servo (`<joint>_vel`, ctrlrange +-URDF max velocity): the control is a joint velocity, the
  servo tracks its integral, so a zero command holds the pose. Arm bodies are gravity compensated.
- gripper_link with fixed fingers (magic grasp: the weld equality `grasp`), camera `arm_camera`
  looking along gripper x, site `ee` at gripper_link + 0.08 m along x.
- collision: primitives; robot geoms collide with the world and free objects, not with each other;
  the gripper's palm and fingers do not collide (a snapped object sits between them).
"""
from __future__ import annotations

import mujoco
import numpy as np

from robots.fetch_urdf import (
    ARM_JOINTS, ARM_LINKS, ARM_REST, ARM_TABLE, BASE_MASS, CAMERA_FOVY_DEG, EE_OFFSET, FOOTPRINT_RADIUS,
    GRIPPER_MASS, GRIPPER_ORIGIN, HEAD_CAMERA_OFFSET, HEAD_PAN_ORIGIN, HEAD_TILT, HEAD_TILT_ORIGIN,
    TORSO_HEIGHT, TORSO_MASS, TORSO_ORIGIN, WHEEL_MASS, WHEEL_ORIGIN_X, WHEEL_ORIGIN_Z, WHEEL_RADIUS,
    WHEEL_SEPARATION,
)

__all__ = [
    "add_fetch", "fetch_spec", "ARM_JOINTS", "ARM_LINKS", "ARM_REST", "FOOTPRINT_RADIUS", "BASE_JOINTS",
    "WHEEL_JOINTS", "ARM_ACTUATORS", "BASE_ACTUATORS", "TIMESTEP", "SUBSTEPS", "GRASP_EQUALITY",
    "WHEEL_RADIUS", "WHEEL_SEPARATION", "TORSO_HEIGHT", "EE_OFFSET", "YAW_HOLD_ACTUATOR", "YAW_WINDUP",
]

TIMESTEP = 1.0 / 240.0
SUBSTEPS = 8                       # 8 x 1/240 s = one 30 Hz control step
BASE_JOINTS = ("base_x_joint", "base_y_joint", "base_yaw_joint")
WHEEL_JOINTS = ("r_wheel_joint", "l_wheel_joint")
BASE_ACTUATORS = ("base_forward", "base_lateral", "base_yaw")
ARM_ACTUATORS = tuple(f"{name}_vel" for name in ARM_JOINTS)
GRASP_EQUALITY = "grasp"

# Collision filtering: robot geoms (contype 2, conaffinity 1) meet world geoms (1, 1) but not each other.
_ROBOT_CONTYPE, _ROBOT_CONAFFINITY = 2, 1
_BASE_KV, _BASE_FORCE = 1.0e4, 4000.0           # N s/m, N: ~10 ms velocity time constant for ~100 kg
_LATERAL_KV = 1.0e5                             # N s/m: the centripetal force M V omega costs < 1 mm/s of slip
# Yaw: a PI velocity servo, two actuators on base_yaw_joint fed the same yaw-rate command:
# `base_yaw`, kv (omega* - yaw rate), and `base_yaw_hold`, kp (integral of omega* - yaw), each
# torque-limited. The integral term cancels the steady load of the centripetal force acting off
# the centre of mass, so the gains can stay low enough to be stable explicitly (kv dt / I < 1 for
# the ~6 kg m^2 yaw inertia): a stiffer velocity servo saturated, chattered under implicitfast and
# lost up to 35 % of a turn. FetchRobot bounds the integral's wind-up (YAW_WINDUP).
_YAW_KV, _YAW_KP, _YAW_TORQUE = 600.0, 8000.0, 400.0     # N m s/rad, N m/rad, N m (each; 800 N m together)
YAW_WINDUP = _YAW_TORQUE / _YAW_KP                        # rad: beyond this the hold term saturates anyway
YAW_HOLD_ACTUATOR = "base_yaw_hold"
# N m/rad of the integrated-velocity servos, damping ratio 1.5 (at the compile configuration): from
# rest, a velocity command is tracked within ~3 % after 5 control steps (0.17 s), overshooting < 11 %.
# FetchRobot bounds each servo's lead over its joint (anti-wind-up, like the yaw hold's).
_ARM_KP = (3200.0, 3200.0, 1200.0, 1200.0, 600.0, 600.0, 160.0)
_ARM_DAMPRATIO = 1.5
_ARM_ARMATURE = 0.05
_BODY_RGBA = (0.85, 0.85, 0.85, 1.0)
_DARK_RGBA = (0.25, 0.3, 0.35, 1.0)
_BLUE_RGBA = (0.2, 0.35, 0.7, 1.0)


def _camera_quat(forward: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Quaternion of a MuJoCo camera frame (looks along -z, y up) with the given view directions."""
    z_axis = -forward / np.linalg.norm(forward)
    y_axis = up / np.linalg.norm(up)
    x_axis = np.cross(y_axis, z_axis)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.column_stack([x_axis, y_axis, z_axis]).flatten())
    return quat


def _geom(body, *, collide: bool = True, **kwargs):
    geom = body.add_geom(**kwargs)
    geom.contype, geom.conaffinity = (_ROBOT_CONTYPE, _ROBOT_CONAFFINITY) if collide else (0, 0)
    return geom


def _add_base(parent):
    base = parent.add_body(name="base_link", pos=[0.0, 0.0, 0.0])
    base.add_joint(name="base_x_joint", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
    base.add_joint(name="base_y_joint", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 1, 0])
    base.add_joint(name="base_yaw_joint", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1])
    _geom(base, name="base_link_collision", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[FOOTPRINT_RADIUS - 0.02, 0.17, 0],
          pos=[0, 0, 0.2], mass=BASE_MASS, rgba=_BODY_RGBA)
    # The fixed lower torso column between the base and the lifted torso.
    _geom(base, name="torso_fixed_collision", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.09, 0.14, 0.1],
          pos=[TORSO_ORIGIN[0], 0, 0.46], mass=1.0, rgba=_BODY_RGBA)
    base.add_site(name="base_drive", pos=[0, 0, 0], size=[0.01, 0, 0])
    wheel_quat = [np.cos(np.pi / 4), np.sin(np.pi / 4), 0, 0]      # cylinder z axis -> y
    for side, sign in (("r", -1.0), ("l", 1.0)):
        wheel = base.add_body(name=f"{side}_wheel_link", pos=[WHEEL_ORIGIN_X, sign * WHEEL_SEPARATION / 2, WHEEL_ORIGIN_Z])
        wheel.add_joint(name=f"{side}_wheel_joint", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0])
        _geom(wheel, collide=False, type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[WHEEL_RADIUS, 0.0275, 0],
              quat=wheel_quat, mass=WHEEL_MASS, rgba=_DARK_RGBA)
        _geom(wheel, collide=False, type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.045, 0.028, 0.008], mass=0.01,
              rgba=_BODY_RGBA)                                          # a spoke, so rotation is visible
    return base


def _add_torso_and_head(base):
    torso = base.add_body(name="torso_lift_link", pos=[TORSO_ORIGIN[0], TORSO_ORIGIN[1], TORSO_ORIGIN[2] + TORSO_HEIGHT])
    _geom(torso, name="torso_lift_collision", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.09, 0.14, 0.25],
          pos=[-0.01, 0, 0.2], mass=TORSO_MASS, rgba=_BODY_RGBA)
    head_pan = torso.add_body(name="head_pan_link", pos=list(HEAD_PAN_ORIGIN))
    _geom(head_pan, name="head_pan_collision", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.1, 0.13, 0.05],
          pos=[0.0, 0, 0.04], mass=0.9087, rgba=_BODY_RGBA)
    tilt_quat = [np.cos(HEAD_TILT / 2), 0, np.sin(HEAD_TILT / 2), 0]    # positive pitch about y looks down
    head_tilt = head_pan.add_body(name="head_tilt_link", pos=list(HEAD_TILT_ORIGIN), quat=tilt_quat)
    _geom(head_tilt, collide=False, type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.03, 0.1, 0.025], pos=[-0.02, 0, 0.02],
          mass=0.9321, rgba=_DARK_RGBA)
    # HEAD_CAMERA_OFFSET is measured in the untilted head frame; express it in the tilted one.
    c, s = np.cos(HEAD_TILT), np.sin(HEAD_TILT)
    untilt = np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])                 # R_y(tilt) transposed
    head_tilt.add_camera(name="head_camera", pos=list(untilt @ np.array(HEAD_CAMERA_OFFSET)), fovy=CAMERA_FOVY_DEG,
                         quat=_camera_quat(np.array([1.0, 0, 0]), np.array([0, 0, 1.0])))
    return torso


def _add_arm(torso, angle_scale: float):
    parent = torso
    for index, joint_row in enumerate(ARM_TABLE):
        link = parent.add_body(name=joint_row.link, pos=list(joint_row.origin), gravcomp=1.0)
        joint = link.add_joint(name=joint_row.joint, type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(joint_row.axis),
                               armature=_ARM_ARMATURE, damping=0.5)
        if not joint_row.continuous:
            joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
            joint.range = [joint_row.lower * angle_scale, joint_row.upper * angle_scale]
        next_origin = ARM_TABLE[index + 1].origin if index + 1 < len(ARM_TABLE) else (0.08, 0.0, 0.0)
        _geom(link, name=f"{joint_row.link}_collision", type=mujoco.mjtGeom.mjGEOM_CAPSULE,
              fromto=[0, 0, 0, *next_origin], size=[joint_row.radius, 0, 0], mass=joint_row.mass,
              rgba=_BLUE_RGBA if index % 2 else _BODY_RGBA)
        parent = link
    gripper = parent.add_body(name="gripper_link", pos=list(GRIPPER_ORIGIN), gravcomp=1.0)
    _geom(gripper, collide=False, name="gripper_palm", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.02, 0.065, 0.03],
          pos=[-0.02, 0, 0], mass=GRIPPER_MASS - 0.2, rgba=_DARK_RGBA)
    for side, sign in (("r", -1.0), ("l", 1.0)):
        finger = gripper.add_body(name=f"{side}_gripper_finger_link", pos=[0, sign * 0.05, 0], gravcomp=1.0)
        _geom(finger, collide=False, type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.05, 0.008, 0.014], pos=[0.05, 0, 0],
              mass=0.1, rgba=_DARK_RGBA)
    gripper.add_site(name="ee", pos=list(EE_OFFSET), size=[0.01, 0, 0], rgba=[1, 0.2, 0.2, 0.6])
    gripper.add_camera(name="arm_camera", pos=[0.0, 0.0, 0.045], fovy=CAMERA_FOVY_DEG,
                       quat=_camera_quat(np.array([1.0, 0, 0]), np.array([0, 0, 1.0])))


def _add_actuators(spec: mujoco.MjSpec) -> None:
    for name, gear, kv in (("base_forward", [1, 0, 0, 0, 0, 0], _BASE_KV), ("base_lateral", [0, 1, 0, 0, 0, 0], _LATERAL_KV)):
        actuator = spec.add_actuator(name=name, target="base_drive", trntype=mujoco.mjtTrn.mjTRN_SITE, gear=gear)
        actuator.set_to_velocity(kv=kv)
        actuator.forcelimited, actuator.forcerange = mujoco.mjtLimited.mjLIMITED_TRUE, [-_BASE_FORCE, _BASE_FORCE]
    yaw = spec.add_actuator(name="base_yaw", target="base_yaw_joint", trntype=mujoco.mjtTrn.mjTRN_JOINT)
    yaw.set_to_velocity(kv=_YAW_KV)
    hold = spec.add_actuator(name=YAW_HOLD_ACTUATOR, target="base_yaw_joint", trntype=mujoco.mjtTrn.mjTRN_JOINT)
    hold.set_to_intvelocity(kp=_YAW_KP, kv=0.0)
    for actuator in (yaw, hold):
        actuator.forcelimited, actuator.forcerange = mujoco.mjtLimited.mjLIMITED_TRUE, [-_YAW_TORQUE, _YAW_TORQUE]
        actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
    for joint_row, kp in zip(ARM_TABLE, _ARM_KP):
        actuator = spec.add_actuator(name=f"{joint_row.joint}_vel", target=joint_row.joint,
                                     trntype=mujoco.mjtTrn.mjTRN_JOINT)
        actuator.set_to_intvelocity(kp=kp, dampratio=_ARM_DAMPRATIO)
        if not joint_row.continuous:
            actuator.actlimited, actuator.actrange = mujoco.mjtLimited.mjLIMITED_TRUE, [joint_row.lower, joint_row.upper]
        actuator.forcelimited, actuator.forcerange = mujoco.mjtLimited.mjLIMITED_TRUE, [-joint_row.effort, joint_row.effort]
    for actuator_name, joint_row in zip(ARM_ACTUATORS, ARM_TABLE):
        actuator = spec.actuator(actuator_name)
        actuator.ctrllimited, actuator.ctrlrange = mujoco.mjtLimited.mjLIMITED_TRUE, [-joint_row.max_velocity, joint_row.max_velocity]
    for name in BASE_ACTUATORS:
        spec.actuator(name).ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE


def add_fetch(spec: mujoco.MjSpec) -> None:
    """Add the Fetch (bodies, joints, drive, arm servos, cameras, site `ee`, weld `grasp`) to `spec`.

    Also sets what the robot is tuned for: timestep 1/240 s, implicitfast integrator, and no
    offscreen multisampling.
    Raises ValueError when the spec already has a body named `base_link`.
    """
    if any(body.name == "base_link" for body in spec.bodies):
        raise ValueError("the spec already contains a body named 'base_link' (a Fetch was added before?)")
    spec.option.timestep = TIMESTEP
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    # No multisampling: 128 x 128 frames render faster and depth is exact at silhouettes (no blended
    # "flying" pixels in point clouds).
    spec.visual.quality.offsamples = 0
    base = _add_base(spec.worldbody)
    torso = _add_torso_and_head(base)
    _add_arm(torso, np.rad2deg(1.0) if spec.compiler.degree else 1.0)   # joint ranges follow the spec's angle unit
    _add_actuators(spec)
    # The magic-grasp weld: body2 is re-targeted at run time (FetchRobot), world is a placeholder.
    spec.add_equality(name=GRASP_EQUALITY, type=mujoco.mjtEq.mjEQ_WELD, objtype=mujoco.mjtObj.mjOBJ_BODY,
                      name1="gripper_link", name2="world", active=False)


def fetch_spec() -> mujoco.MjSpec:
    """The Fetch alone on a floor plane under one light, shadows and reflections off."""
    spec = mujoco.MjSpec()
    spec.modelname = "fetch"
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[20, 20, 0.1], rgba=[0.6, 0.6, 0.55, 1])
    spec.worldbody.add_light(name="sun", pos=[0, 0, 4], dir=[0, 0, -1], castshadow=False,
                             type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    add_fetch(spec)
    return spec
