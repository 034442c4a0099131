"""Counted replacements of the attributes a fused plan reads.

A plan binds the arrays it reads (a Gaussian's mean, a precision's values, a force's set-point)
and must notice when one of them is *replaced* by another object; edits in place it sees anyway.
The classes that own such attributes list them in `parameters` (`Parameterised`), and assigning
one adds one to the process-wide `replacements()`. A plan part that saw the same count at its
last check skips its identity checks: most ticks replace nothing.
"""
from __future__ import annotations

_replacements = 0


def replacements() -> int:
    """How many counted attributes were assigned in this process so far (`Parameterised`)."""
    return _replacements


class Parameterised:
    """Mixin of the classes that own attributes a fused plan reads: assigning an attribute named
    in `parameters` counts one replacement (other attributes, e.g. per-tick state, do not)."""

    #: the attribute names whose assignment counts
    parameters: frozenset[str] = frozenset()

    def __setattr__(self, name: str, value) -> None:
        global _replacements
        object.__setattr__(self, name, value)
        if name in self.parameters:
            _replacements += 1
