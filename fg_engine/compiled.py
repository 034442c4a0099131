"""How the project compiles with numba, in one place: `kernel` and `helper` decorators.

`kernel`: a function Python calls (a fused plan's entry points, the queries tests compare with
numpy). numba's on-disk cache (compiled once per machine), and no C-callable wrapper (nothing
takes a kernel's address).

`helper`: a function only compiled code calls; it has no Python wrapper either. The wrapper
unboxes every argument, about a tenth of a second of compile per function with a dozen arrays,
paid on a fresh machine by every helper of a kernel. Called from Python, a helper raises
`TypeError` (numba's own call of a function without that wrapper would crash the interpreter);
`python_entry(helper)` gives tests a compiled function that calls it.

`kernel(prototype="F2 F1 i b")`: the argument types a plan calls the kernel with, one token per
argument: `f`, `i`, `b` a float64, int64 or bool scalar; `F`, `I`, `B` then the number of
dimensions a C-contiguous array of those (`F2`: float64, 2-D), `r` after it read-only. A plan's
prototyped kernels are compiled side by side when it is built (fg_engine.precompile).
"""
from __future__ import annotations

import numba
from numba.core.registry import CPUDispatcher

_COMMON = dict(cache=True, no_cfunc_wrapper=True)


_SCALARS = {"f": numba.float64, "i": numba.int64, "b": numba.boolean}
_ARRAYS = {"F": numba.float64, "I": numba.int64, "B": numba.boolean}


def parse_prototype(prototype: str) -> tuple:
    """The numba argument types of a prototype string (see the module docstring)."""
    types = []
    for token in prototype.split():
        if token in _SCALARS:
            types.append(_SCALARS[token])
            continue
        kind, dims, readonly = token[:1], token[1:].rstrip("r"), token.endswith("r")
        if kind not in _ARRAYS or not dims.isdigit() or int(dims) < 1:
            raise ValueError(f"prototype token {token!r} is not f, i, b or F/I/B with dimensions (and r)")
        types.append(numba.types.Array(_ARRAYS[kind], int(dims), "C", readonly=readonly))
    return tuple(types)


def kernel(function=None, prototype: str | None = None, **options):
    """numba.njit(cache=True, no_cfunc_wrapper=True, **options); bare (`@kernel`) or with options;
    `prototype`: its usual argument types (the dispatcher's `prototype`, for precompile)."""
    signature = None if prototype is None else parse_prototype(prototype)

    def decorate(py_function):
        dispatcher = numba.njit(**_COMMON, **options)(py_function)
        if signature is not None and not numba.config.DISABLE_JIT:
            dispatcher.prototype = signature
        return dispatcher
    return decorate if function is None else decorate(function)


class _Helper(CPUDispatcher):
    """A dispatcher without a Python entry point: compiled callers call it natively."""

    def __call__(self, *args, **kwargs):
        raise TypeError(f"{self.py_func.__module__}.{self.py_func.__qualname__} is a compiled helper without a "
                        f"Python entry point (fg_engine.compiled.helper): call it from compiled code, or "
                        f"through fg_engine.compiled.python_entry")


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


def python_entry(compiled_helper):
    """A compiled function that Python can call, passing its arguments to `compiled_helper` and
    returning its result (for tests of a helper; compiled in the calling process, not cached)."""
    if numba.config.DISABLE_JIT:
        return compiled_helper

    @numba.njit
    def entry(*args):
        return compiled_helper(*args)
    return entry
