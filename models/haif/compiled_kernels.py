"""numba kernels of the fused arm plan (models.haif.compiled): linearise, assemble, solve, act.

Every factor kind of the arm level becomes (eps (m,), J (m, K), slots (K,), diagonal Pi (m,)),
the same blocks the factor's own `linearize` gives, accumulated into H and g over the nonzero
rows of each column of J; the implicit step (I/h + H - D + lambda I) delta = D mu - g is solved
with a sparse LU on the level's static pattern (models.haif.compiled_sparse; the slots are
ordered along the chain, so fill-in is small; its symmetric part is positive definite, so no
pivoting).
"""
from __future__ import annotations

import numba
import numpy as np

from fg_engine.angles import wrap_compiled
from models.haif.compiled_base_kernels import _base_pose_factor, _heading_dynamics, _root_factor
from models.haif.compiled_ops import _accumulate_ranges, _qmul_t
from models.haif.compiled_sparse import clear_pattern, sparse_lu_solve

# Nonzero rows lo:hi of each column of a pose factor's J (7, 15): out (identity), prev position
# (-identity on the position rows), prev quaternion (all rows), theta (quaternion rows). They
# also give the sparsity of the factor's block of H (models.haif.compiled_sparse.mark_block).
POSE_LO = np.array([0, 1, 2, 3, 4, 5, 6, 0, 1, 2, 0, 0, 0, 0, 3], np.int64)
POSE_HI = np.array([1, 2, 3, 4, 5, 6, 7, 1, 2, 3, 7, 7, 7, 7, 7], np.int64)
# ... and of an end-effector dynamics factor's J (7, 14): velocity (identity), value (all rows).
EE_LO = np.array([0, 1, 2, 3, 4, 5, 6, 0, 0, 0, 0, 0, 0, 0], np.int64)
EE_HI = np.array([1, 2, 3, 4, 5, 6, 7, 7, 7, 7, 7, 7, 7, 7], np.int64)


@numba.njit(cache=True)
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
        lw, lx, ly, lz = _qmul_t(ow, ox, oy, oz, c, s_ * par[7], s_ * par[8], s_ * par[9])
        dw, dx, dy, dz = _qmul_t(ow, ox, oy, oz, -0.5 * s_, 0.5 * c * par[7], 0.5 * c * par[8], 0.5 * c * par[9])
        dw, dx, dy, dz = _qmul_t(w, x, y, z, dw, dx, dy, dz)
    else:
        lw, lx, ly, lz = ow, ox, oy, oz
        dw = dx = dy = dz = 0.0
    # rotate(q, v) = v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z)
    cx, cy, cz = y * vz - z * vy, z * vx - x * vz, x * vy - y * vx
    ccx, ccy, ccz = y * cz - z * cy, z * cx - x * cz, x * cy - y * cx
    px_, py_, pz_ = tx + vx + 2.0 * (w * cx + ccx), ty + vy + 2.0 * (w * cy + ccy), tz + vz + 2.0 * (w * cz + ccz)
    qw_, qx_, qy_, qz_ = _qmul_t(w, x, y, z, lw, lx, ly, lz)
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
    for i in range(7):
        slots[i] = slot_out + i if slot_out >= 0 else -1
        slots[7 + i] = slot_prev + i if slot_prev >= 0 else -1
    slots[14] = slot_theta
    _accumulate_ranges(H, g, J, slots, par[10:17], eps, POSE_LO, POSE_HI)


