"""Top-down link from a categorical control (or any categorical) to a Gaussian goal.

Bayesian model averaging over set-points: mu* = sum_k q(u=k) mu*_k, written into an attractor's
set-point (and optionally its gain, gain = sum_k q(u=k) gain_k) each time the source level runs.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from fg_engine.errors import ShapeError
from fg_engine.graph import Graph
from fg_engine.links import Link
from fg_engine.variables import Categorical
from fg_engine.continuous.forces import Attractor


class GoalAverage(Link):
    """setpoints: (n_states, dim), row k the goal mu*_k that state k of `source` stands for.

    target_level: the level of the attractor's dynamics factor. gains: optional (n_states,).
    """

    def __init__(self, name: str, source: Categorical, attractor: Attractor, target_level: str,
                 setpoints: np.ndarray, gains: Sequence[float] | None = None) -> None:
        super().__init__(name, source.level, target_level)
        self.control, self.attractor = source, attractor
        self.setpoints = np.asarray(setpoints, float)
        if self.setpoints.shape != (source.size, attractor.output_dim):
            raise ShapeError(f"link {name!r}: setpoints must be ({source.size}, {attractor.output_dim})")
        self.gains = None if gains is None else np.asarray(gains, float)
        if self.gains is not None and self.gains.shape != (source.size,):
            raise ShapeError(f"link {name!r}: gains must be ({source.size},)")

    def averaged(self) -> np.ndarray:
        """mu* = sum_k q(u=k) mu*_k, shape (dim,)."""
        return self.control.probs @ self.setpoints

    def propagate(self, graph: Graph) -> None:
        self.attractor.setpoint = self.averaged()
        if self.gains is not None:
            self.attractor.gain = float(self.control.probs @ self.gains)
