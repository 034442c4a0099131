"""The ee pose from sensed angles in one numba call: the same g_e composition as
models.haif.kinematic_functions (OffsetJoint per joint, then FixedOffset), without heap arrays
per link. The events judge goals on it every tick (the numpy composition cost most of a tick);
tests compare it with the g_e chain (and so with MuJoCo)."""
from __future__ import annotations

import numpy as np

from fg_engine.compiled import kernel
from fg_engine.fast_call import FastCall
from models.kinematics import KinematicChain
from models.quaternion import multiply_compiled, rotate_compiled


@kernel(prototype="F2 F2 F2 F1 F1 F1 F1 F1")
def chain_ee_pose(offset_pos, offset_quat, axis, ee_pos, ee_quat, angles, root, out):
    """out (7,) <- the pose [t, q w-x-y-z] of the ee point: root (7,), angles (n,), chain arrays
    (n, 3|4). (Into a buffer: a fresh array handed back to Python costs more than the chain.)"""
    tx, ty, tz = root[0], root[1], root[2]
    qw, qx, qy, qz = root[3], root[4], root[5], root[6]
    for j in range(angles.shape[0]):
        rx, ry, rz = rotate_compiled(qw, qx, qy, qz, offset_pos[j, 0], offset_pos[j, 1], offset_pos[j, 2])
        tx, ty, tz = tx + rx, ty + ry, tz + rz
        half = 0.5 * angles[j]
        s = np.sin(half)
        aw, ax, ay, az = multiply_compiled(offset_quat[j, 0], offset_quat[j, 1], offset_quat[j, 2], offset_quat[j, 3],
                                           np.cos(half), s * axis[j, 0], s * axis[j, 1], s * axis[j, 2])
        qw, qx, qy, qz = multiply_compiled(qw, qx, qy, qz, aw, ax, ay, az)
    rx, ry, rz = rotate_compiled(qw, qx, qy, qz, ee_pos[0], ee_pos[1], ee_pos[2])
    qw, qx, qy, qz = multiply_compiled(qw, qx, qy, qz, ee_quat[0], ee_quat[1], ee_quat[2], ee_quat[3])
    out[0], out[1], out[2], out[3], out[4], out[5], out[6] = tx + rx, ty + ry, tz + rz, qw, qx, qy, qz


@kernel
def planar_root(pose, offset_pos, offset_quat):
    """The arm root pose (7,) of a base at pose (3,) [x, y, yaw] (models.haif.base.BaseToRoot)."""
    half = 0.5 * pose[2]
    zw, zz = np.cos(half), np.sin(half)
    rx, ry, rz = rotate_compiled(zw, 0.0, 0.0, zz, offset_pos[0], offset_pos[1], offset_pos[2])
    qw, qx, qy, qz = multiply_compiled(zw, 0.0, 0.0, zz, offset_quat[0], offset_quat[1], offset_quat[2], offset_quat[3])
    return np.array([pose[0] + rx, pose[1] + ry, rz, qw, qx, qy, qz])


@kernel(prototype="F2 F2 F2 F1 F1 F1 F1 F1 F1 F1")
def base_chain_ee_pose(offset_pos, offset_quat, axis, ee_pos, ee_quat, angles, pose, root_pos, root_quat, out):
    """chain_ee_pose from the root that planar_root gives a base at pose (3,) (one call)."""
    chain_ee_pose(offset_pos, offset_quat, axis, ee_pos, ee_quat, angles, planar_root(pose, root_pos, root_quat), out)


class EEPose:
    """chain -> callable (angles (n,), root (7,)) -> ee pose (7,); on_base: from a base pose.

    base: whether the arm rides a base (`on_base` is then what is asked every tick). `kernel`: the
    compiled function that will be asked; a declaration adds it to its level's kernels, so that it
    is loaded (or compiled) with the plan's at the first tick: first called mid-episode (the first
    goal with an ee term) it paused that tick by 10 ms or more. The other compiles at its first call."""

    def __init__(self, chain: KinematicChain, base: bool = False) -> None:
        # own writable copies: the argument types of the kernels' prototypes, whatever the chain's flags
        self.arrays = tuple(np.array(a, dtype=float, order="C") for a in
                            (chain.offset_pos, chain.offset_quat, chain.axis, chain.ee_pos, chain.ee_quat))
        self._kernel = FastCall(chain_ee_pose)         # its arguments are always these float arrays
        self._on_base = FastCall(base_chain_ee_pose)
        self._out = np.empty(7)
        self.kernel = base_chain_ee_pose if base else chain_ee_pose

    def __call__(self, angles: np.ndarray, root: np.ndarray) -> np.ndarray:
        self._kernel(*self.arrays, np.ascontiguousarray(angles, dtype=float), np.ascontiguousarray(root, dtype=float),
                     self._out)
        return self._out.copy()

    def on_base(self, angles: np.ndarray, pose: np.ndarray, offset_pos: np.ndarray, offset_quat: np.ndarray) -> np.ndarray:
        """The ee pose (7,) of an arm whose root sits at (offset_pos, offset_quat) on a base at pose (3,)."""
        self._on_base(*self.arrays, np.ascontiguousarray(angles, dtype=float), np.ascontiguousarray(pose, dtype=float),
                      np.ascontiguousarray(offset_pos, dtype=float), np.ascontiguousarray(offset_quat, dtype=float),
                      self._out)
        return self._out.copy()
