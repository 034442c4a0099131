"""Top-down links between discrete levels."""
from __future__ import annotations

import numpy as np

from fg_engine.graph import Graph
from fg_engine.links import Link
from fg_engine.discrete.factors import StatePrior
from fg_engine.variables import Control


class BayesianModelAverage(Link):
    """The action posterior above becomes a prior below: p(s) = sum_k q(u=k) D_k.

    priors: (n_states, n_actions), column k the prior D_k that action k stands for.
    Each time the control's level runs, the target prior is reset (and used at the next tick below).
    """

    def __init__(self, name: str, control: Control, prior: StatePrior, priors: np.ndarray) -> None:
        super().__init__(name, control.level, prior.level)
        self.control, self.prior = control, prior
        self.priors = np.asarray(priors, dtype=float)

    def reads(self) -> str:
        return self.control.name

    def writes(self) -> str:
        return self.prior.name

    def averaged(self) -> np.ndarray:
        return self.priors @ self.control.probs

    def propagate(self, graph: Graph) -> None:
        self.prior.reset(self.averaged())
