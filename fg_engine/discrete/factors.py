"""Log-table factors: the discrete factors that take part in variational message passing.

A `TableFactor` over categorical variables (v_0, ..., v_k) is a term -E_q[ln T(v_0, ..., v_k)] of the
free energy, with T a (possibly unnormalised) table of shape (n_0, ..., n_k). Its VMP message to
v_i is E_{q(others)}[ln T] as a function of v_i. Priors (D), likelihoods at their datum (A[o]) and
time-unrolled transitions (B[..., u]) are all of this form; they differ in where the table comes from.
"""
from __future__ import annotations

from abc import abstractmethod

import numpy as np

from fg_engine.errors import ModelError
from fg_engine.factor import MessageFactor
from fg_engine.discrete.tensors import contract, log_stable
from fg_engine.discrete.validation import probability_table
from fg_engine.variables import Categorical


class TableFactor(MessageFactor):
    """A MessageFactor whose log-density is a table over its categorical variables."""

    def __init__(self, name: str, variables: tuple[Categorical, ...], level: str = "") -> None:
        for variable in variables:
            if not isinstance(variable, Categorical):
                raise ModelError(f"factor {name!r}: variable {variable.name!r} is not categorical")
        if len(set(map(id, variables))) != len(variables):
            raise ModelError(f"factor {name!r} names a variable twice: {[v.name for v in variables]}")
        super().__init__(name, variables, level)
        #: bumped whenever log_table() changes (fused plans copy the table only then)
        self.version = 0

    @abstractmethod
    def log_table(self) -> np.ndarray | None:
        """ln T, shape (n_0, ..., n_k); None while the factor has nothing to say (no datum)."""

    def log_message(self, target: Categorical) -> np.ndarray:
        table = self.log_table()
        if table is None:
            return np.zeros(target.size)
        position = self.position(target)
        return contract(table, [v.probs for v in self.variables], keep=position)

    def energy(self) -> float:
        table = self.log_table()
        if table is None:
            return 0.0
        return -float(contract(table, [v.probs for v in self.variables]))

    def position(self, target: Categorical) -> int:
        for i, variable in enumerate(self.variables):
            if variable is target:
                return i
        raise ModelError(f"factor {self.name!r} does not touch variable {target.name!r}")


class StatePrior(TableFactor):
    """p(s): the initial prior D, later the empirical prior carried over from the previous step.

    probs: (n,). `fresh` is True while the prior was set explicitly (declaration, a link from the
    level above, pymdp's update_empirical_prior) and has not been used yet; a fresh prior is not
    overwritten by the time advance of the next tick.
    """

    kind = "prior"

    def __init__(self, name: str, variable: Categorical, probs: np.ndarray | None = None, level: str = "") -> None:
        super().__init__(name, (variable,), level)
        self.initial = self._checked(np.full(variable.size, 1.0 / variable.size) if probs is None else probs)
        self._set(self.initial)

    @property
    def variable(self) -> Categorical:
        return self.variables[0]

    @property
    def probs(self) -> np.ndarray:
        return self._probs

    def log_table(self) -> np.ndarray:
        return self._log

    def reset(self, probs: np.ndarray) -> None:
        """Set the prior from outside (a link, a caller); it stays until it has been used once."""
        self._set(self._checked(probs))

    def advance_to(self, probs: np.ndarray) -> None:
        """Install the prediction of the time advance (already a distribution; not re-validated)."""
        self._set(probs)
        self.fresh = False

    def _set(self, probs: np.ndarray) -> None:
        self._probs = probs
        self._log = log_stable(probs)
        self.fresh = True
        self.version += 1

    def _checked(self, probs: object) -> np.ndarray:
        n = self.variable.size
        return probability_table(probs, (n,), f"prior {self.name!r} of {self.variable.name!r}", f"{n} states")


class TransitionStep(TableFactor):
    """One step of an unrolled transition: p(s_t | parents_{t-1}) with the action of that step fixed.

    table: (n_next, *parent sizes), the slice B[..., u] of the declared transition.
    """

    kind = "transition"

    def __init__(self, name: str, next_state: Categorical, parents: tuple[Categorical, ...],
                 table: np.ndarray, level: str = "") -> None:
        super().__init__(name, (next_state, *parents), level)
        self.table = np.asarray(table, dtype=float)
        self._log = log_stable(self.table)

    def log_table(self) -> np.ndarray:
        return self._log
