"""The static sparse LU against numpy's dense solve, and its per-pattern cache."""
import numpy as np

from fg_engine.continuous.sparse_lu import clear_pattern, factor_symbolically, mark_block, sparse_lu_solve, \
    symbolic_lu


def _system(rng, n=40, blocks=12):
    pattern = np.zeros((n, n), bool)
    for _ in range(blocks):
        mark_block(pattern, rng.choice(n, size=rng.integers(2, 6), replace=False))
    A = np.where(pattern, rng.normal(size=(n, n)), 0.0)
    A = A + A.T + np.diag(np.full(n, 2.0 * n))             # diagonally dominant: no pivoting needed
    return pattern, A


def test_the_sparse_solve_equals_a_dense_solve_on_random_patterns():
    rng = np.random.default_rng(0)
    for _ in range(20):
        pattern, A = _system(rng)
        b = rng.normal(size=len(A))
        lu = symbolic_lu(pattern)
        work, rhs, x = A.copy(), b.copy(), np.zeros(len(A))
        sparse_lu_solve(work, rhs, x, lu["lower_ptr"], lu["lower_idx"], lu["upper_ptr"], lu["upper_runs"])
        np.testing.assert_allclose(x, np.linalg.solve(A, b), rtol=1e-12, atol=1e-14)
        clear_pattern(work, lu["flat"])
        assert not work.any()                               # every entry the solve wrote is cleared


def test_a_pattern_is_factored_once_per_process_and_equal_patterns_share_it():
    rng = np.random.default_rng(1)
    pattern, _ = _system(rng)
    first = symbolic_lu(pattern)
    assert symbolic_lu(pattern.copy()) is first
    fresh = factor_symbolically(pattern)
    assert all(np.array_equal(first[k], fresh[k]) for k in fresh)
    other = pattern.copy()
    other[0, -1] = other[-1, 0] = not pattern[0, -1]
    assert symbolic_lu(other) is not first
