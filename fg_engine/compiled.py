"""How the project compiles with numba, in one place: `kernel` and `helper` decorators.

`kernel`: a function Python calls (a fused plan's entry points, the queries tests compare with
numpy). numba's on-disk cache (compiled once per machine), and no C-callable wrapper (nothing
takes a kernel's address).

`helper`: a function only compiled code calls; it has no Python wrapper either. The wrapper
unboxes every argument, about a tenth of a second of compile per function with a dozen arrays,
paid on a fresh machine by every helper of a kernel. Called from Python, a helper raises
`TypeError` (numba's own call of a function without that wrapper would crash the interpreter).
"""
from __future__ import annotations

import numba
from numba.core.registry import CPUDispatcher

_COMMON = dict(cache=True, no_cfunc_wrapper=True)


def kernel(function=None, **options):
    """numba.njit(cache=True, no_cfunc_wrapper=True, **options); bare (`@kernel`) or with options."""
    decorate = numba.njit(**_COMMON, **options)
    return decorate if function is None else decorate(function)


class _Helper(CPUDispatcher):
    """A dispatcher without a Python entry point: compiled callers call it natively."""

    def __call__(self, *args, **kwargs):
        raise TypeError(f"{self.py_func.__module__}.{self.py_func.__qualname__} is a compiled helper without a "
                        f"Python entry point (fg_engine.compiled.helper): call it from compiled code")


def helper(function=None, **options):
    """A function compiled for compiled callers only (no Python or C wrapper), cached on disk."""
    def build(py_function):
        if numba.config.DISABLE_JIT:             # NUMBA_DISABLE_JIT=1: plain Python, as numba.njit gives
            return py_function
        dispatcher = _Helper(py_func=py_function, locals={}, targetoptions=dict(
            nopython=True, no_cpython_wrapper=True, no_cfunc_wrapper=True, **options))
        dispatcher.enable_caching()
        return dispatcher
    return build if function is None else build(function)
