"""Fused plans of the continuous rules: lowered factors packed into the same Gauss-Newton system.

`GaussNewtonFlow.lowered` (fg_engine.continuous.newton) asks the scheduler's `Lowerings` for a
`GaussNewtonLowering` of each factor around the family's variables. Lowered factors are packed,
per lowering, into a `TermGroup` that writes their (eps, J, Pi) into H = sum J^T Pi J and
g = sum J^T Pi eps with compiled kernels; the other factors linearise themselves on the general
path and are added into the same H and g; `implicit_update` then takes GaussNewtonFlow's step.
Which factor goes where is decided per factor when the plan is built (a factor whose variables a
plan cannot hold runs general too). Groups re-read their factors' parameters every tick (what a
user changes between ticks takes effect, as on the general path); state lives in one
`LevelLayout` whose views the variables keep.

`ActionFlow.lowered` likewise runs the Newton step of an action whose one neighbouring factor has
an `ActionNewtonLowering` in compiled form, the others on the general path.
"""
from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from fg_engine.factor import Factor
from fg_engine.level import UpdateRule
from fg_engine.lowering import Lowering
from fg_engine.variables import Variable
from fg_engine.fast_call import FastCall
from fg_engine.continuous.layout import LevelLayout, implicit_update
from fg_engine.continuous.sparse_lu import elimination_order, mark_block, symbolic_lu
from fg_engine.continuous.variables import Constrained

Column = tuple[Variable, int]        # a Jacobian block's (variable, row of its mean)


class Slots:
    """Slot (index in the system) of every updated (variable, row); -1 for the others."""

    def __init__(self) -> None:
        self._slots: dict[tuple[int, int], int] = {}
        self.size = 0

    def add(self, variable: Variable, row: int) -> None:
        self._slots[(id(variable), row)] = self.size
        self.size += variable.dim

    def __call__(self, variable: Variable | None, row: int = 0) -> int:
        return -1 if variable is None else self._slots.get((id(variable), row), -1)


class TermGroup(ABC):
    """The factors of one lowering in one plan, packed for its kernels."""

    #: False for groups of factors without energy: the plan neither refreshes nor assembles them
    writes = True
    #: the numba kernels its refresh and assemble call (compiled together when the plan is built)
    kernels: tuple = ()

    def __init__(self, layout: LevelLayout) -> None:
        self.layout = layout
        self.factors: list[Factor] = []

    def add(self, factor: Factor) -> None:
        self.factors.append(factor)

    @abstractmethod
    def columns(self, factor: Factor) -> list[Column]:
        """The (variable, row) blocks `factor`'s Jacobian can have (for slots and sparsity)."""

    def coupled(self, factor: Factor) -> list[list[Column]]:
        """The sets of `factor`'s columns whose blocks of H can be nonzero together (each set's
        blocks pairwise), for the order of the slots; by default all its columns together."""
        return [self.columns(factor)]

    @abstractmethod
    def finish(self, slots: Slots) -> list[tuple]:
        """Pack the factors (slots known now); return the blocks of H the kernels write, each
        (slots (K,), lo (K,) | None, hi (K,) | None) as `sparse_lu.mark_block` takes them."""

    @abstractmethod
    def refresh(self) -> None:
        """Once per tick, before the steps: re-read parameters and per-tick data of the factors."""

    def switched(self) -> list[tuple | None]:
        """Blocks written only while their term exists (e.g. a repulsor with no obstacle near),
        left out of the sparsity pattern while it does not; one per entry of `switches()` (None:
        an entry whose block is in the static pattern)."""
        return []

    def switches(self) -> np.ndarray:
        """Which switched blocks are written this tick (bool, after `refresh`)."""
        return np.zeros(0, np.bool_)

    @abstractmethod
    def assemble(self, H: np.ndarray, g: np.ndarray) -> None:
        """Add every packed factor's J^T Pi J and J^T Pi eps at the current X."""


class GaussNewtonLowering(Lowering):
    """A Gaussian factor kind that a fused GaussNewtonFlow packs: `new_group` makes the group its
    factors go into (one group per lowering object and plan)."""

    @abstractmethod
    def new_group(self, layout: LevelLayout) -> TermGroup:
        """An empty group over `layout`."""


