"""The fused expected-free-energy kernel (numba; packed layout in fused_planner.py).

Policies are enumerated first step slowest, so consecutive policies share a prefix of steps: each
policy restarts from the state and running sum after the last step it shares with the previous
one. Within a step whose input state is shared (the same prefix), a transition's prediction depends
only on that step's action of its controls, and a modality's outcome only on its dependencies'
predictions: both are cached per action (a stamp per step invalidates the caches whenever the step's
input state changes). A modality over dependencies (d0, rest) caches M[o, i0] = sum_rest A[o, i0,
rest] w_rest per action of the rest, so each policy pays n_outcomes x |d0| instead of the table.

At the last step nothing is rolled further, so a transition whose target only feeds modalities
over that target alone (each unreduced) is folded into them: q(o) = (A B_c) w and E_q[H[A]] =
(H[A] B_c) w from the step's parent weights w, with the tables A B_c packed once
(fused_planner.PackedPlanner._pack_folds), instead of predicting the target (|target| x |w| products) and then
its outcomes (|o| x |target|). It is taken only where it costs fewer products; it reorders sums
(the same value up to rounding).

Its scratch buffers (`EfeScratch`) are allocated once per packed planner with numpy, not in the
kernel: each allocation kind in a kernel (np.empty of 1 to 4 dimensions, np.full, np.ones, ...)
compiles one more numba implementation on a fresh machine, about a second in all.
"""
from __future__ import annotations

import numpy as np

from fg_engine.compiled import kernel
from fg_engine.discrete.fused_kernels import NONE, copy_into, joint_weights
from fg_engine.discrete.tensors import MINVAL

#: modalities whose other dependencies take more joint actions than this are not cached
MAX_KEYS = 256


@kernel(fastmath=True, prototype=("F1 I3 I1 I1 I1 I1 I1 I2 I2 I1 F1 I1 I1 I1 I1 I1 I1 I2 I2 I2 I1 I1 F1 F1 F1 I1 "
                                  "b b I2 I2 F1 F1 I1 F1 F1 F1 I1 F4 I3 F4 F4 I3 F2 F1 F2"))
