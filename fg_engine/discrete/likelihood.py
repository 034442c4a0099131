"""The categorical observation factor: p(o | states) bound to a data port named after its modality."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from fg_engine.errors import ObservationError
from fg_engine.observation import Observed
from fg_engine.discrete.factors import TableFactor
from fg_engine.discrete.tensors import log_stable
from fg_engine.variables import Categorical


@dataclass(frozen=True)
class ObservedDistribution:
    """A datum that is a distribution over outcomes, used as pymdp's categorical observation:
    the message is sum_o p(o) ln A[o, ...]."""

    probs: np.ndarray


class Likelihood(TableFactor, Observed):
    """p(o_m | s_deps) for modality `port`.

    table A: (n_outcomes, *sizes of the states it depends on), columns sum to 1. Data, through
    `graph.observe(port, value)`: an outcome index or name, a log-likelihood vector over outcomes
    (virtual evidence from a lower level: the message is ln sum_o exp(l_o) A[o, ...]), or an
    `ObservedDistribution`. Without a datum the factor sends no message and has no energy.
    """

    kind = "likelihood"

    def __init__(self, name: str, port: str, states: tuple[Categorical, ...], table: np.ndarray,
                 outcomes: tuple[str, ...] | None = None, level: str = "") -> None:
        super().__init__(name, states, level)
        self.port = port
        self.table = np.asarray(table, dtype=float)
        self.outcomes = tuple(outcomes) if outcomes is not None else tuple(str(i) for i in range(self.table.shape[0]))
        self.log_A = log_stable(self.table)
        self.datum: Any = None
        self._log: np.ndarray | None = None
        #: True once the datum has been used by a tick (the time advance then forgets it)
        self.stale = False

    @property
    def num_outcomes(self) -> int:
        return self.table.shape[0]

    @property
    def has_datum(self) -> bool:
        return self._log is not None

    def observe(self, value: Any) -> None:
        if isinstance(value, str):
            if value not in self.outcomes:
                raise ObservationError(f"port {self.port!r} has no outcome {value!r}; outcomes are {self.outcomes}")
            value = self.outcomes.index(value)
        if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
            if not 0 <= value < self.num_outcomes:
                raise ObservationError(f"port {self.port!r}: outcome index {value} outside 0..{self.num_outcomes - 1}")
            self._log = self.log_A[int(value)]
        elif isinstance(value, ObservedDistribution):
            probs = self._vector(value.probs, "distribution")
            if (probs < 0).any() or not np.isclose(probs.sum(), 1.0, atol=1e-6):
                raise ObservationError(f"port {self.port!r}: observed distribution is not a distribution")
            self._log = np.tensordot(probs, self.log_A, axes=(0, 0))
        else:
            loglik = self._vector(value, "log-likelihood vector", allow_minus_inf=True)
            top = loglik.max()
            if not np.isfinite(top):
                raise ObservationError(f"port {self.port!r}: log-likelihood vector is -inf everywhere")
            weights = np.exp(loglik - top)
            self._log = log_stable(np.tensordot(weights, self.table, axes=(0, 0))) + top
        self.datum = value
        self.stale = False
        self.version += 1

    def clear(self) -> None:
        """Forget the datum (it belonged to a past step)."""
        self._log, self.datum, self.stale = None, None, False
        self.version += 1

    def log_table(self) -> np.ndarray | None:
        return self._log

    def _vector(self, value: Any, what: str, allow_minus_inf: bool = False) -> np.ndarray:
        try:
            vector = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ObservationError(f"port {self.port!r} cannot take {value!r}") from None
        if vector.shape != (self.num_outcomes,):
            raise ObservationError(f"port {self.port!r}: {what} has shape {vector.shape}, "
                                   f"expected ({self.num_outcomes},)")
        bad = np.isnan(vector) | (np.isinf(vector) & ~(allow_minus_inf & (vector < 0)))
        if bad.any():
            raise ObservationError(f"port {self.port!r}: {what} has NaN or +inf entries")
        return vector