class ActionNewtonLowering(Lowering):
    """A factor kind whose action Newton step (fg_engine.continuous.flow.ActionFlow) is compiled."""

    #: the numba kernels `newton_step` calls (compiled together when the plan is built)
    kernels: tuple = ()

    @abstractmethod
    def newton_step(self, factor: Factor, layout: LevelLayout, gain: float, damping: float, bounds=None) -> bool:
        """a <- a - gain (S^T Pi S + damping I)^-1 S^T Pi eps for `factor`'s action, then clipped
        to bounds (low, high) if given (an Action's projection; None: the caller projects);
        False (nothing done) when the factor's parameters of the moment are not what it packs."""


class FusedGaussNewton(UpdateRule):
    """GaussNewtonFlow's sweep with `groups` packed and `general` factors linearising themselves."""

    def __init__(self, flow, layout: LevelLayout, variables: list[Variable], groups: list[TermGroup],
                 general: list) -> None:
        self.flow, self.layout, self.groups, self.general = flow, layout, groups, general
        touched = {(id(v), row) for grp in groups for f in grp.factors for v, row in grp.columns(f)}
        touched |= {(id(v), row) for f in general for v, row in _general_columns(f)}
        rows = [(v, row) for v in variables for row in range(v.order) if row < v.order - 1 or (id(v), row) in touched]
        slots = Slots()
        for k in elimination_order(self._linked(rows, groups, general), [v.dim for v, _ in rows]):
            slots.add(*rows[k])
        self.slots = slots
        self.var_rows = np.array([[layout.offset(v, row), v.dim, slots(v, row), slots(v, row + 1),
                                   int(row + 1 < v.order)] for v, row in rows], np.int64).reshape(-1, 5)
        pattern = np.zeros((slots.size, slots.size), bool)
        for grp in groups:
            for block in grp.finish(slots):
                mark_block(pattern, *block)
        self.switched = [grp for grp in groups if grp.switched()]
        self.groups = [grp for grp in groups if grp.writes]
        for f in general:
            mark_block(pattern, [s for v, row in _general_columns(f) if slots(v, row) >= 0
                                 for s in range(slots(v, row), slots(v, row) + v.dim)])
        for v, row in rows:
            if slots(v, row + 1) >= 0:
                pattern[np.arange(slots(v, row), slots(v, row) + v.dim),
                        np.arange(slots(v, row + 1), slots(v, row + 1) + v.dim)] = True
        self.pattern, self._factored, self._signature = pattern, {}, None
        self._update = FastCall(implicit_update)
        self.H, self.g, self.delta = np.zeros((slots.size, slots.size)), np.zeros(slots.size), np.zeros(slots.size)
        self._select(tuple(grp.switches().tobytes() for grp in self.switched))
        unit, wrapped, self.projected = [], [], []
        for v in variables:
            if not isinstance(v, Constrained):
                continue
            compiled = v.compiled_projection()
            if compiled is None:
                self.projected.append(v)
                continue
            unit += [(layout.offset(v) + start, size) for start, size in compiled[0]]
            wrapped += [layout.offset(v) + i for i in compiled[1]]
        self.unit_blocks = np.array(unit, np.int64).reshape(-1, 2)
        self.wrapped = np.array(wrapped, np.int64)

    def compiled_kernels(self) -> tuple:
        return (implicit_update,) + tuple(kernel for grp in self.groups for kernel in grp.kernels)

    @staticmethod
    def _linked(rows: list[tuple[Variable, int]], groups: list[TermGroup], general: list) -> np.ndarray:
        """(R, R) bool: which updated (variable, row)s a factor (`TermGroup.coupled`; a general
        factor's columns all together) or the drift D couples, for the order of the slots:
        eliminated in minimum degree order, the sparse LU has little fill-in."""
        index = {(id(v), row): k for k, (v, row) in enumerate(rows)}
        linked = np.zeros((len(rows), len(rows)), bool)
        cliques = [[(id(v), row) for v, row in columns] for grp in groups for f in grp.factors
                   for columns in grp.coupled(f)]
        cliques += [[(id(v), row) for v, row in _general_columns(f)] for f in general]
        cliques += [[(id(v), row), (id(v), row + 1)] for v, row in rows]
        for clique in cliques:
            members = [index[key] for key in clique if key in index]
            linked[np.ix_(members, members)] = True
        return linked

    def _select(self, signature: tuple) -> None:
        """The symbolic LU of the pattern with the switched blocks that are on (cached)."""
        if signature == self._signature:
            return
        if signature not in self._factored:
            pattern = self.pattern.copy()
            for grp, on in zip(self.switched, signature):
                for block, written in zip(grp.switched(), np.frombuffer(on, np.bool_)):
                    if written and block is not None:
                        mark_block(pattern, *block)
            lu = symbolic_lu(pattern)
            self._factored[signature] = (tuple(lu[k] for k in ("lower_ptr", "lower_idx", "upper_ptr", "upper_runs")),
                                         lu["flat"])
        self.lu, self.flat = self._factored[signature]
        self._signature = signature
        self.H[:] = 0.0                       # entries outside the new pattern must read zero
        self.g[:] = 0.0

    def sweep(self, graph=None, level=None, variables=None) -> None:
        self.layout.check()
        for factor in self.general:
            factor.refresh()
        groups = self.groups
        for grp in groups:
            grp.refresh()
        if self.switched:
            self._select(tuple([grp.switches().tobytes() for grp in self.switched]))
        X, H, g, general = self.layout.X, self.H, self.g, self.general   # H, g cleared: at the start, after each step
        step, damping, delta, var_rows, lu = self.flow.step_size, self.flow.damping, self.delta, self.var_rows, self.lu
        unit_blocks, wrapped, flat, update = self.unit_blocks, self.wrapped, self.flat, self._update
        for _ in range(self.flow.iterations):
            for grp in groups:
                grp.assemble(H, g)
            if general:
                self._add_general(H, g)
            update(X, H, g, delta, step, damping, var_rows, *lu, unit_blocks, wrapped, flat)
            for v in self.projected:
                v.project()

    def _add_general(self, H: np.ndarray, g: np.ndarray) -> None:
        for factor in self.general:
            place_linearization(H, g, self.slots, factor)