def neg_efe(q0, policy_cols, t_target_start, t_target_size, t_par_start, t_par_len, t_npar, t_dstart,
            t_dsize, t_b_start, b_flat, t_ncols, a_start, a_tstride, a_nobs, a_len, a_ndeps, a_dstart, a_dsize,
            a_dtrans, h_start, h_tstride, h_flat, a_flat, c_flat, c_start, use_utility, use_info, fold, f_start,
            f_flat, out, keys, q, w, qo, stamp, pred, pred_stamp, mcache, hcache, m_stamp, q_after, g_after, wt):
    """neg_efe per policy (pymdp's form): roll every transition forward under the policy's
    actions (mean-field over its parents), predict each modality's outcomes, and sum
    qo . C[t] (utility) and H[qo] - E_q[H[A]] (state information gain) over steps and modalities.

    policy_cols: (P, T, R) flat control index of each transition at each policy step (t_ncols[r]
    values). b_flat[t_b_start[r] + (c * n_target + s) * n_par_configs + j]: B of transition r.
    a_flat[a_start[m] + t * a_tstride[m] + o * a_len[m] + j]: A of modality m at step t over its
    dependencies (blocks a_dstart, a_dsize; a_dtrans their transitions); the stride is 0 unless the
    table was contracted over policy-independent factors for each step; h_flat its column
    entropies, laid out alike; c_flat[c_start[m] + t * a_nobs[m] + o]: its preferences at step t.
    fold (T, R + M): whether each transition (r), then each modality (R + m), is folded at step
    t (the last only, see the module docstring; a table rather than a test of t, so that the
    compiler does not duplicate the step's loops for it). f_flat[f_start[m, 0] + (c * n_obs + o) *
    n_par_configs + j]: (A B_c)[o, j] of a folded modality m under its transition's action c;
    f_flat[f_start[m, 1] + c * n_par_configs + j]: (H[A] B_c)[j].
    keys .. wt: the scratch buffers of an `EfeScratch` (EfeScratch.buffers()).
    """
    num_policies, horizon, num_trans = policy_cols.shape
    num_mod = a_start.shape[0]
    for t in range(horizon):                 # the stamps start afresh: nothing cached yet
        stamp[t], g_after[t] = 0, 0.0
        for r in range(pred_stamp.shape[1]):
            for c in range(pred_stamp.shape[2]):
                pred_stamp[t, r, c] = -1
        for m in range(m_stamp.shape[1]):
            for k in range(m_stamp.shape[2]):
                m_stamp[t, m, k] = -1
    for p in range(num_policies):
        t0 = 0
        if p > 0:
            while t0 < horizon:
                same = True
                for r in range(num_trans):
                    if policy_cols[p, t0, r] != policy_cols[p - 1, t0, r]:
                        same = False
                        break
                if not same:
                    break
                t0 += 1
        if t0 == horizon:
            out[p] = g_after[horizon - 1]
            continue
        if t0 == 0:
            copy_into(q0, q)
            total = 0.0
        else:
            copy_into(q_after[t0 - 1], q)
            total = g_after[t0 - 1]
        for t in range(t0, horizon):
            if t > t0:
                stamp[t] += 1                # this step's input state is new
            for r in range(num_trans):
                c = policy_cols[p, t, r]
                if fold[t, r]:                       # only its parents' weights, before q changes
                    jpn = joint_weights(q, t_dstart[r], t_dsize[r], NONE, t_npar[r], w)
                    for j in range(jpn):
                        wt[r, j] = w[j]
                    continue
                if pred_stamp[t, r, c] != stamp[t]:
                    jpn = joint_weights(q, t_dstart[r], t_dsize[r], NONE, t_npar[r], w)
                    base = t_b_start[r] + c * t_target_size[r] * jpn
                    for s in range(t_target_size[r]):
                        acc = 0.0
                        row = base + s * jpn
                        for j in range(jpn):
                            acc += b_flat[row + j] * w[j]
                        pred[t, r, c, s] = acc
                    pred_stamp[t, r, c] = stamp[t]
            for r in range(num_trans):           # every prediction is made before q changes
                if fold[t, r]:
                    continue
                c, start = policy_cols[p, t, r], t_target_start[r]
                for s in range(t_target_size[r]):
                    q[start + s] = pred[t, r, c, s]
            for m in range(num_mod):
                jn, no = a_len[m], a_nobs[m]
                if fold[t, num_trans + m]:
                    r = a_dtrans[m, 0]
                    jpn, c = t_par_len[r], policy_cols[p, t, r]
                    f0, hf0 = f_start[m, 0] + c * no * jpn, f_start[m, 1] + c * jpn
                    for o in range(no):
                        acc = 0.0
                        for j in range(jpn):
                            acc += f_flat[f0 + o * jpn + j] * wt[r, j]
                        qo[o] = acc
                    expected_h = 0.0
                    for j in range(jpn):
                        expected_h += f_flat[hf0 + j] * wt[r, j]
                else:
                    a0, h0 = a_start[m] + t * a_tstride[m], h_start[m] + t * h_tstride[m]
                    # outer key: the actions of the transitions of dependencies 1.. (slot 0, always
                    # recomputed, for a modality with too many of them)
                    key = 0
                    if keys[m] > 0:
                        for b in range(1, a_ndeps[m]):
                            rb = a_dtrans[m, b]
                            key = key * t_ncols[rb] + policy_cols[p, t, rb]
                    inner, s0 = (a_dsize[m, 0], a_dstart[m, 0]) if a_ndeps[m] > 0 else (1, -1)
                    if keys[m] == 0 or m_stamp[t, m, key] != stamp[t]:
                        rest = joint_weights(q, a_dstart[m], a_dsize[m], np.int64(1), max(a_ndeps[m] - 1, 0), w)
                        for i in range(inner):
                            for o in range(no):
                                acc = 0.0
                                row = a0 + o * jn + i * rest
                                for k in range(rest):
                                    acc += a_flat[row + k] * w[k]
                                mcache[t, m, key, o * inner + i] = acc
                            acc = 0.0
                            for k in range(rest):
                                acc += h_flat[h0 + i * rest + k] * w[k]
                            hcache[t, m, key, i] = acc
                        m_stamp[t, m, key] = stamp[t]
                    expected_h = 0.0
                    for i in range(inner):
                        expected_h += hcache[t, m, key, i] * (q[s0 + i] if s0 >= 0 else 1.0)
                    for o in range(no):
                        acc = 0.0
                        for i in range(inner):
                            acc += mcache[t, m, key, o * inner + i] * (q[s0 + i] if s0 >= 0 else 1.0)
                        qo[o] = acc
                entropy = 0.0
                utility = 0.0
                for o in range(no):
                    entropy -= qo[o] * np.log(max(qo[o], MINVAL))
                    utility += qo[o] * c_flat[c_start[m] + t * no + o]
                if use_info:
                    total += entropy - expected_h
                if use_utility:
                    total += utility
            if t < horizon - 1:
                copy_into(q, q_after[t])
            g_after[t] = total
        out[p] = total


