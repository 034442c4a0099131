"""Parameters of factors and forces bound to a fused plan's packed rows, refreshed by identity.

A fused plan copies each array parameter (a precision's values, an attractor's set-point,
weights, coupling, a limit's bounds, a function's offsets) into its packed table and re-binds the
owner's attribute as a view of that row: an in-place edit (`goal.setpoint[:3] = p`,
`factor.precision.value *= 10`) is then what the kernel reads. `stale()` finds the indices whose
attribute was replaced by another object since it was bound (compared by identity, in one C-level
pass); `rebind(i)` copies the new value in and re-binds it. Scalars (gains, speeds) are read into
the packed tables by the groups themselves.

What a plan must notice is an attribute *replaced*, and the classes that own parameters count
that (`fg_engine.replacements.Parameterised`): assigning one (`force.gain = 2.0`,
`factor.precision = ...`, `force.setpoint = array`) adds one to the process-wide `replacements()`.
A group that saw the same count at its last refresh skips its identity checks and scalar reads:
most ticks replace nothing, and those checks were a fifth of a controller tick. `require` makes a
plan refuse, when it is built, a parameter its owner's class does not count.
"""
from __future__ import annotations

from operator import is_

import numpy as np

from fg_engine.errors import ModelError, ShapeError


def require(owner, *names: str) -> None:
    """Raise unless every name is a counted parameter of owner's class (a plan that read an
    uncounted attribute could miss its replacement)."""
    counted = getattr(type(owner), "parameters", frozenset())
    missing = [name for name in names if name not in counted]
    if missing:
        raise ModelError(f"fused plan: {type(owner).__name__} does not count {missing} among its `parameters`, "
                         f"so a replacement would go unnoticed; add them to {type(owner).__name__}.parameters")


class BoundParameters:
    """(owner, attribute, view) triples; see the module docstring."""

    def __init__(self) -> None:
        self.owners: list = []
        self.names: list[str] = []
        self.views: list[np.ndarray] = []

    def bind(self, owner, name: str, view: np.ndarray) -> int:
        """Copy owner.<name> into `view` (same size) and re-bind the attribute to it; its index."""
        require(owner, name)
        self.owners.append(owner)
        self.names.append(name)
        self.views.append(view)
        index = len(self.views) - 1
        self.rebind(index)
        return index

    def replace_owner(self, index: int, owner) -> None:
        """Bind parameter `index` on a new owner (e.g. a factor's replaced Precision)."""
        self.owners[index] = owner

    def fits(self, index: int) -> bool:
        """Whether the current value of parameter `index` has the size of its packed row."""
        value = np.asarray(getattr(self.owners[index], self.names[index]))
        return value.size == self.views[index].size and value.ndim <= max(1, self.views[index].ndim)

    def rebind(self, index: int) -> None:
        owner, name, view = self.owners[index], self.names[index], self.views[index]
        value = np.asarray(getattr(owner, name))
        if value.size != view.size:
            raise ShapeError(f"fused plan: {type(owner).__name__}.{name} has {value.size} entries, "
                             f"its packed row {view.size}")
        if value is not view:
            view[...] = value.reshape(view.shape)
            setattr(owner, name, view)

    def follow(self, precisions: list, current: list, indices) -> set[int]:
        """After replacements: each precisions[k] (updated in place) that `current[k]` replaced is
        re-bound at parameter indices[k], and every stale parameter whose new value fits its row is
        re-bound. Returns the ids of the owners still unfit (their factors linearise themselves)."""
        for k, precision in enumerate(current):
            if precision is not precisions[k]:
                precisions[k] = precision
                self.replace_owner(indices[k], precision)
        for i in self.stale():
            if self.fits(i):
                self.rebind(i)
        return {id(self.owners[i]) for i in self.stale()}

    def stale(self) -> list[int]:
        """Indices whose attribute is no longer the bound view (empty in a tick without changes)."""
        if all(map(is_, map(getattr, self.owners, self.names), self.views)):
            return []
        return [i for i, (owner, name, view) in enumerate(zip(self.owners, self.names, self.views))
                if getattr(owner, name) is not view]
