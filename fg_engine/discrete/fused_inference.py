"""State inference as a fused plan: the general schedules over packed buffers (numba kernels).

`FusedInference` is what `CoordinateAscent` and `ParallelFixedPoint` lower to (`lowered`, asked by
the scheduler): the same messages and the same schedule, without a Python call per factor and
message, for the factors that lower (`PackedMessages`). Factors without a lowering stay on the
general path beside them: their messages `factor.log_message(state)` are added to the packed ones
at every update of a state they touch (per factor, not all or nothing). The general rules stay the
reference; tests compare the two.
"""
from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from fg_engine.factor import MessageFactor
from fg_engine.graph import Graph
from fg_engine.level import Level, UpdateRule
from fg_engine.discrete.packing import PackedMessages
from fg_engine.discrete.tensors import softmax
from fg_engine.discrete.time_advance import TimeAdvance


class FusedSchedule(ABC):
    """Which mean-field schedule a fused inference runs (the fused form of a general rule)."""

    @abstractmethod
    def run(self, kernels, packed: PackedMessages) -> np.ndarray:
        """The new beliefs of every packed state (one vector laid out as `packed.layout`), all
        factors lowered."""

    @abstractmethod
    def run_mixed(self, kernels, packed: PackedMessages, general: list[list[MessageFactor]]) -> None:
        """Update the states in place, adding general[f]'s messages to state f's packed ones."""

    @abstractmethod
    def kernel(self, kernels):
        """The kernel of `kernels` (fg_engine.discrete.fused_kernels) that `run` calls."""


def _lowered_message(kernels, packed: PackedMessages, q: np.ndarray, f: int, out: np.ndarray) -> np.ndarray:
    """ln prior + packed messages for state f (out: a scratch vector of q's length)."""
    p = packed
    out[:] = p.log_prior
    kernels.add_messages(q, p.ll, p.mod_start, p.active_len, p.mod_ndeps, p.dstart, p.dsize, out, f, p.layout.factor_of,
                         p.wpre, p.wpost)
    return out[p.layout.block(f)]


class FusedParallel(FusedSchedule):
    """`ParallelFixedPoint`, fused: uniform start, `num_iter` simultaneous updates."""

    def __init__(self, num_iter: int = 16) -> None:
        self.num_iter = int(num_iter)

    def kernel(self, kernels):
        return kernels.parallel_fixed_point

    def run(self, kernels, packed: PackedMessages) -> np.ndarray:
        p, lay = packed, packed.layout
        q = np.empty(lay.length)
        kernels.parallel_fixed_point(p.log_prior, p.ll, p.mod_start, p.active_len, p.mod_ndeps, p.dstart, p.dsize,
                                     lay.f_start, lay.f_size, lay.factor_of, self.num_iter, q, p.wpre, p.wpost, p.msg)
        return q

    def run_mixed(self, kernels, packed: PackedMessages, general: list[list[MessageFactor]]) -> None:
        p, lay = packed, packed.layout
        for s in lay.states:
            s.probs = np.full(s.size, 1.0 / s.size)
        msg = np.empty(lay.length)
        for _ in range(self.num_iter):
            q = lay.beliefs()
            msg[:] = p.log_prior
            kernels.add_messages(q, p.ll, p.mod_start, p.active_len, p.mod_ndeps, p.dstart, p.dsize, msg, -1,
                                 lay.factor_of, p.wpre, p.wpost)
            updated = []
            for f, state in enumerate(lay.states):
                total = msg[lay.block(f)].copy()
                for factor in general[f]:
                    total += factor.log_message(state)
                updated.append(softmax(total))
            for state, q_f in zip(lay.states, updated):
                state.probs = q_f


class FusedSequential(FusedSchedule):
    """`CoordinateAscent`, fused: sequential updates from the current beliefs until the largest
    change is below `tol` or `max_sweeps` sweeps have run."""

    def __init__(self, max_sweeps: int = 64, tol: float = 1e-10) -> None:
        self.max_sweeps, self.tol = int(max_sweeps), float(tol)

    def kernel(self, kernels):
        return kernels.coordinate_ascent

    def run(self, kernels, packed: PackedMessages) -> np.ndarray:
        p, lay = packed, packed.layout
        q = lay.beliefs()
        kernels.coordinate_ascent(p.log_prior, p.ll, p.mod_start, p.active_len, p.mod_ndeps, p.dstart, p.dsize,
                                  lay.f_start, lay.f_size, lay.factor_of, self.max_sweeps, self.tol, q, p.wpre, p.wpost,
                                  p.msg, p.old)
        return q

    def run_mixed(self, kernels, packed: PackedMessages, general: list[list[MessageFactor]]) -> None:
        lay = packed.layout
        q, scratch = lay.beliefs(), np.empty(lay.length)
        for _ in range(self.max_sweeps):
            largest = 0.0
            for f, state in enumerate(lay.states):
                total = _lowered_message(kernels, packed, q, f, scratch).copy()
                for factor in general[f]:
                    total += factor.log_message(state)
                q_f = softmax(total)
                largest = max(largest, float(np.abs(q_f - state.probs).max()))
                state.probs = q_f
                q[lay.block(f)] = q_f
            if largest < self.tol:
                break


class FusedInference(UpdateRule):
    """State inference on packed messages under a `FusedSchedule`; `general` holds, per packed
    state, the message factors without a lowering. time: the time advance run around it, as in
    the general rules (None: the caller's)."""

    def __init__(self, packed: PackedMessages, schedule: FusedSchedule,
                 general: list[list[MessageFactor]] | None = None, time: TimeAdvance | None = TimeAdvance()) -> None:
        import fg_engine.discrete.fused_kernels as fused_kernels  # numba is imported on first use only

        self.kernels = fused_kernels
        self.packed, self.schedule, self.time = packed, schedule, time
        self.general = general if general is not None else [[] for _ in packed.layout.states]

    def compiled_kernels(self) -> tuple:
        return (self.kernels.add_messages,) if self.mixed else (self.schedule.kernel(self.kernels),)

    @property
    def mixed(self) -> bool:
        """Whether some factor runs on the general path beside the packed ones."""
        return any(self.general)

    def sweep(self, graph: Graph, level: Level, variables: list) -> None:
        if self.time is not None:
            self.time.begin(graph, level)
        self.packed.refresh()
        if self.mixed:
            self.schedule.run_mixed(self.kernels, self.packed, self.general)
        else:
            self.packed.layout.write(self.schedule.run(self.kernels, self.packed))
        if self.time is not None:
            self.time.end(graph, level)
