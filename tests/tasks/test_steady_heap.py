import gc
import weakref

import pytest

from tasks.steady_heap import frozen_heap


class _Node:
    pass


def _cycle():
    a, b = _Node(), _Node()
    a.other, b.other = b, a
    return weakref.ref(a)


def test_the_block_freezes_what_lived_before_it_and_hands_it_back():
    before = _cycle()                       # garbage made before the block: collected by its first pass
    assert gc.get_freeze_count() == 0
    with frozen_heap():
        assert before() is None
        assert gc.get_freeze_count() > 1000     # the interpreter's and the test session's objects
        inside = _cycle()
        gc.collect()
        assert inside() is None             # the loop's own cycles are still collected
    assert gc.get_freeze_count() == 0


def test_an_inner_block_leaves_the_outer_one_frozen_and_an_error_still_unfreezes():
    # The freeze count is not compared for equality: a frozen object that another thread frees
    # (JAX's, in the full suite) leaves the permanent generation and lowers it.
    with pytest.raises(RuntimeError):
        with frozen_heap():
            first = _Node()
            first.other = _Node()
            first.other.other = first
            made_in_outer = weakref.ref(first)
            with frozen_heap():
                del first                   # an inner freeze would have made this cycle permanent
                gc.collect()
                assert made_in_outer() is None
            assert gc.get_freeze_count() > 1000     # the inner block did not unfreeze the outer's
            raise RuntimeError("an episode's failure")
    assert gc.get_freeze_count() == 0
