"""A discrete level's schedule compiled into a fused plan (numba kernels over packed tables).

`compile_level(graph, level)` reads the level's priors, likelihoods, transitions and planner once,
packs their tables into flat arrays (`PackedLevel`) and installs two update rules on the level:
`FusedInference` (categorical states) and `FusedPlanning` (controls). They compute exactly what the
general rules compute (same messages, same expected free energy, same schedule) without a Python
call per factor and message. Tables are re-read only when a factor's `version` changes (a new
datum, a new prior). The general path stays the reference; tests compare the two.
"""
from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from fg_engine.errors import ModelError
from fg_engine.graph import Graph
from fg_engine.level import Level, UpdateRule
from fg_engine.discrete.factors import StatePrior
from fg_engine.discrete.likelihood import Likelihood
from fg_engine.discrete.planner import PolicyPlanner
from fg_engine.discrete.fused_planner import FusedPlanning, PackedPlanner
from fg_engine.discrete.selection import ActionSelection, MostProbablePolicy
from fg_engine.discrete.time_advance import TimeAdvance
from fg_engine.factor import MessageFactor
from fg_engine.variables import Categorical, Control

INT = np.int64


def _configurations(sizes: list[int], starts: list[int]) -> np.ndarray:
    """(prod sizes, len sizes): global belief positions of every joint configuration, C order."""
    if not sizes:
        return np.zeros((1, 0), dtype=INT)
    grid = np.indices(sizes).reshape(len(sizes), -1).T
    return (grid + np.asarray(starts, dtype=INT)).astype(INT)


def _stack(tables: list[np.ndarray], width: int) -> np.ndarray:
    out = np.zeros((sum(len(t) for t in tables), max(width, 1)), dtype=INT)
    row = 0
    for t in tables:
        out[row:row + len(t), :t.shape[1]] = t
        row += len(t)
    return out


class PackedLevel:
    """The level's states, likelihoods and planner in flat arrays (see fused_kernels.py)."""

    def __init__(self, graph: Graph, level: Level) -> None:
        variables = graph.level_variables(level.name)
        self.states = [v for v in variables if isinstance(v, Categorical) and not isinstance(v, Control)]
        if len(self.states) + sum(isinstance(v, Control) for v in variables) != len(variables):
            raise ModelError(f"level {level.name!r} has non-categorical variables; only discrete levels compile")
        factors = graph.level_factors(level.name)
        allowed = (StatePrior, Likelihood)
        for f in factors:
            if isinstance(f, MessageFactor) and not isinstance(f, allowed):
                raise ModelError(f"level {level.name!r}: factor {f.name!r} ({type(f).__name__}) has no fused form")
        position = {id(s): i for i, s in enumerate(self.states)}
        sizes = [s.size for s in self.states]
        self.f_start = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(INT)
        self.f_size = np.asarray(sizes, dtype=INT)
        self.factor_of = np.repeat(np.arange(len(sizes), dtype=INT), sizes)
        self.priors = [next(f for f in factors if isinstance(f, StatePrior) and f.variable is s) for s in self.states]
        self.likelihoods = [f for f in factors if isinstance(f, Likelihood)]
        starts = lambda vs: [int(self.f_start[position[id(v)]]) for v in vs]  # noqa: E731
        idx = [_configurations([v.size for v in lk.variables], starts(lk.variables)) for lk in self.likelihoods]
        self.mod_len = np.asarray([len(t) for t in idx], dtype=INT)
        self.mod_start = np.concatenate([[0], np.cumsum(self.mod_len)[:-1]]).astype(INT)
        self.mod_ndeps = np.asarray([len(lk.variables) for lk in self.likelihoods], dtype=INT)
        self.idx = _stack(idx, max([t.shape[1] for t in idx], default=1))
        self.ll = np.zeros(int(self.mod_len.sum()))
        self.active = np.zeros(len(self.likelihoods), dtype=bool)
        self.log_prior = np.zeros(int(self.f_size.sum()))
        self._seen: dict[int, int] = {}
        self.position = position

    def refresh(self) -> None:
        """Copy each prior's and datum's log-table into the packed buffers if it changed."""
        for f, prior in enumerate(self.priors):
            if self._seen.get(id(prior)) != prior.version:
                start = self.f_start[f]
                self.log_prior[start:start + self.f_size[f]] = prior.log_table()
                self._seen[id(prior)] = prior.version
        for m, lk in enumerate(self.likelihoods):
            if self._seen.get(id(lk)) != lk.version:
                table = lk.log_table()
                start, n = self.mod_start[m], self.mod_len[m]
                self.ll[start:start + n] = 0.0 if table is None else table.ravel()
                self.active[m] = table is not None
                self._seen[id(lk)] = lk.version

    def beliefs(self) -> np.ndarray:
        return np.concatenate([s.probs for s in self.states])

    def write(self, q: np.ndarray) -> None:
        for f, s in enumerate(self.states):
            s.probs = q[self.f_start[f]:self.f_start[f] + self.f_size[f]].copy()


