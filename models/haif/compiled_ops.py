"""A shared numba primitive of the fused plan: the Gauss-Newton accumulation of one factor's dense
linearisation into (H, g) (the Hamilton product on scalars is models.quaternion.multiply_compiled)."""
from __future__ import annotations

from fg_engine.compiled import helper


@helper
def _accumulate(H, g, J, slots, pdiag, eps):
    m, K = J.shape
    for a in range(K):
        sa = slots[a]
        if sa < 0:
            continue
        acc = 0.0
        for i in range(m):
            acc += J[i, a] * pdiag[i] * eps[i]
        g[sa] += acc
        for b in range(K):
            sb = slots[b]
            if sb < 0:
                continue
            acc = 0.0
            for i in range(m):
                acc += J[i, a] * pdiag[i] * J[i, b]
            H[sa, sb] += acc
