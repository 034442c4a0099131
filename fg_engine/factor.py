"""Factors: each owns its free-energy term and its update contributions.

A factor over categorical neighbours sends log-messages (VMP: the expectation of its log-density
under the other neighbours' beliefs); a factor over Gaussian neighbours returns the gradient of
its energy with respect to each neighbour's mean. The scheduler only ever calls these methods.
"""
from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from fg_engine.variables import Categorical, Gaussian, Variable


class Factor(ABC):
    """A named term of the free energy over a tuple of variables."""

    #: a short kind used by exporters (shape in pictures) and for reports
    kind: str = "factor"

    def __init__(self, name: str, variables: tuple[Variable, ...], level: str = "") -> None:
        self.name = name
        self.variables = tuple(variables)
        self.level = level

    @abstractmethod
    def energy(self) -> float:
        """This factor's term of the variational free energy under the current beliefs."""

    def lowering_parts(self) -> tuple[object, ...]:
        """The parts that refine this factor's kind for `fg_engine.lowering` (e.g. its generative
        function); none by default."""
        return ()

    def __repr__(self) -> str:
        names = ", ".join(v.name for v in self.variables)
        return f"{type(self).__name__}({self.name!r} over {names})"


class MessageFactor(Factor):
    """A factor with categorical neighbours, updated by variational message passing."""

    @abstractmethod
    def log_message(self, target: Categorical) -> np.ndarray:
        """E_{q(others)}[ln f] as a function of `target`'s state, shape (target.size,)."""


class GradientFactor(Factor):
    """A factor with Gaussian neighbours, updated by gradient flow on its energy."""

    @abstractmethod
    def gradient(self, target: Gaussian) -> np.ndarray:
        """d energy / d target.mean, the same shape as target.mean (order, dim)."""
