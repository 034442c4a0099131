"""numba kernels of the fused arm plan (models.haif.compiled): linearise, assemble, solve, act.

Every factor kind of the arm level becomes (eps (m,), J (m, K), slots (K,), diagonal Pi (m,)),
the same blocks the factor's own `linearize` gives, accumulated into H and g; the implicit step
(I/h + H - D + lambda I) delta = D mu - g is solved with a banded LU (the slots are ordered along
the chain, so the matrix is banded; its symmetric part is positive definite, so no pivoting).
"""
from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def _qmul(p, q):
    return np.array([p[0] * q[0] - p[1] * q[1] - p[2] * q[2] - p[3] * q[3],
                     p[0] * q[1] + p[1] * q[0] + p[2] * q[3] - p[3] * q[2],
                     p[0] * q[2] - p[1] * q[3] + p[2] * q[0] + p[3] * q[1],
                     p[0] * q[3] + p[1] * q[2] - p[2] * q[1] + p[3] * q[0]])


@numba.njit(cache=True)
def _left(p):
    w, x, y, z = p[0], p[1], p[2], p[3]
    return np.array([[w, -x, -y, -z], [x, w, -z, y], [y, z, w, -x], [z, -y, x, w]])


@numba.njit(cache=True)
def _right(q):
    w, x, y, z = q[0], q[1], q[2], q[3]
    return np.array([[w, -x, -y, -z], [x, w, z, -y], [y, -z, w, x], [z, y, -x, w]])


@numba.njit(cache=True)
def _skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


@numba.njit(cache=True)
def _rotate(q, v):
    u = q[1:]
    uv = np.cross(u, v)
    return v + 2.0 * (q[0] * uv + np.cross(u, uv))


@numba.njit(cache=True)
def _rotate_dq(q, v):
    u = q[1:]
    uv = np.cross(u, v)
    out = np.empty((3, 4))
    out[:, 0] = 2.0 * uv
    out[:, 1:] = -2.0 * q[0] * _skew(v) - 2.0 * _skew(uv) - 2.0 * _skew(u) @ _skew(v)
    return out


@numba.njit(cache=True)
def _accumulate(H, g, J, slots, pdiag, eps):
    K = slots.shape[0]
    PJ = J * pdiag[:, None]
    for a in range(K):
        sa = slots[a]
        if sa < 0:
            continue
        g[sa] += PJ[:, a] @ eps
        for b in range(K):
            sb = slots[b]
            if sb >= 0:
                H[sa, sb] += PJ[:, a] @ J[:, b]


@numba.njit(cache=True)
def _pose_factor(H, g, X, out_off, prev_off, theta_off, slot_out, slot_prev, slot_theta, par):
    """g_e: OffsetJoint (theta_off >= 0) or FixedOffset (theta_off < 0); par: pos 3, quat 4, axis 3, pi 7."""
    prev = X[prev_off:prev_off + 7]
    y = X[out_off:out_off + 7]
    offset_pos, offset_quat, axis, pdiag = par[0:3], par[3:7], par[7:10], par[10:17]
    if theta_off >= 0:
        half = 0.5 * X[theta_off]
        axis_q = np.array([np.cos(half), np.sin(half) * axis[0], np.sin(half) * axis[1], np.sin(half) * axis[2]])
        q_local = _qmul(offset_quat, axis_q)
        d_axis = 0.5 * np.array([-np.sin(half), np.cos(half) * axis[0], np.cos(half) * axis[1], np.cos(half) * axis[2]])
    else:
        q_local = offset_quat
        d_axis = np.zeros(4)
    pred = np.empty(7)
    pred[:3] = prev[:3] + _rotate(prev[3:], offset_pos)
    pred[3:] = _qmul(prev[3:], q_local)
    J = np.zeros((7, 15))                     # columns: out (7), prev (7), theta (1); d eps = -d pred
    for i in range(7):
        J[i, i] = 1.0
        if i < 3:
            J[i, 7 + i] = -1.0
    J[:3, 10:14] = -_rotate_dq(prev[3:], offset_pos)
    J[3:, 10:14] = -_right(q_local)
    J[3:, 14] = -(_left(prev[3:]) @ (_left(offset_quat) @ d_axis))
    if y[3:] @ pred[3:] < 0.0:
        pred[3:] *= -1.0
        J[3:, 7:] *= -1.0
    slots = np.full(15, -1, np.int64)
    for i in range(7):
        slots[i] = slot_out + i if slot_out >= 0 else -1
        slots[7 + i] = slot_prev + i if slot_prev >= 0 else -1
    slots[14] = slot_theta
    _accumulate(H, g, J, slots, pdiag, y - pred)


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
    J = np.array([[1.0, -slope]])
    slots = np.array([slot1, slot0], np.int64)
    _accumulate(H, g, J, slots, np.array([pi]), np.array([velocity - f]))


