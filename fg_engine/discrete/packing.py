"""Flat buffers of a fused discrete plan (the layout the numba kernels in fused_kernels.py read).

`StateLayout`: the beliefs of a list of categorical states in one vector q (state f at
[f_start[f], f_start[f] + f_size[f])). `PackedMessages`: the lowered message factors over those
states: one-variable log-tables summed into `log_prior` (their message is the table itself), every
other table flattened in C order over its joint configurations into `ll`, with `dstart[m, b]`,
`dsize[m, b]` the block in q of its dependency b. Tables over the same variables, in the same
order, share one slot holding their sum (the expected log-likelihood is linear in the table, so one
pass over the sum gives the sum of their messages; e.g. a pymdp model's modalities over the same
factors: three passes per update become one). Tables are re-read only when a factor's version
changes.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from fg_engine.factor import Factor
from fg_engine.variables import Categorical

INT = np.int64


def dependency_table(groups: list[list[tuple[int, int]]]) -> tuple[np.ndarray, np.ndarray]:
    """(starts, sizes), each (len(groups), max deps): the belief block of each dependency."""
    width = max([len(g) for g in groups] + [1])
    starts, sizes = np.zeros((len(groups), width), dtype=INT), np.ones((len(groups), width), dtype=INT)
    for i, group in enumerate(groups):
        for b, (start, size) in enumerate(group):
            starts[i, b], sizes[i, b] = start, size
    return starts, sizes


class StateLayout:
    """Where each state's belief lives in the packed vector q."""

    def __init__(self, states: Sequence[Categorical]) -> None:
        self.states = list(states)
        sizes = [s.size for s in self.states]
        self.f_start = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(INT) if sizes else np.zeros(0, INT)
        self.f_size = np.asarray(sizes, dtype=INT)
        self.factor_of = np.repeat(np.arange(len(sizes), dtype=INT), sizes)
        self.position = {id(s): i for i, s in enumerate(self.states)}
        self.length = int(self.f_size.sum())

    def holds(self, factor: Factor) -> bool:
        return all(id(v) in self.position for v in factor.variables)

    def start(self, state: Categorical) -> int:
        return int(self.f_start[self.position[id(state)]])

    def block(self, f: int) -> slice:
        return slice(int(self.f_start[f]), int(self.f_start[f] + self.f_size[f]))

    def beliefs(self) -> np.ndarray:
        return np.concatenate([s.probs for s in self.states]) if self.states else np.zeros(0)

    def write(self, q: np.ndarray) -> None:
        for f, s in enumerate(self.states):
            s.probs = q[self.block(f)].copy()


class PackedMessages:
    """The lowered message factors over a layout's states (see the module docstring).

    lowered: (factor, lowering) pairs whose lowering reads the factor's log-table
    (`fg_engine.discrete.lowering.LogTableLowering`); every factor's variables are in the layout.
    """

    def __init__(self, layout: StateLayout, lowered: list[tuple[Factor, object]]) -> None:
        self.layout = layout
        self.unary = [(f, lw) for f, lw in lowered if len(f.variables) == 1]
        self.tables = [(f, lw) for f, lw in lowered if len(f.variables) > 1]
        slots: dict[tuple, int] = {}
        #: the slot of each table (tables over the same variables in the same order share one)
        self.slot_of = [slots.setdefault(tuple(map(id, f.variables)), len(slots)) for f, _ in self.tables]
        self.members = [[m for m, k in enumerate(self.slot_of) if k == slot] for slot in range(len(slots))]
        heads = [self.tables[members[0]][0] for members in self.members]
        self.mod_len = np.asarray([int(np.prod([v.size for v in f.variables])) for f in heads], dtype=INT)
        self.mod_start = np.concatenate([[0], np.cumsum(self.mod_len)[:-1]]).astype(INT) if heads else np.zeros(0, INT)
        self.mod_ndeps = np.asarray([len(f.variables) for f in heads], dtype=INT)
        self.dstart, self.dsize = dependency_table([[(layout.start(v), v.size) for v in f.variables] for f in heads])
        self.ll = np.zeros(int(self.mod_len.sum()))
        #: scratch for the joint weights of the deps before and after a message's target
        self.wpre, self.wpost = np.empty(int(max(self.mod_len, default=1))), np.empty(int(max(self.mod_len, default=1)))
        #: scratch of the fused schedules' messages and previous beliefs (one entry per belief entry)
        self.msg, self.old = np.empty(layout.length), np.empty(layout.length)
        self.active_len = np.zeros(len(self.members), dtype=INT)
        self.log_prior = np.zeros(layout.length)
        self._seen: dict[int, int] = {}

    def _changed(self, factor: Factor, lowering) -> bool:
        version = lowering.version(factor)
        if self._seen.get(id(factor)) == version:
            return False
        self._seen[id(factor)] = version
        return True

    def refresh(self) -> None:
        """Copy each changed log-table into the buffers (a factor without datum contributes 0)."""
        if any([self._changed(f, lw) for f, lw in self.unary]):
            self.log_prior[:] = 0.0
            for f, lw in self.unary:
                table = lw.log_table(f)
                if table is not None:
                    self.log_prior[self.layout.block(self.layout.position[id(f.variables[0])])] += table
        changed = {self.slot_of[m] for m, (f, lw) in enumerate(self.tables) if self._changed(f, lw)}
        for slot in changed:
            start, n = self.mod_start[slot], self.mod_len[slot]
            summed = self.ll[start:start + n]
            summed[:] = 0.0
            read = False
            for m in self.members[slot]:
                f, lw = self.tables[m]
                table = lw.log_table(f)
                if table is not None:
                    summed += table.ravel()
                    read = True
            self.active_len[slot] = n if read else 0
