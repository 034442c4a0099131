"""Shared numba primitives of the fused plan: the Gauss-Newton accumulation of one factor's dense
linearisation into (H, g), and the Hamilton product on scalars (no heap arrays)."""
from __future__ import annotations

from fg_engine.compiled import helper, kernel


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


@kernel
def _qmul_t(pw, px, py, pz, qw, qx, qy, qz):
    """Hamilton product p * q on scalars: the numba twin of models.quaternion.multiply, tested equal to
    it in tests/models/test_quaternion.py."""
    return (pw * qw - px * qx - py * qy - pz * qz, pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx, pw * qz + px * qy - py * qx + pz * qw)
