"""Arms the HAIF tests drive: the Fetch (robots.fetch) and two 7-joint arms with non-DH offsets.

Each builder returns (MjSpec, ee name, root body name or None). The two test arms have body
quaternions that are not DH twists, joint anchors off the body origin, oblique hinge axes, two
hinges in one body (skewed arm), an unlimited joint and a rotated, offset end-effector site.
"""
from __future__ import annotations

import robots  # noqa: F401  (GL backend before mujoco)
import mujoco
import numpy as np

from robots.fetch import fetch_spec


def unit(v) -> np.ndarray:
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def axis_quat(axis, angle) -> list[float]:
    axis = unit(axis)
    return [np.cos(angle / 2), *(np.sin(angle / 2) * axis)]


def fetch_arm():
    return fetch_spec(), "ee", "torso_lift_link"


def skewed_arm():
    """7 hinges on a tilted pedestal; body offsets and axes chosen off the DH pattern."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    pedestal = spec.worldbody.add_body(name="pedestal", pos=[0.2, -0.1, 0.4], quat=axis_quat([0.3, 1, 0.2], 0.25))
    pedestal.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.05, 0, 0])
    rows = [  # (body pos, body quat axis/angle, [(joint axis, anchor, range or None)], capsule length)
        ([0, 0, 0.1], ([0, 0, 1], 0.3), [([0, 0, 1], [0, 0, 0], (-2.6, 2.6))], 0.12),
        ([0.02, 0.05, 0.12], ([1, 0.2, 0], 0.4), [([0, 1, 0], [0.01, 0, 0], (-1.8, 1.8)),
                                                  (unit([1, 0.3, 0.1]), [0, 0, 0.02], None)], 0.3),
        ([0.3, -0.03, 0.02], ([0.1, 0.2, 1], -0.5), [(unit([0.2, 1, 0]), [0, 0.01, 0], (-2.2, 2.2))], 0.28),
        ([0.28, 0.02, -0.02], ([1, 0, 0.3], 0.6), [(unit([1, 0.1, 0]), [0, 0, 0], (-2.8, 2.8))], 0.1),
        ([0.1, 0, 0.03], ([0, 1, 0.4], 0.2), [(unit([0, 1, 0.2]), [0.01, 0, 0], (-2.0, 2.0))], 0.08),
        ([0.08, 0.01, 0], ([0.3, 0, 1], 0.7), [(unit([1, 0, 0.1]), [0, 0, 0], (-2.9, 2.9))], 0.05),
    ]
    parent = pedestal
    for b, (pos, (qaxis, qangle), joints, length) in enumerate(rows):
        body = parent.add_body(name=f"s_link{b}", pos=pos, quat=axis_quat(qaxis, qangle))
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, 0, length, 0, 0], size=[0.02, 0, 0])
        for k, (axis, anchor, limits) in enumerate(joints):
            joint = body.add_joint(name=f"s_j{b}_{k}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=unit(axis), pos=anchor)
            if limits is not None:
                joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
                joint.range = list(limits)
        parent = body
    parent.add_site(name="tip", pos=[0.09, -0.02, 0.03], quat=axis_quat([1, 1, 0], 0.5))
    return spec, "tip", "pedestal"


def offset_arm():
    """A 7-joint anthropomorphic arm with lateral (non-DH) offsets, hanging from a world-fixed mount;
    the tip is a body. Root: the world."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    mount = spec.worldbody.add_body(name="mount", pos=[0, 0, 0.8], quat=axis_quat([0, 1, 0], 0.3))
    rows = [  # (body pos, body quat axis/angle, joint axis, range)
        ([0.05, 0.0, 0.0], ([0, 0, 1], 0.0), [0, 0, 1], (-2.8, 2.8)),
        ([0.0, 0.06, 0.1], ([1, 0, 0], 0.2), [0, 1, 0], (-1.7, 1.7)),
        ([0.0, -0.04, 0.25], ([0, 0, 1], 0.15), [0, 0, 1], (-2.8, 2.8)),
        ([0.07, 0.0, 0.08], ([0, 1, 0], -0.3), [0, 1, 0], (-2.9, 0.1)),
        ([-0.06, 0.02, 0.22], ([1, 0.2, 0], 0.25), [0, 0, 1], (-2.8, 2.8)),
        ([0.0, 0.03, 0.06], ([0, 0, 1], 0.4), [0, 1, 0], (-0.1, 3.6)),
        ([0.08, 0.0, 0.02], ([1, 0, 0], -0.2), [1, 0, 0], (-2.8, 2.8)),
    ]
    parent = mount
    for b, (pos, (qaxis, qangle), axis, limits) in enumerate(rows):
        body = parent.add_body(name=f"o_link{b}", pos=pos, quat=axis_quat(qaxis, qangle))
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, 0, 0, 0, 0.1], size=[0.03, 0, 0])
        joint = body.add_joint(name=f"o_j{b}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=axis, pos=[0.0, 0.0, 0.01 * b])
        joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        joint.range = list(limits)
        parent = body
    hand = parent.add_body(name="hand", pos=[0.02, -0.01, 0.1], quat=axis_quat([0, 1, 1], 0.3))
    hand.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.02, 0.02, 0.02])
    return spec, "hand", None


ARMS = {"fetch": fetch_arm, "skewed": skewed_arm, "offset": offset_arm}


def compiled(name: str):
    """(model, data at qpos0 after mj_forward, ee, root) for one of ARMS."""
    spec, ee, root = ARMS[name]()
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data, ee, root


def write_mjcf(name: str, directory) -> tuple[str, str, str | None]:
    """Write one of ARMS as an MJCF file under `directory`; returns (path, ee, root)."""
    spec, ee, root = ARMS[name]()
    path = directory / f"{name}.xml"
    path.write_text(spec.to_xml())
    return str(path), ee, root
