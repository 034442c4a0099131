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
        if self.entry is None:
            result = self.kernel(*args)
            signature = tuple(numba.typeof(a) for a in args)
            overload = self.kernel.overloads.get(signature)
            if overload is not None:
                self.entry = overload.entry_point
            return result
        return self.entry(*args)
