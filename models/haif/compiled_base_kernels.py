"""numba kernels of the lowered base factors (models.haif.lowering_kinematics): the base pose
prediction from the wheels and the arm-root prediction through it (models.haif.base, the same
equations)."""
from __future__ import annotations

import numpy as np

from fg_engine.angles import wrap_compiled
from fg_engine.compiled import helper, kernel
from models.binding import unicycle_compiled
from models.haif.compiled_ops import _accumulate
from models.quaternion import multiply_compiled


@kernel
def _drive(X, wheels_off, par):
    """Next base pose (3,) and d pose / d wheels (3, 2); par: prev pose 3, prev wheels 2, r, l.
    The numba twin of models.haif.base.DiffDrive through the one unicycle conversion
    (models.binding.unicycle, compiled), tested equal to both in tests/models/haif/test_base_model.py."""
    d_right, d_left = X[wheels_off] - par[3], X[wheels_off + 1] - par[4]
    theta, r, sep = par[2], par[5], par[6]
    c, s_ = np.cos(theta), np.sin(theta)
    forward, turn = unicycle_compiled(d_right, d_left, r, sep)
    pose = np.array([par[0] + forward * c, par[1] + forward * s_, theta + turn])
    jac = np.array([[0.5 * r * c, 0.5 * r * c], [0.5 * r * s_, 0.5 * r * s_], [r / sep, -r / sep]])
    return pose, jac


@helper
def _base_pose_factor(H, g, X, idx, par):
    """pose ~ N(g_base(wheels)), heading error wrapped, kappa_base on the wheels' block.
    idx: pose X offset, wheels X offset, pose slot, wheels slot; par: drive 7, pi 3, kappa."""
    pred, jac = _drive(X, idx[1], par)
    eps = np.empty(3)
    for i in range(3):
        eps[i] = X[idx[0] + i] - pred[i]
    eps[2] = wrap_compiled(eps[2])
    J = np.zeros((3, 5))
    for i in range(3):
        J[i, i] = 1.0
        J[i, 3] = -par[10] * jac[i, 0]
        J[i, 4] = -par[10] * jac[i, 1]
    slots = np.array([idx[2], idx[2] + 1, idx[2] + 2, idx[3], idx[3] + 1], np.int64)
    _accumulate(H, g, J, slots, par[7:10], eps)


@kernel
def _root_factor(H, g, X, idx, par):
    """root ~ N(g_root(g_base(wheels))) up to quaternion sign, kappa_arm on the wheels' block.
    idx: root X offset, wheels X offset, root slot, wheels slot; par: drive 7, offset pos 3,
    offset quat 4, pi 7, kappa."""
    pose, jac_drive = _drive(X, idx[1], par)
    px, py, pz = par[7], par[8], par[9]
    c, s_ = np.cos(pose[2]), np.sin(pose[2])
    half_c, half_s = np.cos(0.5 * pose[2]), np.sin(0.5 * pose[2])
    qw, qx, qy, qz = multiply_compiled(half_c, 0.0, 0.0, half_s, par[10], par[11], par[12], par[13])
    pred = np.array([pose[0] + c * px - s_ * py, pose[1] + s_ * px + c * py, pz, qw, qx, qy, qz])
    jac_pose = np.zeros((7, 3))
    jac_pose[0, 0] = 1.0
    jac_pose[1, 1] = 1.0
    jac_pose[0, 2], jac_pose[1, 2] = -s_ * px - c * py, c * px - s_ * py
    dw, dx, dy, dz = multiply_compiled(-0.5 * half_s, 0.0, 0.0, 0.5 * half_c, par[10], par[11], par[12], par[13])
    jac_pose[3, 2], jac_pose[4, 2], jac_pose[5, 2], jac_pose[6, 2] = dw, dx, dy, dz
    jac = jac_pose @ jac_drive
    y = X[idx[0]:idx[0] + 7]
    if y[3:] @ pred[3:] < 0.0:
        pred[3:] *= -1.0
        jac[3:] *= -1.0
    J = np.zeros((7, 9))
    for i in range(7):
        J[i, i] = 1.0
        J[i, 7] = -par[21] * jac[i, 0]
        J[i, 8] = -par[21] * jac[i, 1]
    slots = np.empty(9, np.int64)
    for i in range(7):
        slots[i] = idx[2] + i
    slots[7], slots[8] = idx[3], idx[3] + 1
    _accumulate(H, g, J, slots, par[14:21], y - pred)


@kernel(prototype="F2 F1 F1 I2 F2 I2 F2 I2 B1")
def drive_terms(H, g, X, base_idx, base_par, root_idx, root_par, sensed, enabled):
    """Every packed base pose factor (base_idx (K, 4), base_par (K, 11)) and arm-root factor
    (root_idx (M, 4), root_par (M, 22)); sensed (K + M, 2): X offsets of each one's sensed previous
    pose (3) and wheels (2), copied into its drive parameters (the constants of the tick); enabled
(K + M,): the factors the kernel takes (the others linearise themselves)."""
    for k in range(base_idx.shape[0]):
        if enabled[k]:
            base_par[k, :3] = X[sensed[k, 0]:sensed[k, 0] + 3]
            base_par[k, 3:5] = X[sensed[k, 1]:sensed[k, 1] + 2]
            _base_pose_factor(H, g, X, base_idx[k], base_par[k])
    K = base_idx.shape[0]
    for k in range(root_idx.shape[0]):
        if enabled[K + k]:
            root_par[k, :3] = X[sensed[K + k, 0]:sensed[K + k, 0] + 3]
            root_par[k, 3:5] = X[sensed[K + k, 1]:sensed[K + k, 1] + 2]
            _root_factor(H, g, X, root_idx[k], root_par[k])
