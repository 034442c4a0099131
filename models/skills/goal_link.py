"""The one goal-set link into the whole-body controller, composed from the skill and navigation
levels (the controller's goal target takes one GoalSet and a second link would overwrite it).

    link_controller_goals(graph, skills, navigation, whole_body_handles)

Each time the skill level or the navigation level runs (`AfterSkills` runs it after the skill
level: the navigation level runs only when its waypoint or route changes), the link writes: while
q(navigation idle) >= 0.5, the skill level's goal, average_goal_sets(skills.goal_table, q(step));
otherwise the navigation level's, average_goal_sets(navigation.goal_table, q(waypoint)) (the
active waypoint with the arm folded). Both tables are read live: replans and the approach link
rewrite them in place. Writing an unchanged goal changes nothing, so the two runs of one tick
write the goal once; all of them run before the controller's level.
"""
from __future__ import annotations

import numpy as np

from fg_engine import Graph, Link
from models.goals import GoalSet, average_goal_sets
from models.haif.links import GoalSetLink
from models.navigation.level import NavigationHandles
from models.skills.level import SkillHandles


class ControllerGoalLink(GoalSetLink):
    """navigation.waypoint -> the controller's goal target; see the module docstring."""

    def __init__(self, name: str, skills: SkillHandles, navigation: NavigationHandles, controller) -> None:
        super().__init__(name, navigation.waypoint, controller.goal, controller.level, navigation.goal_table)
        self.skills, self.navigation = skills, navigation
        self.idle = navigation.waypoint.index("idle")
        self._stage: tuple[str, int, int] | None = None
        self._key = None

    def _source(self):
        """The variable whose table drives the controller now: navigation's unless it is idle."""
        waypoint = self.navigation.waypoint
        return self.skills.step if waypoint.probs[self.idle] >= 0.5 else waypoint

    def averaged(self) -> GoalSet:
        source = self._source()
        table = self.skills.goal_table if source is self.skills.step else self.navigation.goal_table
        return average_goal_sets(table, source.probs)

    def propagate(self, graph: Graph) -> None:
        """Write the averaged goal; entering a new step or waypoint re-arms the controller's events
        even when its goal equals the last one (a stand where navigation arrived is a new goal to
        reach and to time out, although it asks for the same pose), and so does a step entered again
        within one tick (a failed skill chosen again: `SkillHandles.entries`)."""
        source = self._source()
        entered = self.skills.entries.count if source is self.skills.step else 0
        stage = (source.name, int(np.argmax(source.probs)), entered)
        table = self.skills.goal_table if source is self.skills.step else self.navigation.goal_table
        # the average is a pure function of the belief and the table's rows: skip it when neither
        # changed (most ticks: the skill level runs on events only)
        key = (source.name, source.probs.tobytes(), tuple(map(id, table)))
        changed = key != self._key and self.goal_target.write(self.averaged())
        if not changed and stage != self._stage:
            self.goal_target.rearm()
        self._stage, self._key = stage, key

    def reads(self) -> str:
        return self.navigation.waypoint.name


class AfterSkills(Link):
    """The controller goal link run after the skill level too (one link, one record of the last
    goal and stage: run from either level, it writes and re-arms once per change)."""

    def __init__(self, link: ControllerGoalLink) -> None:
        super().__init__(f"{link.name} (after {link.skills.level})", link.skills.level, link.target)
        self.link = link

    def propagate(self, graph: Graph) -> None:
        self.link.propagate(graph)

    def reads(self) -> str:
        return self.link.skills.step.name


def link_controller_goals(graph: Graph, skills: SkillHandles, navigation: NavigationHandles, controller,
                          name: str | None = None) -> ControllerGoalLink:
    """controller: the whole-body (or arm) declaration's handles (`goal`, `level`, `prefix`)."""
    link = ControllerGoalLink(name or f"{navigation.level}+{skills.level}->{controller.prefix}.goal",
                              skills, navigation, controller)
    graph.add_link(link)
    graph.add_link(AfterSkills(link))
    return link
