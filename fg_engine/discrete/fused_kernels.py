"""numba kernels of a fused discrete plan (see `packing.py` for the packed layout).

Beliefs of all state factors live in one vector `q` (factor f at [start[f], start[f] + size[f])).
A table m over d factors is flat in C order over their joint configurations; `dstart[m, b]`,
`dsize[m, b]` locate dependency b's block in `q`. Transitions are packed the same way over their
parents. The kernels are generic (compiled once per dtype signature, cached on disk) and written
as plain loops: array expressions would cost seconds of compile time on a fresh machine; their
scratch vectors are allocated by the caller (each allocation kind in a kernel compiles one more
numba implementation).
"""
from __future__ import annotations

import numpy as np

from fg_engine.compiled import helper, kernel

#: the index 0 as a plain int64: a literal 0 passed to a jitted helper types as Literal[int](0),
#: and each literal value compiles the helper once more (seconds on a fresh machine)
NONE = np.int64(0)


@helper
def joint_weights(q, starts, sizes, first, count, w):
    """w[j] = prod_b q[starts[b] + i_b(j)] over the C-order configurations j of dependencies
    first .. first + count - 1, built by successive outer products (sequential memory access, no
    index table). Returns the number of configurations."""
    n = 1
    w[0] = 1.0
    for b in range(first, first + count):
        size, start = sizes[b], starts[b]
        for k in range(n - 1, -1, -1):
            base = w[k]
            for i in range(size - 1, -1, -1):
                w[k * size + i] = base * q[start + i]
        n *= size
    return n


@kernel(prototype="F1 F1 I1 I1 I1 I2 I2 F1 i I1 F1 F1")
def add_messages(q, ll, mod_start, mod_len, mod_ndeps, dstart, dsize, out, target, factor_of, wpre, wpost):
    """out[i] += sum over tables m of E_{q(other deps)}[ln T_m] at each belief entry i of each
    dependency (target >= 0: only the entries of that factor). mod_len[m] = 0 skips table m.

    For dependency a the table splits as (pre, i_a, post) in C order, so its message is
    sum_pre w_pre sum_post T[pre, i, post] w_post with w the joint weights of the deps before and
    after a: d passes over the table instead of a product over the other deps per entry."""
    for m in range(mod_start.shape[0]):
        if mod_len[m] == 0:
            continue
        nd, base = mod_ndeps[m], mod_start[m]
        for a in range(nd):
            start_a, n_a = dstart[m, a], dsize[m, a]
            if target >= 0 and factor_of[start_a] != target:
                continue
            n_pre = joint_weights(q, dstart[m], dsize[m], NONE, a, wpre)
            n_post = joint_weights(q, dstart[m], dsize[m], a + 1, nd - a - 1, wpost)
            for pre in range(n_pre):
                w = wpre[pre]
                row = base + pre * n_a * n_post
                for i in range(n_a):
                    acc = 0.0
                    r = row + i * n_post
                    for post in range(n_post):
                        acc += ll[r + post] * wpost[post]
                    out[start_a + i] += w * acc


@helper
def softmax_block(x, q, start, size):
    """q[start:start + size] <- softmax(x[start:start + size]) (q may be x); returns (max x,
    sum of exp(x - max)): ln sum exp(x) = ln(sum) + max."""
    top = x[start]
    for i in range(start, start + size):
        top = max(top, x[i])
    total = 0.0
    for i in range(start, start + size):
        q[i] = np.exp(x[i] - top)
        total += q[i]
    for i in range(start, start + size):
        q[i] /= total
    return top, total


@helper
def copy_into(src, dst):
    """dst[:] = src as a loop (array expressions cost seconds of compile time)."""
    for i in range(src.shape[0]):
        dst[i] = src[i]


@kernel(prototype="F1 F1 I1 I1 I1 I2 I2 I1 I1 I1 i F1 F1 F1 F1")
def parallel_fixed_point(log_prior, ll, mod_start, mod_len, mod_ndeps, dstart, dsize, f_start, f_size, factor_of,
                         num_iter, q, wpre, wpost, msg):
    """pymdp's schedule: q uniform, then num_iter simultaneous updates q = softmax(ln D + messages)
    (msg: scratch of q's length)."""
    for f in range(f_start.shape[0]):
        for i in range(f_start[f], f_start[f] + f_size[f]):
            q[i] = 1.0 / f_size[f]
    for _ in range(num_iter):
        copy_into(log_prior, msg)
        add_messages(q, ll, mod_start, mod_len, mod_ndeps, dstart, dsize, msg, np.int64(-1), factor_of, wpre, wpost)
        for f in range(f_start.shape[0]):
            softmax_block(msg, q, f_start[f], f_size[f])