def _general_columns(factor) -> list[Column]:
    """Every (variable, row) a factor on the general path may place a Jacobian block at."""
    return [(v, row) for v in factor.variables for row in range(getattr(v, "order", 1))]


def add_linearisation(H: np.ndarray, g: np.ndarray, lin, placed: list[tuple[int, np.ndarray]]) -> None:
    """H += J^T P J and g += J^T P eps for a factor's linearisation `lin`, its Jacobian blocks
    `placed` as (offset into the state, block (m, k)) pairs (none: nothing to add)."""
    if not placed:
        return
    P = lin.precision.matrix()
    weighted = P @ lin.eps
    for oa, ja in placed:
        g[oa:oa + ja.shape[1]] += ja.T @ weighted
        pja = ja.T @ P
        for ob, jb in placed:
            H[oa:oa + ja.shape[1], ob:ob + jb.shape[1]] += pja @ jb


def place_linearization(H: np.ndarray, g: np.ndarray, slots: Slots, factor) -> None:
    """Add `factor`'s own linearisation into (H, g) as GaussNewtonFlow.system places it (the
    general path beside packed factors, and a group's fallback for a factor whose parameters of
    the moment its kernel does not take, e.g. a precision replaced by a full matrix)."""
    lin = factor.linearize()
    if lin is None:
        return
    placed = [(slots(factor.variables[i], row), jac) for i, row, jac in lin.blocks]
    add_linearisation(H, g, lin, [(s, jac) for s, jac in placed if s >= 0])


def split_gauss_newton(factors: list, layout: LevelLayout, lowerings) -> tuple[list[TermGroup], list]:
    """(groups of the factors `lowerings` lowers and `layout` holds, the other factors)."""
    lowered, general = lowerings.split(factors, GaussNewtonLowering)
    groups: dict[int, TermGroup] = {}
    for factor, lowering in lowered:
        if not all(layout.holds(v) for v in factor.variables):
            general.append(factor)
            continue
        if id(lowering) not in groups:
            groups[id(lowering)] = lowering.new_group(layout)
        groups[id(lowering)].add(factor)
    return list(groups.values()), general
