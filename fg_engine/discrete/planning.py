"""The update rule for controls: plan with the level's planner, then (optionally) act."""
from __future__ import annotations

from fg_engine.errors import ModelError
from fg_engine.graph import Graph
from fg_engine.level import Level, UpdateRule
from fg_engine.discrete.fused_planner import FusedPlanning
from fg_engine.discrete.lowering import PlannerLowering
from fg_engine.discrete.planner import PolicyPlanner
from fg_engine.discrete.selection import ActionSelection, MostProbablePolicy, act
from fg_engine.variables import Variable


def level_planners(graph: Graph, level: Level) -> list[PolicyPlanner]:
    return graph.cached(("planners", level.name),
                        lambda: [f for f in graph.level_factors(level.name) if isinstance(f, PolicyPlanner)])


class PlanActions(UpdateRule):
    """q(pi) from expected free energy for every planner on the level; with a `selection`, the
    chosen first-step actions become the controls' values (the actions taken), which the next
    time advance uses. `selection=None` only plans (the caller acts).

    Lowered (`lowered`), every planner with a lowering is evaluated by the fused kernel and the
    others on the general path, with the same selection."""

    def __init__(self, selection: ActionSelection | None = MostProbablePolicy()) -> None:
        self.selection = selection

    def sweep(self, graph: Graph, level: Level, variables: list[Variable]) -> None:
        planners = level_planners(graph, level)
        if not planners:
            raise ModelError(f"level {level.name!r} has controls {[v.name for v in variables]} but no planner")
        for planner in planners:
            planner.plan()
            self.act(planner)

    def compiled_kernels(self) -> tuple:
        return PolicyPlanner.kernels

    def act(self, planner: PolicyPlanner) -> None:
        act(self.selection, planner)

    def lowered(self, graph: Graph, level: Level, variables: list[Variable], lowerings) -> UpdateRule:
        planners = level_planners(graph, level)
        lowered, general = lowerings.split(planners, PlannerLowering)
        if not lowered:
            return self
        return FusedPlanning([lowering.pack(p) for p, lowering in lowered], general, self.selection)
