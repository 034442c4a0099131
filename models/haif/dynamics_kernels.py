"""numba kernel of the lowered dynamics factors x' ~ N(sum of forces, 1/pi) (models.haif.lowering_dynamics).

Per factor, the forces' f and df/dz (z = [x, sources]) are summed as DynamicsFactor.flow sums
them, eps = x' - f, J = [I | -df/dz], accumulated into (H, g) with its identity block written
out. Force codes and their parameters (par, from the force's offset): ATTRACTOR: gain, max_speed, set-point (d), weights (d),
coupling N (d, total) (the mask in `mask`, at the set-point's entries); LIMIT: gain, gamma, lower (d), upper (d); REST: none;
HEADING: gain, set-point (3), weights (3); SEGMENT: gain, gamma, s, inside, point (3), normal (3) (its one
source is the other end of the segment). The same equations as fg_engine.continuous.forces,
models.haif.base.HeadingGoal and models.haif.obstacle_force.SegmentRepulsor.
"""
from __future__ import annotations

import numpy as np

from fg_engine.angles import wrap_compiled
from fg_engine.compiled import helper, kernel
from models.haif.obstacle_force import FLOOR

ATTRACTOR, LIMIT, REST, HEADING, SEGMENT = 0, 1, 2, 3, 4


@helper
def _attractor(X, o, par, mask, sources, s0, s1, x_off, dim, nz, f, Jz, pull, d_pull, projected):
    """Adds into f[:dim], Jz[:dim, :nz]; pull, d_pull and projected: scratch (whole arrays are
    passed and indexed: a slice per call costs reference counting)."""
    gain, max_speed = par[o], par[o + 1]
    w, sp = o + 2 + dim, o + 2
    if gain == 0.0:
        return
    any_weight = False
    for i in range(dim):
        if par[w + i] != 0.0:
            any_weight = True
    if not any_weight:
        return
    total = 0
    for r in range(s0, s1):
        total += sources[r, 1]
    n_off = o + 2 + 2 * dim
    for i in range(dim):
        for c in range(nz):
            d_pull[i, c] = 0.0
    norm2 = 0.0
    for i in range(dim):
        goal = par[sp + i] if mask[sp + i] else 0.0
        col = 0
        for r in range(s0, s1):
            src_off, src_dim, zcol = sources[r, 0], sources[r, 1], sources[r, 2]
            for c in range(src_dim):
                coupling = par[n_off + i * total + col + c]
                goal += coupling * X[src_off + c]
                d_pull[i, zcol + c] += gain * par[w + i] * coupling
            col += src_dim
        scale = gain * par[w + i]
        pull[i] = scale * (goal - X[x_off + i])
        d_pull[i, i] -= scale
        norm2 += pull[i] * pull[i]
    norm = np.sqrt(norm2)
    if norm > max_speed:
        ratio = max_speed / norm
        for i in range(dim):
            for c in range(nz):
                acc = 0.0
                for k in range(dim):
                    acc += ((1.0 if i == k else 0.0) - pull[i] * pull[k] / norm2) * d_pull[k, c]
                projected[i, c] = ratio * acc
        for i in range(dim):
            f[i] += ratio * pull[i]
            for c in range(nz):
                Jz[i, c] += projected[i, c]
    else:
        for i in range(dim):
            f[i] += pull[i]
            for c in range(nz):
                Jz[i, c] += d_pull[i, c]


@helper
def _limit(X, o, par, x_off, dim, f, Jz):
    gain, gamma = par[o], par[o + 1]
    for i in range(dim):
        x = X[x_off + i]
        for limit, zeta in ((par[o + 2 + i], -1.0), (par[o + 2 + dim + i], 1.0)):
            distance = abs(limit - x)
            if np.isfinite(limit) and distance < gamma:
                d = max(distance, 1e-9)
                f[i] += gain * zeta * (1.0 / gamma - 1.0 / d)
                Jz[i, i] += gain * zeta * (-np.sign(limit - x)) / d ** 2


@helper
def _heading(X, o, par, x_off, f, Jz):
    gain = par[o]
    for i in range(3):
        error = par[o + 1 + i] - X[x_off + i]
        if i == 2:
            error = wrap_compiled(error)
        f[i] += gain * par[o + 4 + i] * error
        Jz[i, i] += -gain * par[o + 4 + i]


@helper
def _segment(X, o, par, x_off, other_off, other_col, f, Jz):
    gain, gamma, s, inside = par[o], par[o + 1], par[o + 2], par[o + 3]
    sign = -1.0 if inside != 0.0 else 1.0
    d = 0.0
    for i in range(3):
        p = (1.0 - s) * X[x_off + i] + s * X[other_off + i]
        d += par[o + 7 + i] * sign * (par[o + 4 + i] - p)
    d = max(d, FLOOR * gamma)
    if d >= gamma:
        return
    g = (1.0 / gamma - 1.0 / d) / d ** 2
    dg = -2.0 / (gamma * d ** 3) + 3.0 / d ** 4
    lever = 1.0 - s
    for i in range(3):
        f[i] += lever * gain * g * par[o + 7 + i]
        for k in range(3):
            d_force = lever * gain * dg * par[o + 7 + i] * par[o + 7 + k]
            Jz[i, k] += -sign * d_force * (1.0 - s)
            Jz[i, other_col + k] += -sign * d_force * s


