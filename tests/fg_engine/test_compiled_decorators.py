"""fg_engine.compiled: a helper serves compiled callers and refuses Python callers by name; python_entry
calls it for tests."""
from __future__ import annotations

import numpy as np
import pytest

from fg_engine.compiled import helper, kernel, python_entry


@helper
def _scaled_sum(values, scale):
    total = 0.0
    for v in values:
        total += v
    return scale * total


@kernel
def _twice_scaled_sum(values):
    return 2.0 * _scaled_sum(values, 3.0)


@kernel(fastmath=False)
def _first(values):
    return values[0]


def test_a_kernel_calls_its_helper_natively() -> None:
    values = np.array([0.5, 1.25, -0.25])
    assert _twice_scaled_sum(values) == 2.0 * 3.0 * 1.5
    assert _first(values) == 0.5


def test_a_helper_called_from_python_raises_a_type_error_naming_it() -> None:
    with pytest.raises(TypeError, match=r"test_compiled_decorators\._scaled_sum is a compiled helper"):
        _scaled_sum(np.ones(2), 1.0)


def test_neither_keeps_a_c_callback_and_a_helper_keeps_no_python_wrapper() -> None:
    assert _twice_scaled_sum.targetoptions["no_cfunc_wrapper"] is True
    assert _scaled_sum.targetoptions["no_cpython_wrapper"] is True
    assert "no_cpython_wrapper" not in _twice_scaled_sum.targetoptions


def test_python_entry_passes_the_arguments_and_returns_the_result() -> None:
    values = np.array([0.5, 1.25, -0.25])
    assert python_entry(_scaled_sum)(values, 3.0) == 3.0 * 1.5
