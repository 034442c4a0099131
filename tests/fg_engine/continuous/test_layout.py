"""LevelLayout: the means of a level's Gaussians as views of one array, re-bound after a replacement."""
import numpy as np

from fg_engine.continuous.layout import LevelLayout
from fg_engine.replacements import replacements
from fg_engine.variables import Gaussian


def test_a_replaced_mean_is_rebound_at_the_next_check_and_edits_in_place_count_nothing():
    a, b = Gaussian("a", dim=2, order=2), Gaussian("b", dim=3)
    layout = LevelLayout([a, b])
    assert np.shares_memory(a.mean, layout.X) and np.shares_memory(b.mean, layout.X)
    seen = replacements()
    a.mean[1] = [5.0, 6.0]                        # in place: the layout's view, no replacement
    assert replacements() == seen
    np.testing.assert_array_equal(layout.X[2:4], [5.0, 6.0])
    b.set_mean(np.array([1.0, 2.0, 3.0]))         # replaced by a new array
    assert replacements() == seen + 1
    assert not np.shares_memory(b.mean, layout.X)
    layout.check()
    assert np.shares_memory(b.mean, layout.X)
    np.testing.assert_array_equal(layout.X, [0.0, 0.0, 5.0, 6.0, 1.0, 2.0, 3.0])
    after = replacements()
    layout.check()                                # nothing replaced since: no re-bind, no count
    assert replacements() == after


def test_a_check_rebinds_a_mean_another_layout_took_over():
    shared = Gaussian("shared", dim=2)
    first = LevelLayout([shared])
    second = LevelLayout([shared, Gaussian("other", dim=1)])      # binds `shared` to its own array
    assert np.shares_memory(shared.mean, second.X)
    first.check()
    assert np.shares_memory(shared.mean, first.X)