@helper
def _accumulate_dynamics(H, g, Jz, cols, c0, pi, p0, eps, dim, nz, live):
    """J = [I | -Jz[:dim, :nz]] over the slots cols[c0:] (x' first, then z = [x, sources]):
    H += J^T Pi J and g += J^T Pi eps (Pi = pi[p0:p0 + dim]), with the identity block written
    out (the products by its zeros skipped). A column of Jz that is zero in every row adds only
    zeros, which leave H and g as they are (neither ever holds -0.0): it is skipped while every
    number involved is finite (a zero times an infinity would add NaN). live (>= nz,): scratch (1.0: live)."""
    finite = True
    for i in range(dim):
        if not (np.isfinite(eps[i]) and np.isfinite(pi[p0 + i])):
            finite = False
    for a in range(nz):
        live[a] = 0.0
        for i in range(dim):
            value = Jz[i, a]
            if value != 0.0:
                live[a] = 1.0
                if not np.isfinite(value):
                    finite = False
    if not finite:
        for a in range(nz):
            live[a] = 1.0
    for i in range(dim):
        s = cols[c0 + i]
        if s >= 0:
            H[s, s] += pi[p0 + i]
            g[s] += pi[p0 + i] * eps[i]
    for a in range(nz):
        sa = cols[c0 + dim + a]
        if sa < 0 or live[a] == 0.0:
            continue
        acc = 0.0
        for i in range(dim):
            acc -= Jz[i, a] * pi[p0 + i] * eps[i]
        g[sa] += acc
        for i in range(dim):                  # the x' x z blocks: -Pi Jz and its transpose
            s = cols[c0 + i]
            if s >= 0:
                value = -pi[p0 + i] * Jz[i, a]
                H[s, sa] += value
                H[sa, s] += value
        for b in range(nz):
            sb = cols[c0 + dim + b]
            if sb < 0 or live[b] == 0.0:
                continue
            acc = 0.0
            for i in range(dim):
                acc += Jz[i, a] * pi[p0 + i] * Jz[i, b]
            H[sa, sb] += acc


def dynamics_scratch(fac: np.ndarray) -> tuple:
    """dynamics_terms' scratch for the factors fac (K, 8): f, Jz, eps, pull, d_pull, projected
    (rows = the largest dim, width = the largest column count) and live (width,)."""
    rows = max([1] + fac[:, 1].tolist())
    width = max([0] + fac[:, 5].tolist())
    return (np.empty(rows), np.empty((rows, width)), np.empty(rows), np.empty(rows), np.empty((rows, width)),
            np.empty((rows, width)), np.empty(width))


@helper
def _force_exists(frc, par, force_on, j, dim):
    if not force_on[j]:
        return False
    if frc[j, 0] != ATTRACTOR:
        return True
    o = frc[j, 1]
    if par[o] == 0.0:
        return False
    for i in range(dim):
        if par[o + 2 + dim + i] != 0.0:
            return True
    return False


@kernel(prototype="I2 I2 F1 B1 B1")
def factor_activity(fac, frc, par, force_on, active):
    """active (K,) <- whether each factor has a force that exists this tick (DynamicsFactor.active)."""
    for k in range(fac.shape[0]):
        active[k] = False
        for j in range(fac[k, 2], fac[k, 2] + fac[k, 3]):
            if _force_exists(frc, par, force_on, j, fac[k, 1]):
                active[k] = True
                break


@kernel(prototype="F2 F1 F1 I2 I1 F1 I2 F1 B1 I2 B1 B1 F1 F2 F1 F1 F2 F2 F1")
def dynamics_terms(H, g, X, fac, cols, pi, frc, par, mask, sources, force_on, enabled, f_scratch, Jz_scratch,
                   eps_scratch, pull_scratch, d_pull_scratch, projected_scratch, live_scratch):
    """fac (K, 8) per factor: X offset of x, dim, first force, force count, first column slot in
    `cols`, column count (x', x, sources), offset of its precision in pi, -; cols: the slot of
    every column (-1: not updated); frc (F, 4) per force: code, parameter offset, first and last+1
    source row; sources (S, 3): X offset, dim, column in z (x is z's first block); force_on (F,):
    whether the force exists this tick (set by the caller for forces with per-tick state);
    enabled (K,): factors the kernel takes. The scratch buffers (`dynamics_scratch(fac)`) come
    from the caller: an allocation here costs each call, and compiles numba's np.empty on a
    fresh machine."""
    for k in range(fac.shape[0]):
        if not enabled[k]:
            continue
        x_off, dim, f0, nf, c0, nc, p0 = fac[k, 0], fac[k, 1], fac[k, 2], fac[k, 3], fac[k, 4], fac[k, 5], fac[k, 6]
        nz = nc - dim
        f, Jz = f_scratch, Jz_scratch
        active = False
        for j in range(f0, f0 + nf):
            code, o, s0, s1 = frc[j, 0], frc[j, 1], frc[j, 2], frc[j, 3]
            if not _force_exists(frc, par, force_on, j, dim):
                continue
            if not active:                    # cleared at the first force that exists (most do not)
                for i in range(dim):
                    f[i] = 0.0
                    for c in range(nz):
                        Jz[i, c] = 0.0
            if code == ATTRACTOR:
                _attractor(X, o, par, mask, sources, s0, s1, x_off, dim, nz, f, Jz, pull_scratch, d_pull_scratch,
                           projected_scratch)
            elif code == LIMIT:
                _limit(X, o, par, x_off, dim, f, Jz)
            elif code == HEADING:
                _heading(X, o, par, x_off, f, Jz)
            elif code == SEGMENT:
                _segment(X, o, par, x_off, sources[s0 + 1, 0], sources[s0 + 1, 2], f, Jz)
            active = True
        if not active:
            continue
        eps = eps_scratch
        for i in range(dim):
            eps[i] = X[x_off + dim + i] - f[i]
        _accumulate_dynamics(H, g, Jz, cols, c0, pi, p0, eps, dim, nz, live_scratch)
