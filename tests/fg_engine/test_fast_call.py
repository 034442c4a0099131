"""FastCall: the first call through numba's dispatcher, later ones straight into its overload."""
from __future__ import annotations

import numpy as np

from fg_engine.compiled import kernel
from fg_engine.fast_call import FastCall


@kernel
def _weighted(values, weights, out):
    total = 0.0
    for i in range(values.shape[0]):
        out[i] = values[i] * weights[i]
        total += out[i]
    return total


def test_later_calls_go_straight_to_the_first_calls_overload_with_the_same_results() -> None:
    call = FastCall(_weighted)
    values, weights, out = np.array([1.0, 2.0, 3.0]), np.array([0.5, -1.0, 2.0]), np.zeros(3)
    assert call(values, weights, out) == 4.5
    np.testing.assert_array_equal(out, [0.5, -2.0, 6.0])
    assert isinstance(call, FastCall) and type(call).__call__ is call.entry     # no Python frame left
    assert call(weights, values, out) == _weighted(weights, values, np.zeros(3)) == 4.5
    np.testing.assert_array_equal(out, [0.5, -2.0, 6.0])
    other = FastCall(_weighted)                     # a second owner of the same kernel shares the class
    other(values, weights, out)
    assert type(other) is type(call)
