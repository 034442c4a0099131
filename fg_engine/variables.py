"""Variables: named nodes that hold a belief.

A variable knows its own entropy term of the free energy; factors know everything else.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fg_engine.errors import InvalidEntryError, ModelError, NormalisationError, ShapeError
from fg_engine.replacements import Parameterised


@dataclass(eq=False)
class Variable:
    """Base of every variable: a name unique in its graph and the level it belongs to."""

    name: str
    level: str = field(default="", kw_only=True)

    def neg_entropy(self) -> float:
        """E_q[ln q], this variable's contribution to the free energy (0 for point beliefs)."""
        return 0.0

    def __hash__(self) -> int:
        return id(self)


@dataclass(eq=False)
class Categorical(Variable):
    """A discrete variable over named `states`; `probs` (n_states,) is its belief q(s)."""

    states: tuple[str, ...] = ()
    probs: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.states = tuple(self.states)
        if len(self.states) == 0:
            raise ModelError(f"categorical {self.name!r} needs at least one state")
        if len(set(self.states)) != len(self.states):
            raise ModelError(f"categorical {self.name!r} has repeated state names {self.states}")
        self.probs = np.full(self.size, 1.0 / self.size) if self.probs is None else self.probs
        self.set_probs(self.probs)

    @property
    def size(self) -> int:
        return len(self.states)

    def set_probs(self, probs: np.ndarray) -> None:
        """Replace the belief, checking it is a distribution over this variable's states."""
        probs = np.asarray(probs, dtype=float)
        if probs.shape != (self.size,):
            raise ShapeError(f"belief for {self.name!r} has shape {probs.shape}, expected ({self.size},)")
        if not np.isfinite(probs).all() or (probs < 0).any():
            raise InvalidEntryError(f"belief for {self.name!r} has negative or non-finite entries")
        if not np.isclose(probs.sum(), 1.0, atol=1e-8):
            raise NormalisationError(f"belief for {self.name!r} sums to {probs.sum():.6g}, not 1")
        self.probs = probs

    def index(self, state: str) -> int:
        try:
            return self.states.index(state)
        except ValueError:
            raise ModelError(f"{self.name!r} has no state {state!r}; its states are {self.states}") from None

    def neg_entropy(self) -> float:
        p = self.probs
        return float(np.sum(p * np.log(np.maximum(p, 1e-300))))


@dataclass(eq=False)
class Control(Categorical):
    """A categorical variable the agent chooses: its belief is the action posterior q(u).

    value: the index of the action actually taken (set by action selection, or by whoever executed
    something else), None until one is taken. Time advances through transitions with this value.
    """

    value: int | None = None


@dataclass(eq=False)
class Gaussian(Parameterised, Variable):
    """A continuous variable with a point (Laplace) belief.

    mean: (order, dim) in generalised coordinates — row 0 the value, row 1 its velocity, ...
    A plain (order=1) Gaussian has a single row. Precisions belong to the factors around it.
    """

    dim: int = 1
    order: int = 1
    mean: np.ndarray | None = None
    #: a replaced mean counts (`fg_engine.replacements`): a fused plan's layout re-binds it
    parameters = frozenset({"mean"})

    def __post_init__(self) -> None:
        if self.dim < 1 or self.order < 1:
            raise ModelError(f"gaussian {self.name!r}: dim and order must be >= 1, got {self.dim}, {self.order}")
        self.mean = np.zeros((self.order, self.dim)) if self.mean is None else self.mean
        self.set_mean(self.mean)

    def set_mean(self, mean: np.ndarray) -> None:
        mean = np.asarray(mean, dtype=float)
        if mean.shape == (self.dim,) and self.order == 1:
            mean = mean[None, :]
        if mean.shape != (self.order, self.dim):
            raise ShapeError(f"mean for {self.name!r} has shape {mean.shape}, expected ({self.order}, {self.dim})")
        if not np.isfinite(mean).all():
            raise InvalidEntryError(f"mean for {self.name!r} has non-finite entries")
        self.mean = mean.copy()

    @property
    def value(self) -> np.ndarray:
        """The 0th-order mean, shape (dim,)."""
        return self.mean[0]