class FusedSchedule(ABC):
    """Which mean-field schedule a fused inference runs (the fused form of a general rule)."""

    @abstractmethod
    def run(self, kernels, packed: PackedLevel, mod_len: np.ndarray) -> np.ndarray:
        """The new beliefs of every packed state, one vector laid out as `packed`."""


class FusedParallel(FusedSchedule):
    """`ParallelFixedPoint`, fused: uniform start, `num_iter` simultaneous updates."""

    def __init__(self, num_iter: int = 16) -> None:
        self.num_iter = int(num_iter)

    def run(self, kernels, packed: PackedLevel, mod_len: np.ndarray) -> np.ndarray:
        p, q = packed, np.empty_like(packed.log_prior)
        kernels.parallel_fixed_point(p.log_prior, p.ll, p.mod_start, mod_len, p.mod_ndeps, p.idx,
                                     p.f_start, p.f_size, p.factor_of, self.num_iter, q)
        return q


class FusedSequential(FusedSchedule):
    """`CoordinateAscent`, fused: sequential updates from the current beliefs until they settle."""

    def __init__(self, max_sweeps: int = 64, tol: float = 1e-10) -> None:
        self.max_sweeps, self.tol = int(max_sweeps), float(tol)

    def run(self, kernels, packed: PackedLevel, mod_len: np.ndarray) -> np.ndarray:
        p, q = packed, packed.beliefs()
        kernels.coordinate_ascent(p.log_prior, p.ll, p.mod_start, mod_len, p.mod_ndeps, p.idx,
                                  p.f_start, p.f_size, p.factor_of, self.max_sweeps, self.tol, q)
        return q


class FusedInference(UpdateRule):
    """State inference on the packed level under a `FusedSchedule`. time: the time advance run
    around it, as in the general rules (None: the caller's)."""

    def __init__(self, packed: PackedLevel, schedule: FusedSchedule | None = None,
                 time: TimeAdvance | None = TimeAdvance()) -> None:
        from fg_engine.discrete import fused_kernels

        self.kernels = fused_kernels
        self.packed, self.time = packed, time
        self.schedule = FusedSequential() if schedule is None else schedule

    def sweep(self, graph: Graph, level: Level, variables: list) -> None:
        if self.time is not None:
            self.time.begin(graph, level)
        p = self.packed
        p.refresh()
        p.write(self.schedule.run(self.kernels, p, np.where(p.active, p.mod_len, 0)))
        if self.time is not None:
            self.time.end(graph, level)


def compile_level(graph: Graph, level: str, *, schedule: FusedSchedule | None = None,
                  time: TimeAdvance | None = TimeAdvance(),
                  selection: ActionSelection | None = MostProbablePolicy()) -> tuple[FusedInference, FusedPlanning]:
    """Install fused rules for a discrete level's states and controls (see the module docstring)."""
    lv = graph.level(level)
    packed = PackedLevel(graph, lv)
    inference = FusedInference(packed, schedule, time=time)
    planners = [PackedPlanner(f, packed) for f in graph.level_factors(level) if isinstance(f, PolicyPlanner)]
    planning = FusedPlanning(planners, selection)
    lv.rules[Categorical] = inference
    if planners:
        lv.rules[Control] = planning
    return inference, planning
