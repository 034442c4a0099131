"""One lowering mechanism for every fused plan: factor kind -> how that factor enters a plan.

A fused plan replaces a general update rule's Python call per factor and message by kernels over
packed buffers. Which factors it can take is decided per factor, by kind, through a `Lowerings`
registry: a general rule asks it for the lowering of each factor it would visit (its
`UpdateRule.lowered`, called by the scheduler when the graph is first scheduled and after each new
declaration), packs the factors that have one, and runs the rest on the general path beside them.

A kind is a factor class (subclasses match unless they have their own entry), optionally refined by
the classes of the factor's parts (`Factor.lowering_parts()`, e.g. a Gaussian factor's generative
function or a dynamics factor's forces): `register(GaussianFactor, lowering, parts=(Kinematics,))`.
What a lowering object does is up to the plan that uses it: the discrete half's lowerings write
messages into the packed message buffers (`fg_engine.discrete.lowering`); Gaussian lowerings
(`fg_engine.continuous.fused_flow.GaussNewtonLowering`) write residuals, Jacobian blocks and
precisions into the Gauss-Newton system of `GaussNewtonFlow`. Plans take only the
lowerings of the interface they know (`split(factors, interface)`).

Nothing registers on import: `fg_engine.defaults.default_lowerings()` builds the engine's registry;
`Lowerings()` (empty) lowers nothing, so every rule runs its general path.
"""
from __future__ import annotations

from typing import Iterable, TypeVar

from fg_engine.factor import Factor


class Lowering:
    """Base of every lowering (each plan defines the methods it calls)."""

    def accepts(self, factor: Factor) -> bool:
        """Whether this lowering takes this factor (a kind's lowering may refuse some instances,
        e.g. a dynamics factor with a force it has no kernel for); True by default."""
        return True


L = TypeVar("L", bound=Lowering)


class Lowerings:
    """Factor kind -> lowering (see the module docstring)."""

    def __init__(self) -> None:
        self._entries: dict[type, list[tuple[tuple[type, ...], Lowering]]] = {}
        self.version = 0                  # registrations so far (a scheduler's plans follow it)

    def register(self, factor_type: type, lowering: Lowering, parts: tuple[type, ...] = ()) -> "Lowerings":
        """Lower factors of `factor_type` (whose parts are instances of `parts`, position by
        position) with `lowering`; returns the registry, so calls chain."""
        if not isinstance(factor_type, type) or not issubclass(factor_type, Factor):
            raise TypeError(f"a lowered kind is a Factor subclass, got {factor_type!r}")
        if not isinstance(lowering, Lowering):
            raise TypeError(f"the lowering of {factor_type.__name__} must be a Lowering, got {lowering!r}")
        entries = [e for e in self._entries.get(factor_type, []) if e[0] != tuple(parts)]
        entries.append((tuple(parts), lowering))
        entries.sort(key=lambda e: -len(e[0]))          # the most refined kind first
        self._entries[factor_type] = entries
        self.version += 1
        return self

    @property
    def empty(self) -> bool:
        """True when nothing is registered (every rule then runs its general path)."""
        return not self._entries

    def merged(self, other: "Lowerings") -> "Lowerings":
        """A new registry with this one's entries and `other`'s (other's win on the same kind)."""
        out = Lowerings()
        for source in (self, other):
            for factor_type, entries in source._entries.items():
                for parts, lowering in entries:
                    out.register(factor_type, lowering, parts)
        return out

    def find(self, factor: Factor) -> Lowering | None:
        """The lowering of the most specific registered kind that `factor` is and whose lowering
        accepts it, or None."""
        parts = factor.lowering_parts()
        for cls in type(factor).__mro__:
            for wanted, lowering in self._entries.get(cls, ()):
                if len(wanted) <= len(parts) and all(isinstance(p, w) for p, w in zip(parts, wanted)) \
                        and lowering.accepts(factor):
                    return lowering
        return None

    def split(self, factors: Iterable[Factor], interface: type[L]) -> tuple[list[tuple[Factor, L]], list[Factor]]:
        """(factors with a lowering of `interface`, paired with it; the others), in input order."""
        lowered, general = [], []
        for factor in factors:
            lowering = self.find(factor)
            if isinstance(lowering, interface):
                lowered.append((factor, lowering))
            else:
                general.append(factor)
        return lowered, general
