"""State inference rules for categorical variables: variational message passing on a level.

Every rule forms, for each variable v, ln q(v) = sum over its message factors f of
E_{q(others)}[ln f] (mean-field VMP); they differ in the schedule:

- `CoordinateAscent` (the engine's default): one variable at a time, each update the exact
  minimiser of F in that variable, so F never rises; sweeps until beliefs stop moving.
- `ParallelFixedPoint`: pymdp 1.0's fixed-point iteration: start from uniform beliefs and update
  every variable at once from the previous iterate, exactly `num_iter` times.

With one state variable both are exact Bayes in one update. Both run a `TimeAdvance` first unless
given `time=None` (a caller that advances time itself, like the pymdp facade). Both lower
(`lowered`, asked by the scheduler) to a `FusedInference` of the same schedule over the factors
that have a lowering, the others staying on the general path beside them.
"""
from __future__ import annotations

from abc import abstractmethod

import numpy as np

from fg_engine.factor import MessageFactor
from fg_engine.graph import Graph
from fg_engine.level import Level, UpdateRule
from fg_engine.discrete.fused_inference import FusedInference, FusedParallel, FusedSchedule, FusedSequential
from fg_engine.discrete.lowering import LogTableLowering
from fg_engine.discrete.packing import PackedMessages, StateLayout
from fg_engine.discrete.tensors import softmax
from fg_engine.discrete.time_advance import TimeAdvance
from fg_engine.variables import Categorical, Variable


def message_factors(graph: Graph, variable: Variable) -> list[MessageFactor]:
    return graph.cached(("message_factors", variable.name),
                        lambda: [f for f in graph.neighbours(variable) if isinstance(f, MessageFactor)])


def log_posterior(graph: Graph, variable: Categorical) -> np.ndarray:
    """sum of incoming VMP messages, shape (n,)."""
    total = np.zeros(variable.size)
    for factor in message_factors(graph, variable):
        total += factor.log_message(variable)
    return total


class StateInference(UpdateRule):
    """Common frame: time advance, then `infer`."""

    def __init__(self, time: TimeAdvance | None = TimeAdvance()) -> None:
        self.time = time

    def sweep(self, graph: Graph, level: Level, variables: list[Variable]) -> None:
        if self.time is not None:
            self.time.begin(graph, level)
        self.infer(graph, variables)
        if self.time is not None:
            self.time.end(graph, level)

    @abstractmethod
    def infer(self, graph: Graph, variables: list[Variable]) -> None:
        """Update the beliefs of `variables` in place."""

    @abstractmethod
    def fused_schedule(self) -> FusedSchedule:
        """This rule's schedule in fused form."""

    def lowered(self, graph: Graph, level: Level, variables: list[Variable], lowerings) -> UpdateRule:
        layout = StateLayout(variables)
        factors = list(dict.fromkeys(f for v in variables for f in message_factors(graph, v)))
        lowered, general = lowerings.split(factors, LogTableLowering)
        packable = [(f, lw) for f, lw in lowered if layout.holds(f)]
        if not packable:
            return self
        general += [f for f, _ in lowered if not layout.holds(f)]
        per_state = [[f for f in message_factors(graph, v) if f in general] for v in variables]
        return FusedInference(PackedMessages(layout, packable), self.fused_schedule(), per_state, self.time)


class CoordinateAscent(StateInference):
    """Sequential mean-field updates in declaration order, until the largest belief change is
    below `tol` or `max_sweeps` sweeps have run."""

    def __init__(self, max_sweeps: int = 64, tol: float = 1e-10, time: TimeAdvance | None = TimeAdvance()) -> None:
        super().__init__(time)
        self.max_sweeps, self.tol = max_sweeps, tol
        self.sweeps_run = 0

    def fused_schedule(self) -> FusedSchedule:
        return FusedSequential(self.max_sweeps, self.tol)

    def infer(self, graph: Graph, variables: list[Variable]) -> None:
        self.sweeps_run = 0
        for _ in range(self.max_sweeps):
            self.sweeps_run += 1
            if self.sweep_once(graph, variables) < self.tol:
                break

    @staticmethod
    def sweep_once(graph: Graph, variables: list[Variable]) -> float:
        """One pass over `variables`; returns the largest absolute belief change."""
        largest = 0.0
        for variable in variables:
            q = softmax(log_posterior(graph, variable))
            largest = max(largest, float(np.abs(q - variable.probs).max()))
            variable.probs = q
        return largest


class ParallelFixedPoint(StateInference):
    """pymdp's schedule: uniform start, `num_iter` simultaneous updates of every variable."""

    def __init__(self, num_iter: int = 16, time: TimeAdvance | None = TimeAdvance()) -> None:
        super().__init__(time)
        self.num_iter = num_iter

    def fused_schedule(self) -> FusedSchedule:
        return FusedParallel(self.num_iter)

    def infer(self, graph: Graph, variables: list[Variable]) -> None:
        for variable in variables:
            variable.probs = np.full(variable.size, 1.0 / variable.size)
        for _ in range(self.num_iter):
            updated = [softmax(log_posterior(graph, v)) for v in variables]
            for variable, q in zip(variables, updated):
                variable.probs = q