class EfeScratch:
    """The buffers `neg_efe` works in, sized for one packed planner (numbers of states n,
    transitions R, modalities M, horizon T):

    keys (M,): joint actions of each modality's dependencies after the first (0: not cached, more
    than MAX_KEYS); q (n,); w (largest parent or dependency table,); qo (most outcomes,);
    stamp (T,); pred (T, R, most joint controls, largest target) and pred_stamp (T, R, most joint
    controls); mcache (T, M, most keys, outcomes x first dependency), hcache (T, M, most keys,
    largest first dependency) and m_stamp (T, M, most keys); q_after (T, n); g_after (T,); wt (R,
    largest parent table): the parent weights of the transitions folded at the last step.
    """

    def __init__(self, n: int, horizon: int, t_par_len, t_ncols, t_target_size, a_len, a_nobs, a_ndeps, a_dsize,
                 a_dtrans) -> None:
        num_trans, num_mod = len(t_par_len), len(a_len)
        keys = np.ones(num_mod, dtype=np.int64)
        for m in range(num_mod):
            for b in range(1, a_ndeps[m]):
                keys[m] *= t_ncols[a_dtrans[m, b]]
            if keys[m] > MAX_KEYS:
                keys[m] = 0                  # not cached: recomputed for every policy
        inner = [a_dsize[m, 0] if a_ndeps[m] > 0 else 1 for m in range(num_mod)]
        top = lambda values: int(max([1, *values]))  # noqa: E731
        max_cols, max_target, max_keys = top(t_ncols), top(t_target_size), top(keys)
        self.keys = keys
        self.q, self.w, self.qo = np.empty(n), np.empty(top([*t_par_len, *a_len])), np.empty(top(a_nobs))
        self.stamp = np.zeros(horizon, dtype=np.int64)
        self.pred = np.empty((horizon, num_trans, max_cols, max_target))
        self.pred_stamp = np.full((horizon, num_trans, max_cols), -1, dtype=np.int64)
        self.mcache = np.empty((horizon, num_mod, max_keys, top([o * i for o, i in zip(a_nobs, inner)])))
        self.hcache = np.empty((horizon, num_mod, max_keys, top(inner)))
        self.m_stamp = np.full((horizon, num_mod, max_keys), -1, dtype=np.int64)
        self.q_after, self.g_after = np.empty((horizon, n)), np.zeros(horizon)
        self.wt = np.empty((num_trans, top(t_par_len)))

    def buffers(self) -> tuple:
        """neg_efe's scratch arguments, in its order."""
        return (self.keys, self.q, self.w, self.qo, self.stamp, self.pred, self.pred_stamp, self.mcache, self.hcache,
                self.m_stamp, self.q_after, self.g_after, self.wt)
