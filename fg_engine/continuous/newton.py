"""Linearly implicit integration of the predictive-coding flow, for stiff models.

The flow is the same as GradientFlow's, d mu/dt = D mu - dF/dmu (D the generalised shift). Per
step, every factor around the family's variables linearises itself (eps, Pi, Jacobian blocks);
the rule assembles the Gauss-Newton curvature H = sum J^T Pi J and the gradient
g = sum J^T Pi eps over all (variable, row) slots, and takes one linearly implicit (Rosenbrock)
Euler step of size h:

    (I / h + H - D + lambda I) delta = D mu - g,    mu <- mu + delta.

It is stable for any h, so precise kinematic chains relax in a few steps instead of the
thousands an explicit step of stable size needs; as h grows it lands on the flow's fixed point
g = D mu (where the gradient balances the drift), linearised. Constrained beliefs are projected after.
"""
from __future__ import annotations

import numpy as np

from fg_engine.errors import ModelError
from fg_engine.graph import Graph
from fg_engine.level import Level, UpdateRule
from fg_engine.variables import Variable
from fg_engine.continuous.factors import ContinuousFactor
from fg_engine.continuous.flow import _neighbour_factors
from fg_engine.continuous.fused_flow import FusedGaussNewton, add_linearisation, split_gauss_newton
from fg_engine.continuous.layout import LevelLayout
from fg_engine.continuous.linalg import solve
from fg_engine.continuous.variables import Constrained


class SlotIndex:
    """Offsets of every (variable, row) of the updated variables in one flat vector."""

    def __init__(self, variables: list[Variable]) -> None:
        self.variables = variables
        self.offsets: dict[tuple[int, int], int] = {}
        size = 0
        for v in variables:
            for row in range(v.order):
                self.offsets[(id(v), row)] = size
                size += v.dim
        self.size = size


class GaussNewtonFlow(UpdateRule):
    """`iterations` linearly implicit steps of size `step` (h), Levenberg damping `damping` (lambda)."""

    def __init__(self, step: float = 1.0, iterations: int = 1, damping: float = 1e-6) -> None:
        if step <= 0 or iterations < 1 or damping < 0:
            raise ModelError(f"GaussNewtonFlow needs step > 0, iterations >= 1, damping >= 0; "
                             f"got {step}, {iterations}, {damping}")
        self.step_size, self.iterations, self.damping = float(step), int(iterations), float(damping)

    def sweep(self, graph: Graph, level: Level, variables: list[Variable]) -> None:
        key = ("gauss_newton_factors", level.name, tuple(id(v) for v in variables))
        factors, slots = graph.cached(key, lambda: self._prepare(graph, variables))
        for factor in factors:
            factor.refresh()
        for _ in range(self.iterations):
            self.step(factors, slots)

    def lowered(self, graph: Graph, level: Level, variables: list[Variable], lowerings) -> UpdateRule:
        """A fused plan (fg_engine.continuous.fused_flow) where some neighbouring factor lowers:
        those packed, the others on the general path in the same system."""
        key = ("gauss_newton_factors", level.name, tuple(id(v) for v in variables))
        factors, _ = graph.cached(key, lambda: self._prepare(graph, variables))
        layout = LevelLayout.of_level(graph, level)
        groups, general = split_gauss_newton(factors, layout, lowerings)
        return FusedGaussNewton(self, layout, variables, groups, general) if groups else self

    @staticmethod
    def _prepare(graph: Graph, variables: list[Variable]):
        factors = _neighbour_factors(graph, variables)
        for factor in factors:
            if not isinstance(factor, ContinuousFactor):
                raise ModelError(f"GaussNewtonFlow: factor {factor.name!r} does not linearise itself")
        return factors, SlotIndex(variables)

    def system(self, factors: list[ContinuousFactor], slots: SlotIndex) -> tuple[np.ndarray, np.ndarray]:
        """(H (N, N), g (N,)) at the current means."""
        H = np.zeros((slots.size, slots.size))
        g = np.zeros(slots.size)
        for factor in factors:
            lin = factor.linearize()
            if lin is None:
                continue
            placed = []
            for index, row, jac in lin.blocks:
                offset = slots.offsets.get((id(factor.variables[index]), row))
                if offset is not None:
                    placed.append((offset, jac))
            add_linearisation(H, g, lin, placed)
        return H, g

    def step(self, factors: list[ContinuousFactor], slots: SlotIndex) -> None:
        H, g = self.system(factors, slots)
        H[np.diag_indices_from(H)] += self.damping + 1.0 / self.step_size
        drift = np.zeros(slots.size)
        for v in slots.variables:
            for row in range(v.order - 1):
                here, above = slots.offsets[(id(v), row)], slots.offsets[(id(v), row + 1)]
                H[here + np.arange(v.dim), above + np.arange(v.dim)] -= 1.0
                drift[here:here + v.dim] = v.mean[row + 1]
        delta = solve(H, drift - g)
        for v in slots.variables:
            start = slots.offsets[(id(v), 0)]
            v.mean += delta[start:start + v.order * v.dim].reshape(v.order, v.dim)
            if isinstance(v, Constrained):
                v.project()