@numba.njit(cache=True)
def _joint_dynamics(H, g, X, off, slot0, slot1, par):
    """theta' ~ N(k (theta* - theta) + limit repulsor); par: gain, setpoint, lower, upper, k_r, gamma, pi."""
    theta, velocity = X[off], X[off + 1]
    gain, setpoint, lower, upper, k_r, gamma, pi = par[0], par[1], par[2], par[3], par[4], par[5], par[6]
    f, slope = gain * (setpoint - theta), -gain
    for limit, zeta in ((lower, -1.0), (upper, 1.0)):
        distance = abs(limit - theta)
        if np.isfinite(limit) and distance < gamma:
            d = max(distance, 1e-9)
            f += k_r * zeta * (1.0 / gamma - 1.0 / d)
            slope += k_r * zeta * (-np.sign(limit - theta)) / d ** 2
    eps = velocity - f                        # d eps / d theta' = 1, d eps / d theta = -slope
    H[slot1, slot1] += pi
    H[slot1, slot0] -= pi * slope
    H[slot0, slot1] -= pi * slope
    H[slot0, slot0] += pi * slope * slope
    g[slot1] += pi * eps
    g[slot0] -= pi * slope * eps


@numba.njit(cache=True)
def _ee_dynamics(H, g, X, off, slot0, slot1, par):
    """ee' ~ N(saturated k (mu* - ee) on masked components); par: setpoint 7, mask 7, pi 7, gain, max_speed
    (and, read by the caller, whether the attractor is active)."""
    gain, max_speed = par[21], par[22]
    pull = np.empty(7)
    norm2 = 0.0
    for i in range(7):
        pull[i] = gain * par[7 + i] * (par[i] - X[off + i])
        norm2 += pull[i] * pull[i]
    norm = np.sqrt(norm2)
    scale = 1.0
    if norm > max_speed:
        scale = max_speed / norm
    # d eps / d ee = -d pull / d ee = scale (I - [saturated] u u^T) gain diag(mask)
    J = np.empty((7, 14))
    for i in range(7):
        for k in range(7):
            J[i, k] = 1.0 if i == k else 0.0
            d = (1.0 if i == k else 0.0)
            if scale < 1.0:
                d -= pull[i] * pull[k] / norm2
            J[i, 7 + k] = scale * d * gain * par[7 + k]
    eps = np.empty(7)
    for i in range(7):
        eps[i] = X[off + 7 + i] - scale * pull[i]
    slots = np.empty(14, np.int64)
    for i in range(7):
        slots[i] = slot1 + i
        slots[7 + i] = slot0 + i
    _accumulate_ranges(H, g, J, slots, par[14:21], eps, EE_LO, EE_HI)


@numba.njit(cache=True)
def _proprio_error(X, comp, sensed, applied, dt, periodic):
    """eps (2, n): position and velocity errors per proprioceptive component; comp (n, 5):
    X offset of the value, X offset of the velocity, X offset of its action, slots (value,
    velocity); sensed (2, n): positions, velocities; applied (n,); dt (n,)."""
    n = comp.shape[0]
    eps = np.empty((2, n))
    for j in range(n):
        da = X[comp[j, 2]] - applied[j]
        eps[0, j] = sensed[0, j] + dt[j] * da - X[comp[j, 0]]
        if periodic[j]:
            eps[0, j] = wrap_compiled(eps[0, j])
        eps[1, j] = sensed[1, j] + da - X[comp[j, 1]]
    return eps


