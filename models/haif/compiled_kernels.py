"""numba kernel of the pose factors g_e (OffsetJoint, FixedOffset), lowered by
models.haif.lowering_kinematics into the fused Gauss-Newton system (fg_engine.continuous.fused_flow).

A pose factor becomes (eps (7,), J (7, 15), slots (15,), diagonal Pi (7,)), the same blocks its
own `linearize` gives, accumulated into H and g over the nonzero rows of each column of J.
"""
from __future__ import annotations

import numpy as np

from fg_engine.compiled import helper, kernel
from models.quaternion import multiply_compiled

# Nonzero rows lo:hi of each column of a pose factor's J (7, 15): out (identity), prev position
# (-identity on the position rows), prev quaternion (all rows), theta (quaternion rows). They
# give the sparsity of the factor's block of H (fg_engine.continuous.sparse_lu.mark_block), and
# _accumulate_pose sums over exactly these rows.
POSE_LO = np.array([0, 1, 2, 3, 4, 5, 6, 0, 1, 2, 0, 0, 0, 0, 3], np.int64)
POSE_HI = np.array([1, 2, 3, 4, 5, 6, 7, 1, 2, 3, 7, 7, 7, 7, 7], np.int64)


@kernel(inline="always")
def _mirrored(H, sa, sb, value):
    H[sa, sb] += value
    H[sb, sa] += value


@helper
def _accumulate_pose(H, g, J, slots, pi, eps):
    """g += J^T Pi eps, H += J^T Pi J (Pi = diag pi (7,)) for a pose factor's J (7, 15), over the
    rows POSE_LO:POSE_HI of each column (slots (15,), -1: not updated). Every entry is the sum
    over those rows in increasing order, (J[i, a] pi[i]) J[i, b] from 0.0; a column of one row
    (out, prev position) pairs by one product with the columns that reach that row."""
    for a in range(15):
        sa = slots[a]
        if sa < 0:
            continue
        acc = 0.0
        for i in range(POSE_LO[a], POSE_HI[a]):
            acc += J[i, a] * pi[i] * eps[i]
        g[sa] += acc
        if a < 10:                              # one row r: out (r = a) or prev position (r = a - 7)
            r = a if a < 7 else a - 7
            weighted = J[r, a] * pi[r]
            H[sa, sa] += 0.0 + weighted * J[r, a]
            if a < 3 and slots[7 + a] >= 0:
                _mirrored(H, sa, slots[7 + a], 0.0 + weighted * J[r, 7 + a])
            for b in range(10, 14 if r < 3 else 15):
                if slots[b] >= 0:
                    _mirrored(H, sa, slots[b], 0.0 + weighted * J[r, b])
            continue
        for b in range(a, 15):                  # prev quaternion and theta: their shared rows
            sb = slots[b]
            if sb < 0:
                continue
            acc = 0.0
            for i in range(POSE_LO[b], 7):
                acc += J[i, a] * pi[i] * J[i, b]
            H[sa, sb] += acc
            if b != a:
                H[sb, sa] += acc


