"""numba kernels of a planner's policy posterior and of drawing a policy from it (PolicyPlanner).

policy_posterior: logits = gamma * neg_efe + ln E, q(pi) = softmax(logits),
ln p(pi) = logits - ln sum exp(logits - max) - max, and each control's first-step marginal
q(u_c = k) = sum of q(pi) over the policies whose first action on c is k.
draw_policy: the policy numpy's `Generator.choice(len(p), p=p)` draws for its uniform u, with
p = softmax(alpha ln max(q, eps)): the first index whose cumulative sum of p, divided by its last
entry, exceeds u (numpy's searchsorted on the right).
Both normalise with `fused_kernels.softmax_block`, the one compiled softmax. Each is one compiled
call in place of a dozen numpy calls, which were a third of a small agent's cycle (about 50 us of
150 us with four policies per control).
"""
from __future__ import annotations

import numpy as np

from fg_engine.compiled import kernel
from fg_engine.discrete.fused_kernels import NONE, softmax_block
from fg_engine.discrete.tensors import MINVAL


@kernel(prototype="F1 F1 f I2 I1 F1 F1 F1")
def policy_posterior(neg_efe, log_prior, gamma, first, starts, q, log_p, marginals):
    """neg_efe, log_prior (P,); first (P, C): each policy's first action per control; starts (C,):
    each control's offset in marginals (sum of control sizes,); out: q, log_p (P,), marginals."""
    n = neg_efe.shape[0]
    for i in range(n):
        log_p[i] = gamma * neg_efe[i] + log_prior[i]
    top, total = softmax_block(log_p, q, NONE, n)
    log_total = np.log(total)
    for i in range(n):
        log_p[i] = log_p[i] - log_total - top
    for k in range(marginals.shape[0]):
        marginals[k] = 0.0
    for c in range(first.shape[1]):
        for i in range(n):
            marginals[starts[c] + first[i, c]] += q[i]


@kernel(prototype="F1 f f F1")
def draw_policy(q, alpha, u, p):
    """The index drawn for the uniform u in [0, 1) (see the module docstring); -1 when q holds a
    NaN or nothing positive (no distribution to draw from). p: scratch of q's length (an
    allocation here would compile numba's np.empty as well, a tenth of a second on a fresh machine)."""
    n = q.shape[0]
    for i in range(n):
        value = q[i]
        if value != value:
            return -1
        p[i] = alpha * np.log(value if value > MINVAL else MINVAL)
    softmax_block(p, p, NONE, n)
    running = 0.0
    for i in range(n):
        running += p[i]
        p[i] = running
    last = p[n - 1]
    if not (np.isfinite(last) and last > 0.0):
        return -1
    for i in range(n):
        if p[i] / last > u:
            return i
    return n - 1