@kernel(prototype="F1 F1 I1 I1 I1 I2 I2 I1 I1 I1 i f F1 F1 F1 F1 F1")
def coordinate_ascent(log_prior, ll, mod_start, mod_len, mod_ndeps, dstart, dsize, f_start, f_size, factor_of,
                      max_sweeps, tol, q, wpre, wpost, msg, old):
    """Sequential mean-field updates from the current q until the largest change is below tol
    (msg, old: scratch of q's length). Returns the number of sweeps run."""
    n = q.shape[0]
    for sweep in range(max_sweeps):
        copy_into(q, old)
        for f in range(f_start.shape[0]):
            copy_into(log_prior, msg)
            add_messages(q, ll, mod_start, mod_len, mod_ndeps, dstart, dsize, msg, f, factor_of, wpre, wpost)
            softmax_block(msg, q, f_start[f], f_size[f])
        largest = 0.0
        for i in range(n):
            largest = max(largest, abs(q[i] - old[i]))
        if largest < tol:
            return sweep + 1
    return max_sweeps


@kernel(fastmath=True, prototype=(
    "F1 I1 I1 I1 I1 I1 I2 I2 I1 F1 I1 I1 I1 F1 I1 F1 I1 I1 I1 I2 I2 I1 I1 I1 I1 I1 I1 i F1 F1 F1 F1 F1"))
def reduce_free(q0, free_r, t_target_start, t_target_size, t_par_len, t_npar, t_dstart, t_dsize, t_b_start,
                b_flat, r_mod, r_nobs, r_table_start, r_table_flat, r_h_start, r_h_flat, r_map_start, r_len,
                config_of, r_fdstart, r_fdsize, r_nfree, a_start, a_tstride, a_len, h_start, h_tstride,
                horizon, a_flat, h_flat, q, qn, w):
    """Per step t, roll the policy-independent transitions free_r forward (their only action is 0)
    and contract each reduced modality i (r_mod[i]) over its policy-independent states:
    A[o, k] = sum_f A_full[o, config_of[k * F + f]] w[f] over the F joint configurations f of its
    free states (w their joint weights, from their blocks r_fdstart, r_fdsize of the rolled q),
    likewise its column entropies, into a_flat / h_flat at step t. q, qn: scratch of q0's length;
    w: scratch of the largest parent table of free_r and of r_len."""
    copy_into(q0, q)
    for t in range(horizon):
        copy_into(q, qn)
        for k in range(free_r.shape[0]):
            r = free_r[k]
            jpn = joint_weights(q, t_dstart[r], t_dsize[r], NONE, t_npar[r], w)
            for s in range(t_target_size[r]):
                acc = 0.0
                row = t_b_start[r] + s * jpn
                for j in range(jpn):
                    acc += b_flat[row + j] * w[j]
                qn[t_target_start[r] + s] = acc
        copy_into(qn, q)
        for i in range(r_mod.shape[0]):
            m, cols, ms, kept = r_mod[i], r_len[i], r_map_start[i], a_len[r_mod[i]]
            nf = joint_weights(q, r_fdstart[i], r_fdsize[i], NONE, r_nfree[i], w)
            dest, hdest = a_start[m] + t * a_tstride[m], h_start[m] + t * h_tstride[m]
            for k in range(kept):
                at = ms + k * nf
                for o in range(r_nobs[i]):
                    row = r_table_start[i] + o * cols
                    acc = 0.0
                    for f in range(nf):
                        acc += r_table_flat[row + config_of[at + f]] * w[f]
                    a_flat[dest + o * kept + k] = acc
                acc = 0.0
                for f in range(nf):
                    acc += r_h_flat[r_h_start[i] + config_of[at + f]] * w[f]
                h_flat[hdest + k] = acc
