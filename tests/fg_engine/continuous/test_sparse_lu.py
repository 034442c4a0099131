"""The static sparse LU against numpy's dense solve, and its per-pattern cache."""
import numpy as np

from fg_engine.compiled import python_entry
from fg_engine.continuous.sparse_lu import clear_pattern, elimination_order, factor_symbolically, mark_block, \
    sparse_lu_solve, symbolic_lu


def _system(rng, n=40, blocks=12):
    pattern = np.zeros((n, n), bool)
    for _ in range(blocks):
        mark_block(pattern, rng.choice(n, size=rng.integers(2, 6), replace=False))
    A = np.where(pattern, rng.normal(size=(n, n)), 0.0)
    A = A + A.T + np.diag(np.full(n, 2.0 * n))             # diagonally dominant: no pivoting needed
    return pattern, A


def test_the_sparse_solve_equals_a_dense_solve_on_random_patterns():
    rng = np.random.default_rng(0)
    solve, clear = python_entry(sparse_lu_solve), python_entry(clear_pattern)
    for _ in range(20):
        pattern, A = _system(rng)
        b = rng.normal(size=len(A))
        lu = symbolic_lu(pattern)
        work, rhs, x = A.copy(), b.copy(), np.zeros(len(A))
        solve(work, rhs, x, lu["lower_ptr"], lu["lower_idx"], lu["upper_ptr"], lu["upper_runs"])
        np.testing.assert_allclose(x, np.linalg.solve(A, b), rtol=1e-12, atol=1e-14)
        clear(work, lu["flat"])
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


def _fill(pattern, order):
    """Entries of the LU of `pattern` eliminated in `order` (indices); runs not merged (gap 0), so
    that only the fill-in is counted."""
    return len(factor_symbolically(pattern[np.ix_(order, order)], gap=0)["flat"])


def test_minimum_degree_eliminates_an_arrowheads_tips_before_its_hub():
    # block 0 is coupled to every other block: eliminated first it fills the whole matrix; with
    # the tips first (each of degree 1), nothing is filled in
    linked = np.zeros((6, 6), bool)
    linked[0, :] = linked[:, 0] = True
    sizes = np.array([1, 2, 1, 1, 1, 1])
    order = elimination_order(linked, sizes)
    # a degree is the neighbours' size, not the block's own: block 1 (size 2) goes first; the
    # hub and the last tip then tie at degree 1, and the earlier block (the hub) goes
    assert order.tolist() == [1, 2, 3, 4, 0, 5]
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    pattern = np.zeros((7, 7), bool)
    pattern[0, :] = pattern[:, 0] = True
    pattern[1:3, 1:3] = True
    np.fill_diagonal(pattern, True)
    scalar = np.concatenate([np.arange(starts[b], starts[b] + sizes[b]) for b in order])
    assert _fill(pattern, scalar) == pattern.sum() < _fill(pattern, np.arange(7)) == 49


def test_minimum_degree_counts_the_fill_in_and_the_sizes_of_the_blocks_left():
    # a path 0 - 1 - 2 - 3 - 4: an end goes first, which leaves its neighbour an end
    linked = np.eye(5, k=1, dtype=bool) | np.eye(5, k=-1, dtype=bool)
    assert elimination_order(linked, np.ones(5, np.int64)).tolist() == [0, 1, 2, 3, 4]
    # a star around 2 whose leaf 4 is heavy: the light leaves first (degree 1 each), then the
    # heavy leaf (its one neighbour, the hub, weighs 1) before the hub (which sees the leaf's 5)
    star = np.zeros((5, 5), bool)
    star[2, :] = star[:, 2] = True
    assert elimination_order(star, np.array([1, 1, 1, 1, 5])).tolist() == [0, 1, 3, 4, 2]
    # block 0 over the cycle 1 - 2 - 3 - 4 - 1: eliminating 1 links 2 and 4 (fill-in), so every
    # block left has degree 3 and the earliest, 0, goes next (without the fill-in 2 would, at 2)
    wheel = np.zeros((5, 5), bool)
    wheel[0, 1:] = wheel[1:, 0] = True
    for a, b in [(1, 2), (2, 3), (3, 4), (4, 1)]:
        wheel[a, b] = wheel[b, a] = True
    assert elimination_order(wheel, np.ones(5, np.int64)).tolist() == [1, 0, 2, 3, 4]
