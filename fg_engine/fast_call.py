"""Calling a numba kernel without the dispatcher's per-call type resolution.

A fused plan calls its kernels several times per control tick with arguments whose types never
change (its own packed arrays). The dispatcher resolves the argument types on every call (about
0.15 us per argument); `FastCall` lets the first call go through the dispatcher (which compiles
or loads the overload from the cache), then calls that overload's entry point directly. The
entry point does NOT check its arguments: an array of another dtype or layout (a strided view
where the first call passed a contiguous one) is read as if it had the first call's type, so
every call must pass exactly the types of the first (callers convert what they do not own).
"""
from __future__ import annotations

import numba


class FastCall:
    """kernel(*args) through the entry point of the overload the first call used."""

    def __init__(self, kernel) -> None:
        self.kernel = kernel
        self.entry = None

    def __call__(self, *args):
        result = self.kernel(*args)
        signature = tuple(numba.typeof(a) for a in args)
        overload = self.kernel.overloads.get(signature)
        if overload is not None:
            self.entry = overload.entry_point
            self.__class__ = _resolved(self.entry)
        return result


_RESOLVED: dict = {}


def _resolved(entry) -> type:
    """A FastCall subclass whose __call__ IS `entry`: a built-in function is not bound as a method,
    so calling the instance calls entry(*args) with no Python frame in between (0.2 to 0.4 us of
    the 1 us a call with eight arrays takes; a control tick makes a dozen)."""
    if entry not in _RESOLVED:
        _RESOLVED[entry] = type("ResolvedFastCall", (FastCall,), {"__call__": entry, "__slots__": ()})
    return _RESOLVED[entry]
