"""Top-down link into a controller's level: a goal set averaged over a categorical of the level above.

`GoalSetLink` (on fg_engine's link mechanism, DESIGN.md section 9) writes, each time its source
level has run, mu* = sum_k q(u=k) mu*_k over a table of GoalSets (models.goals.average_goal_sets:
vector terms q @ table, headings averaged on the circle) into the controller's goal-set target;
a goal that differs from the current one re-arms the controller's events. The controller must be
declared in the graph that holds the categorical, so one scheduler ticks the level above first.
"""
from __future__ import annotations

from typing import Sequence

from fg_engine.errors import ShapeError
from fg_engine.graph import Graph
from fg_engine.links import Link
from fg_engine.variables import Categorical
from models.goals import GoalSet, average_goal_sets
from models.haif.goal_target import GoalTarget


class GoalSetLink(Link):
    """table: one GoalSet per state of `source` (row k: the goal that state k stands for)."""

    def __init__(self, name: str, source: Categorical, target: GoalTarget, target_level: str,
                 table: Sequence[GoalSet]) -> None:
        super().__init__(name, source.level, target_level)
        # the table is kept by reference: levels that replan rewrite their rows in place
        self.control, self.goal_target, self.table = source, target, table
        if len(self.table) != source.size:
            raise ShapeError(f"goal-set link {name!r}: {source.name!r} has {source.size} states but the table "
                             f"has {len(self.table)} goal sets")
        average_goal_sets(self.table, [1.0] * len(self.table))          # validates every row now

    def averaged(self) -> GoalSet:
        """mu* = sum_k q(u=k) mu*_k over the table."""
        return average_goal_sets(self.table, self.control.probs)

    def propagate(self, graph: Graph) -> None:
        self.goal_target.write(self.averaged())

    def reads(self) -> str | None:
        return self.control.name


def link_goal_set(graph: Graph, source: Categorical, handles, table: Sequence[GoalSet],
                  name: str | None = None) -> GoalSetLink:
    """Declare a GoalSetLink from `source` to the controller `handles` (whole-body or arm)."""
    link = GoalSetLink(name or f"{source.name}->{handles.prefix}.goal", source, handles.goal, handles.level, table)
    return graph.add_link(link)