@helper
def _pose_factor(H, g, X, out_off, prev_off, theta_off, slot_out, slot_prev, slot_theta, par, J, slots, eps):
    """g_e: OffsetJoint (theta_off >= 0) or FixedOffset (theta_off < 0); par: pos 3, quat 4, axis 3, pi 7.
    Scratch: J (7, 15), slots (15,), eps (7,). Columns of J: out (7), prev (7), theta (1)."""
    tx, ty, tz, w, x, y, z = X[prev_off], X[prev_off + 1], X[prev_off + 2], X[prev_off + 3], X[prev_off + 4], \
        X[prev_off + 5], X[prev_off + 6]
    vx, vy, vz = par[0], par[1], par[2]
    ow, ox, oy, oz = par[3], par[4], par[5], par[6]
    if theta_off >= 0:
        half = 0.5 * X[theta_off]
        c, s_ = np.cos(half), np.sin(half)
        lw, lx, ly, lz = multiply_compiled(ow, ox, oy, oz, c, s_ * par[7], s_ * par[8], s_ * par[9])
        dw, dx, dy, dz = multiply_compiled(ow, ox, oy, oz, -0.5 * s_, 0.5 * c * par[7], 0.5 * c * par[8],
                                           0.5 * c * par[9])
        dw, dx, dy, dz = multiply_compiled(w, x, y, z, dw, dx, dy, dz)
    else:
        lw, lx, ly, lz = ow, ox, oy, oz
        dw = dx = dy = dz = 0.0
    # rotate(q, v) = v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z)
    cx, cy, cz = y * vz - z * vy, z * vx - x * vz, x * vy - y * vx
    ccx, ccy, ccz = y * cz - z * cy, z * cx - x * cz, x * cy - y * cx
    px_, py_, pz_ = tx + vx + 2.0 * (w * cx + ccx), ty + vy + 2.0 * (w * cy + ccy), tz + vz + 2.0 * (w * cz + ccz)
    qw_, qx_, qy_, qz_ = multiply_compiled(w, x, y, z, lw, lx, ly, lz)
    J[:, :] = 0.0
    for i in range(7):
        J[i, i] = 1.0
    for i in range(3):
        J[i, 7 + i] = -1.0
    # d rotate / dw = 2 (u x v); d rotate / du = -2 w [v]x - 2 [u x v]x - 2 [u]x [v]x  (negated: d eps)
    J[0, 10], J[1, 10], J[2, 10] = -2.0 * cx, -2.0 * cy, -2.0 * cz
    # column 11 + k, row r: 2 w [v]x[r, k] + 2 [c]x[r, k] + 2 ([u]x [v]x)[r, k], [u]x [v]x = v u^T - (u . v) I
    uv = x * vx + y * vy + z * vz
    J[0, 11], J[1, 12], J[2, 13] = 2.0 * (vx * x - uv), 2.0 * (vy * y - uv), 2.0 * (vz * z - uv)
    J[0, 12] = 2.0 * w * -vz + 2.0 * -cz + 2.0 * (vx * y)
    J[0, 13] = 2.0 * w * vy + 2.0 * cy + 2.0 * (vx * z)
    J[1, 11] = 2.0 * w * vz + 2.0 * cz + 2.0 * (vy * x)
    J[1, 13] = 2.0 * w * -vx + 2.0 * -cx + 2.0 * (vy * z)
    J[2, 11] = 2.0 * w * -vy + 2.0 * -cy + 2.0 * (vz * x)
    J[2, 12] = 2.0 * w * vx + 2.0 * cx + 2.0 * (vz * y)
    # d (q' * q_local) / dq' = R(q_local), negated
    J[3, 10], J[3, 11], J[3, 12], J[3, 13] = -lw, lx, ly, lz
    J[4, 10], J[4, 11], J[4, 12], J[4, 13] = -lx, -lw, -lz, ly
    J[5, 10], J[5, 11], J[5, 12], J[5, 13] = -ly, lz, -lw, -lx
    J[6, 10], J[6, 11], J[6, 12], J[6, 13] = -lz, -ly, lx, -lw
    J[3, 14], J[4, 14], J[5, 14], J[6, 14] = -dw, -dx, -dy, -dz
    yw, yx, yy, yz = X[out_off + 3], X[out_off + 4], X[out_off + 5], X[out_off + 6]
    if yw * qw_ + yx * qx_ + yy * qy_ + yz * qz_ < 0.0:
        qw_, qx_, qy_, qz_ = -qw_, -qx_, -qy_, -qz_
        for r in range(3, 7):
            for k in range(7, 15):
                J[r, k] = -J[r, k]
    eps[0], eps[1], eps[2] = X[out_off] - px_, X[out_off + 1] - py_, X[out_off + 2] - pz_
    eps[3], eps[4], eps[5], eps[6] = yw - qw_, yx - qx_, yy - qy_, yz - qz_
    if par.shape[0] > 17:                      # the factor's input weights (GaussianFactor.weights)
        for r in range(7):
            for k in range(7, 14):
                J[r, k] *= par[17]
            J[r, 14] *= par[18]
    for i in range(7):
        slots[i] = slot_out + i if slot_out >= 0 else -1
        slots[7 + i] = slot_prev + i if slot_prev >= 0 else -1
    slots[14] = slot_theta
    _accumulate_pose(H, g, J, slots, par[10:17], eps)


@kernel(prototype="F2 F1 F1 I2 F2 B1 F2 I1 F1")
def pose_terms(H, g, X, idx, par, enabled, J, slots, eps):
    """Every packed pose factor (idx (K, 6) as _pose_factor's offsets and slots, par (K, 19):
    pos 3, quat 4, axis 3, pi 7, input weights prev and theta) whose `enabled` flag is set.
    J (7, 15), slots (15,) int, eps (7,): the caller's scratch (an allocation here costs each
    call, and compiles numba's np.empty on a fresh machine)."""
    for k in range(idx.shape[0]):
        if enabled[k]:
            p = idx[k]
            _pose_factor(H, g, X, p[0], p[1], p[2], p[3], p[4], p[5], par[k], J, slots, eps)
