"""Where the object of the current stage is now: a pick's goals follow it.

The benchmark's goal sensors give the current stage's object centre and its goal centre (HAB's
start and goal position sensors; the observation's `obj_start`, `obj_goal`). The skill catalog
builds each pick from the object's start in the facts; an object knocked aside since (by the
held object on the way past, by an earlier failed grasp) is then not where the hand closes, and
every retry fails the same way. The sighting is a clamped variable of the skill level fed by port
`skill.sighting` [start (3), goal (3)] every tick; each time the skill level runs (a pick begins,
a step ends, a grasp fails and the retry starts over) `SightingLink` rebuilds the goal rows of the
pick whose target has that goal when, during that pick and before its grasp closes, the object
lies more than `tolerance` m from the pick's target; likewise a door close, before it holds the
handle, is rebuilt for the door's angle when the handle (a Close stage's start) lies more than
`tolerance` m from where its rows expect it. The link runs down from the skill level to the
controller's, whose goals the rows are.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from fg_engine import Graph, Link, Model
from fg_engine.continuous import Clamp, Clamped
from models.pick_place import Approach
from models.skills.catalog import SkillCatalog
from models.skills.level import SkillHandles
from models.skills.model_binding import as_model

#: the pick's steps before its grasp closes: the target may still move there
BEFORE_THE_GRASP = ("stand", "unfold", "in_front", "pregrasp", "reach", "grasp", "reopen", "regrasp", "back_off")
#: a door close's steps before it holds the handle
BEFORE_THE_HANDLE = ("stand", "approach", "reach", "grasp")


class SightingLink(Link):
    """sighting (Clamped, dim 6) -> the skill level's goal table; approach: () -> the approach the
    retried skills are built with now."""

    def __init__(self, name: str, sighting: Clamped, skills: SkillHandles, catalog: SkillCatalog,
                 approach: Callable[[], Approach], controller_level: str, tolerance: float = 0.05) -> None:
        super().__init__(name, skills.level, controller_level)
        self.sighting, self.skills, self.catalog, self.approach = sighting, skills, catalog, approach
        self.tolerance = float(tolerance)
        self.retargets = 0

    def reads(self) -> str:
        return self.sighting.name

    def writes(self) -> str:
        return self.skills.step.name

    def propagate(self, graph: Graph) -> None:
        seen = self.sighting.mean[0]
        start, goal = seen[:3], seen[3:]
        skill, _, step = self.skills.active().partition(".")
        if skill in self.catalog.closings:
            self._follow_door(skill, step, start, goal)
            return
        matches = np.flatnonzero(np.linalg.norm(self.catalog.goals - goal, axis=1) < 1e-6)
        if len(matches) != 1:
            return
        i = int(matches[0])
        if skill != f"pick_{i}" or step not in BEFORE_THE_GRASP:
            return
        if np.linalg.norm(start - self.catalog.starts[i]) <= self.tolerance:
            return
        self.catalog.starts[i] = start
        self.skills.write_skill(self.catalog.builders[skill](self.approach()))
        self.retargets += 1

    def _follow_door(self, skill: str, step: str, handle: np.ndarray, closed: np.ndarray) -> None:
        """A door close before its grasp: rebuilt for the angle the handle is seen at (the door
        swings on after the open lets go, 1.9 to 2.36 rad against the 2.2 it is built for)."""
        closing = self.catalog.closings[skill]
        door = closing.door
        if step not in BEFORE_THE_HANDLE or np.linalg.norm(door.handle_at(0.0) - closed) > self.tolerance:
            return
        if np.linalg.norm(door.handle_at(closing.built_for) - handle) <= self.tolerance:
            return
        closing.built_for = door.joint_at(handle)
        self.skills.write_skill(closing.build(closing.built_for))
        self.retargets += 1


def declare_sighting(model_or_graph: Model | Graph, skills: SkillHandles, catalog: SkillCatalog,
                     approach: Callable[[], Approach], controller_level: str) -> tuple[str, SightingLink]:
    """The sighting variable on the skill level, its port `<skill level>.sighting` and the link to
    `controller_level`; returns (port, link)."""
    m = as_model(model_or_graph)
    graph, level = m.graph, skills.level
    sighting = graph.add_variable(Clamped(f"{level}.sighting", dim=6, order=1, level=level))
    port = f"{level}.sighting"
    graph.add_factor(Clamp(f"{level}.sighting_sensor", port, sighting, level=level))
    link = graph.add_link(SightingLink(f"{level}.sighting->{controller_level}.goals", sighting, skills, catalog,
                                       approach, controller_level))
    return port, link