@numba.njit(cache=True)
def fused_tick(X, A, lu, h, damping, iterations, pose_idx, pose_par, jd_idx, jd_par, ee_idx, ee_par,
               comp, sensed, applied, pi_p, periodic, low, high, var_rows, quat_offs, angle_offs,
               base_idx, base_par, root_idx, root_par, heading_idx, heading_par, rest_idx, rest_par):
    """One control tick of the level in place on the flat state X (arm; base and root if given).

    A (N, N): scratch for the implicit step's matrix, zero outside its sparsity pattern; lu: the
    pattern's (flat, lower_ptr, lower_idx, upper_ptr, upper_runs) from compiled_sparse.symbolic_lu.
    comp (n, 5) per proprioceptive component: X offsets of value, velocity and action, and the
    value and velocity slots; sensed (2, n): positions, velocities; pi_p (3, n): pi_q, pi_v, dt.
    var_rows (R, 5): per updated (variable, row): X offset of the row, dim, its slot, the slot of
    the next row (-1 if that row is not updated), whether a next row exists (its value drifts this one).
    """
    flat, lower_ptr, lower_idx, upper_ptr, upper_runs = lu
    n, N = comp.shape[0], A.shape[0]
    J, slots, eps7 = np.empty((7, 15)), np.empty(15, np.int64), np.empty(7)
    H, g, delta = A, np.empty(N), np.empty(N)
    for _ in range(iterations):
        clear_pattern(H, flat)                # the kernels write only inside the pattern
        g[:] = 0.0
        for k in range(pose_idx.shape[0]):
            p = pose_idx[k]
            _pose_factor(H, g, X, p[0], p[1], p[2], p[3], p[4], p[5], pose_par[k], J, slots, eps7)
        for k in range(jd_idx.shape[0]):
            _joint_dynamics(H, g, X, jd_idx[k, 0], jd_idx[k, 1], jd_idx[k, 2], jd_par[k])
        for k in range(ee_idx.shape[0]):
            if ee_par[k, 23] != 0.0:          # the attractor is active (its factor has energy)
                _ee_dynamics(H, g, X, ee_idx[k, 0], ee_idx[k, 1], ee_idx[k, 2], ee_par[k])
        for k in range(base_idx.shape[0]):
            _base_pose_factor(H, g, X, base_idx[k], base_par[k])
        for k in range(root_idx.shape[0]):
            _root_factor(H, g, X, root_idx[k], root_par[k])
        for k in range(heading_idx.shape[0]):
            _heading_dynamics(H, g, X, heading_idx[k], heading_par[k])
        for k in range(rest_idx.shape[0]):
            off, dim, slot1, pi = rest_idx[k, 0], rest_idx[k, 1], rest_idx[k, 2], rest_par[k]
            for i in range(dim):
                H[slot1 + i, slot1 + i] += pi
                g[slot1 + i] += pi * X[off + dim + i]
        eps = _proprio_error(X, comp, sensed, applied, pi_p[2], periodic)
        for j in range(n):
            s0, s1 = comp[j, 3], comp[j, 4]
            H[s0, s0] += pi_p[0, j]
            g[s0] -= pi_p[0, j] * eps[0, j]
            H[s1, s1] += pi_p[1, j]
            g[s1] -= pi_p[1, j] * eps[1, j]
        rhs = g                               # -g, and D mu below
        for i in range(N):
            rhs[i] = -rhs[i]
        for r in range(var_rows.shape[0]):
            x_off, dim, slot, next_slot, has_next = var_rows[r, 0], var_rows[r, 1], var_rows[r, 2], var_rows[r, 3], var_rows[r, 4]
            for i in range(dim):
                H[slot + i, slot + i] += damping + 1.0 / h
                if next_slot >= 0:
                    H[slot + i, next_slot + i] -= 1.0
                if has_next:
                    rhs[slot + i] += X[x_off + dim + i]
        sparse_lu_solve(H, rhs, delta, lower_ptr, lower_idx, upper_ptr, upper_runs)
        for r in range(var_rows.shape[0]):
            x_off, dim, slot = var_rows[r, 0], var_rows[r, 1], var_rows[r, 2]
            for i in range(dim):
                X[x_off + i] += delta[slot + i]
        for q_off in quat_offs:
            norm = max(np.sqrt(X[q_off:q_off + 4] @ X[q_off:q_off + 4]), 1e-12)
            X[q_off:q_off + 4] /= norm
        for a_off in angle_offs:
            X[a_off] = wrap_compiled(X[a_off])
    eps = _proprio_error(X, comp, sensed, applied, pi_p[2], periodic)
    for j in range(n):                       # Newton step of F_p in a (S = [dt I; I]), then the box
        dt = pi_p[2, j]
        grad = dt * pi_p[0, j] * eps[0, j] + pi_p[1, j] * eps[1, j]
        curvature = dt * dt * pi_p[0, j] + pi_p[1, j] + 1e-12
        value = X[comp[j, 2]] - grad / curvature
        X[comp[j, 2]] = min(max(value, low[j]), high[j])