@numba.njit(cache=True)
def _ee_dynamics(H, g, X, off, slot0, slot1, par):
    """ee' ~ N(saturated k (mu* - ee) on masked components); par: setpoint 7, mask 7, pi 7, gain, max_speed."""
    setpoint, mask, pdiag, gain, max_speed = par[0:7], par[7:14], par[14:21], par[21], par[22]
    x, velocity = X[off:off + 7], X[off + 7:off + 14]
    pull = gain * mask * (setpoint - x)
    d_pull = -gain * np.diag(mask)
    norm = np.sqrt(pull @ pull)
    if norm > max_speed:
        unit = pull / norm
        d_pull = (max_speed / norm) * (np.eye(7) - np.outer(unit, unit)) @ d_pull
        pull = max_speed * unit
    J = np.zeros((7, 14))
    J[:, :7] = np.eye(7)
    J[:, 7:] = -d_pull
    slots = np.empty(14, np.int64)
    for i in range(7):
        slots[i] = slot1 + i
        slots[7 + i] = slot0 + i
    _accumulate(H, g, J, slots, pdiag, velocity - pull)


@numba.njit(cache=True)
def _proprio_error(X, theta_offs, action_off, sensed, applied, dt, periodic):
    n = theta_offs.shape[0]
    eps = np.empty(2 * n)
    for j in range(n):
        da = X[action_off + j] - applied[j]
        eps[j] = sensed[j] + dt * da - X[theta_offs[j]]
        if periodic[j]:
            eps[j] = np.pi - np.mod(np.pi - eps[j], 2.0 * np.pi)
        eps[n + j] = sensed[n + j] + da - X[theta_offs[j] + 1]
    return eps


@numba.njit(cache=True)
def _banded_solve(A, b, band):
    n = A.shape[0]
    for k in range(n):
        inv = 1.0 / A[k, k]
        for i in range(k + 1, min(n, k + band + 1)):
            f = A[i, k] * inv
            if f != 0.0:
                for j in range(k + 1, min(n, k + band + 1)):
                    A[i, j] -= f * A[k, j]
                b[i] -= f * b[k]
    x = b.copy()
    for i in range(n - 1, -1, -1):
        s = x[i]
        for j in range(i + 1, min(n, i + band + 1)):
            s -= A[i, j] * x[j]
        x[i] = s / A[i, i]
    return x


@numba.njit(cache=True)
def fused_tick(X, N, band, h, damping, iterations, pose_idx, pose_par, jd_idx, jd_par, ee_idx, ee_par,
               theta_offs, theta_slot0, action_off, sensed, applied, pi_p, dt, periodic, low, high,
               var_rows, quat_offs, angle_offs):
    """One control tick of the arm level in place on the flat state X.

    var_rows (R, 5): per updated (variable, row): X offset of the row, dim, its slot, the slot of
    the next row (-1 if that row is not updated), whether a next row exists (its value drifts this one).
    """
    n = theta_offs.shape[0]
    for _ in range(iterations):
        H = np.zeros((N, N))
        g = np.zeros(N)
        for k in range(pose_idx.shape[0]):
            p = pose_idx[k]
            _pose_factor(H, g, X, p[0], p[1], p[2], p[3], p[4], p[5], pose_par[k])
        for k in range(jd_idx.shape[0]):
            _joint_dynamics(H, g, X, jd_idx[k, 0], jd_idx[k, 1], jd_idx[k, 2], jd_par[k])
        for k in range(ee_idx.shape[0]):
            _ee_dynamics(H, g, X, ee_idx[k, 0], ee_idx[k, 1], ee_idx[k, 2], ee_par[k])
        eps = _proprio_error(X, theta_offs, action_off, sensed, applied, dt, periodic)
        for j in range(n):
            s0 = theta_slot0[j]
            H[s0, s0] += pi_p[j]
            g[s0] -= pi_p[j] * eps[j]
            H[s0 + 1, s0 + 1] += pi_p[n + j]
            g[s0 + 1] -= pi_p[n + j] * eps[n + j]
        rhs = -g
        for r in range(var_rows.shape[0]):
            x_off, dim, slot, next_slot, has_next = var_rows[r, 0], var_rows[r, 1], var_rows[r, 2], var_rows[r, 3], var_rows[r, 4]
            for i in range(dim):
                H[slot + i, slot + i] += damping + 1.0 / h
                if next_slot >= 0:
                    H[slot + i, next_slot + i] -= 1.0
                if has_next:
                    rhs[slot + i] += X[x_off + dim + i]
        delta = _banded_solve(H, rhs, band)
        for r in range(var_rows.shape[0]):
            x_off, dim, slot = var_rows[r, 0], var_rows[r, 1], var_rows[r, 2]
            for i in range(dim):
                X[x_off + i] += delta[slot + i]
        for q_off in quat_offs:
            norm = max(np.sqrt(X[q_off:q_off + 4] @ X[q_off:q_off + 4]), 1e-12)
            X[q_off:q_off + 4] /= norm
        for a_off in angle_offs:
            X[a_off] = np.pi - np.mod(np.pi - X[a_off], 2.0 * np.pi)
    eps = _proprio_error(X, theta_offs, action_off, sensed, applied, dt, periodic)
    for j in range(n):                       # Newton step of F_p in a (S = [dt I; I]), then the box
        grad = dt * pi_p[j] * eps[j] + pi_p[n + j] * eps[n + j]
        curvature = dt * dt * pi_p[j] + pi_p[n + j] + 1e-12
        value = X[action_off + j] - grad / curvature
        X[action_off + j] = min(max(value, low[j]), high[j])
