"""Update rules for Gaussian variables: gradient flow on the free energy, and the action flow.

GradientFlow, per gradient step of size dt on every Gaussian of the level (generalised
coordinates, D the shift operator that moves each row up by one):

    mu <- mu + dt (D mu - dF/dmu)      (order 1: mu <- mu - dt dF/dmu)

then each `Constrained` belief is projected (unit quaternions, wrapped angles). It runs
`iterations` steps per tick, after calling every neighbouring factor's `refresh`.
ActionFlow, on `Action` variables only: a Newton step on dF/da, where only the factors that touch
the action contribute (by construction the proprioceptive ones), then a is clipped to its bounds.
"""
from __future__ import annotations

import numpy as np

from fg_engine.errors import ModelError
from fg_engine.factor import GradientFactor
from fg_engine.graph import Graph
from fg_engine.level import Level, UpdateRule
from fg_engine.variables import Variable
from fg_engine.continuous.factors import ContinuousFactor
from fg_engine.continuous.fused_flow import ActionNewtonLowering
from fg_engine.continuous.layout import LevelLayout
from fg_engine.continuous.variables import Action, Clamped, Constrained


def _neighbour_factors(graph: Graph, variables: list[Variable]) -> list[GradientFactor]:
    seen: dict[int, GradientFactor] = {}
    for variable in variables:
        for factor in graph.neighbours(variable):
            if isinstance(factor, GradientFactor):
                seen.setdefault(id(factor), factor)
    return list(seen.values())


def accumulate(factors: list[GradientFactor], variables: list[Variable]) -> dict[int, np.ndarray]:
    """dF/d mean of every variable in `variables` (keyed by id), summed over `factors`."""
    grads = {id(v): np.zeros_like(v.mean) for v in variables}
    for factor in factors:
        if isinstance(factor, ContinuousFactor):
            pairs = zip(factor.variables, factor.gradients())
        else:
            pairs = ((v, factor.gradient(v)) for v in dict.fromkeys(factor.variables))
        for variable, grad in pairs:
            slot = grads.get(id(variable))
            if slot is not None:
                slot += grad
    return grads


class GradientFlow(UpdateRule):
    """`iterations` explicit Euler steps of size `dt` of the predictive-coding flow."""

    def __init__(self, dt: float = 0.01, iterations: int = 1) -> None:
        if dt <= 0 or iterations < 1:
            raise ModelError(f"GradientFlow needs dt > 0 and iterations >= 1, got {dt}, {iterations}")
        self.dt, self.iterations = float(dt), int(iterations)

    def sweep(self, graph: Graph, level: Level, variables: list[Variable]) -> None:
        key = ("gradient_flow_factors", level.name, tuple(id(v) for v in variables))
        factors = graph.cached(key, lambda: _neighbour_factors(graph, variables))
        for factor in factors:
            if isinstance(factor, ContinuousFactor):
                factor.refresh()
        for _ in range(self.iterations):
            self.step(factors, variables)

    def step(self, factors: list[GradientFactor], variables: list[Variable]) -> None:
        grads = accumulate(factors, variables)
        for variable in variables:
            mean, grad = variable.mean, grads[id(variable)]
            if variable.order > 1:
                mean[:-1] += self.dt * (mean[1:] - grad[:-1])
                mean[-1] -= self.dt * grad[-1]
            else:
                mean -= self.dt * grad
            if isinstance(variable, Constrained):
                variable.project()


class ActionFlow(UpdateRule):
    """Action variables: a <- a - gain (H_aa + lambda I)^-1 dF/da, then clipping to the bounds.

    Only the factors that touch the action contribute (by construction the proprioceptive ones),
    H_aa = sum J_a^T Pi J_a is their Gauss-Newton curvature in a (exact: F_p is quadratic in a),
    so with gain 1 one step lands on the minimiser of the proprioceptive free energy.
    """

    def __init__(self, gain: float = 1.0, iterations: int = 1, damping: float = 1e-12) -> None:
        if gain <= 0 or iterations < 1:
            raise ModelError(f"ActionFlow needs gain > 0 and iterations >= 1, got {gain}, {iterations}")
        self.gain, self.iterations, self.damping = float(gain), int(iterations), float(damping)

    def sweep(self, graph: Graph, level: Level, variables: list[Variable]) -> None:
        for variable in variables:
            self.sweep_one(graph, level, variable)

    @staticmethod
    def factors_of(graph: Graph, level: Level, variable: Variable) -> list[GradientFactor]:
        return graph.cached(("action_flow_factors", level.name, id(variable)),
                            lambda: _neighbour_factors(graph, [variable]))

    def sweep_one(self, graph: Graph, level: Level, variable: Variable) -> None:
        for _ in range(self.iterations):
            self.newton_iteration(graph, level, variable)

    def newton_iteration(self, graph: Graph, level: Level, variable: Variable) -> None:
        factors = self.factors_of(graph, level, variable)
        curvature = np.full((variable.dim, variable.dim), 0.0)
        gradient = np.zeros(variable.dim)
        for factor in factors:
            lin = factor.linearize()
            if lin is None:
                continue
            weighted_jac = None
            for index, row, jac in lin.blocks:
                if factor.variables[index] is variable and row == 0:
                    weighted_jac = jac if weighted_jac is None else weighted_jac + jac
            if weighted_jac is not None:
                pj = lin.precision.matrix() @ weighted_jac
                curvature += weighted_jac.T @ pj
                gradient += pj.T @ lin.eps
        curvature[np.diag_indices_from(curvature)] += self.damping
        variable.mean[0] -= self.gain * np.linalg.solve(curvature, gradient)
        variable.project()

    def lowered(self, graph: Graph, level: Level, variables: list[Variable], lowerings) -> UpdateRule:
        """The compiled Newton step for every action whose one neighbouring factor lowers
        (fg_engine.continuous.fused_flow.ActionNewtonLowering); the others stay general."""
        layout = LevelLayout.of_level(graph, level)
        fused = {}
        for variable in variables:
            factors = self.factors_of(graph, level, variable)
            if len(factors) != 1:
                continue
            lowering = lowerings.find(factors[0])
            if isinstance(lowering, ActionNewtonLowering) and all(map(layout.holds, factors[0].variables)):
                fused[id(variable)] = (factors[0], lowering)
        return FusedActionFlow(self, layout, fused) if fused else self


class FusedActionFlow(UpdateRule):
    """ActionFlow with the Newton step of the actions in `fused` (id -> (factor, lowering)) compiled."""

    def __init__(self, flow: ActionFlow, layout: LevelLayout, fused: dict) -> None:
        self.flow, self.layout, self.fused = flow, layout, fused

    def compiled_kernels(self) -> tuple:
        return tuple(kernel for _, lowering in self.fused.values() for kernel in lowering.kernels)

    def sweep(self, graph: Graph, level: Level, variables: list[Variable]) -> None:
        self.layout.check()
        flow = self.flow
        for variable in variables:
            entry = self.fused.get(id(variable))
            if entry is None:
                flow.sweep_one(graph, level, variable)
                continue
            factor, lowering = entry
            box = type(variable) is Action             # its projection is the clip to its bounds
            for _ in range(flow.iterations):
                if not lowering.newton_step(factor, self.layout, flow.gain, flow.damping,
                                            (variable.low, variable.high) if box else None):
                    flow.newton_iteration(graph, level, variable)     # parameters the kernel does not take now
                elif not box:
                    variable.project()


class Hold(UpdateRule):
    """Clamped variables keep the value their Clamp factor wrote."""

    def sweep(self, graph: Graph, level: Level, variables: list[Variable]) -> None:
        return None

