"""The `task` level: the task POMDP declared for any number of targets and articulations.

    task = declare_task(model, from_facts(facts), policy_len=2)
    ...declare pick_place, skill, navigation below it...
    announce(model, task, skills.command_port, retry.outcome_port)   # after the lower levels exist
    # skill outcomes arrive as task.outcome_events(skill, success) (declare_skills(report=...));
    # privileged observations go to task.ports: robot_at, hand (holding flag), object_i, door_j

States `<level>.robot_at` (elsewhere, pick_i, place_i), `<level>.object_i` (at_start, held,
at_goal), `<level>.hand` (empty, holding_i), `<level>.door_<name>` (closed, open); control
`<level>.skill` over TaskStructure.skills (4 per target, open / close per articulation, wait).
Tables and preferences: models.task.tables. The planner enumerates every sequence of
`policy_len` skills ((4N + 2J + 1) ** policy_len policies: 441 for TidyHouse, 169 for SetTable at
policy_len 2) and picks the first skill of the best one; the policy prior charges a small effort
per skill other than wait. The port `<level>.wake` only wakes the level (pick & place retries
exhausted, a wait over). The
level is event-clocked: it runs at the start and on every skill outcome, so after a failure it
plans again from the observed state (a failed place leaves the object held; a dropped object is
at_start again and is picked again).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fg_engine import Event, EventSource, Graph, Model
from fg_engine.variables import Categorical, Control
from models.skills.model_binding import as_model
from fg_engine.discrete.policies import enumerate_policies
from models.task.structure import ACCESS_OUTCOMES, DOOR_STATES, OBJECT_STATES, WAIT, TaskStructure
from models.task.tables import (Preferences, SkillOdds, access_likelihood, door_transition, effort_prior,
                                hand_likelihood, hand_transition, noisy_identity, object_doors, object_preference,
                                object_transition, robot_transition)


@dataclass
class TaskHandles:
    level: str
    structure: TaskStructure
    skill: Control
    robot_at: Categorical
    hand: Categorical
    objects: tuple[Categorical, ...]
    doors: tuple[Categorical, ...]
    ports: dict[str, str] = field(default_factory=dict)

    def chosen(self) -> str:
        """The skill taken at the last run (None before the first)."""
        return None if self.skill.value is None else self.skill.states[self.skill.value]

    def outcome_events(self, skill: str, success: bool) -> list[Event]:
        """What a skill's outcome says about the task's states, as events for its ports."""
        src = f"skill:{skill}"
        if skill == WAIT:
            return [Event(self.ports["wake"], "wake", src)]
        kind, _, tail = skill.rpartition("_")
        if kind in ("move_to_pick", "move_to_place"):
            where = f"{kind[len('move_to_'):]}_{tail}" if success else "elsewhere"
            return [Event(self.ports["robot_at"], where, src)]
        if kind == "pick":
            return [Event(self.ports[f"object_{tail}"], "held" if success else "at_start", src),
                    Event(self.ports["hand"], "holding" if success else "empty", src)]
        if kind == "place":
            return [Event(self.ports[f"object_{tail}"], "at_goal" if success else "held", src),
                    Event(self.ports["hand"], "empty" if success else "holding", src)]
        kind, _, name = skill.partition("_")               # open_<name>, close_<name>
        opened = (kind == "open") == success
        return [Event(self.ports[f"door_{name}"], "open" if opened else "closed", src)]


def declare_task(model_or_graph: Model | Graph, structure: TaskStructure, *, level: str = "task",
                 parent: str | None = None, policy_len: int = 2, gamma: float = 8.0,
                 odds: SkillOdds = SkillOdds(), prefs: Preferences = Preferences(), eps: float = 1e-6,
                 use_states_info_gain: bool = False) -> TaskHandles:
    """Declare the task level; see the module docstring.

    The planner scores policies by utility (risk) only unless `use_states_info_gain`: with the
    privileged observations every state is seen almost exactly (A near the identity, ambiguity
    about 0), so pymdp's state information gain reduces to the entropy of the predicted states
    and would reward skills for their chance of failing (a done task would keep moving about)."""
    m = as_model(model_or_graph)
    ts = structure
    ports: dict[str, str] = {}
    with m.level(level, clock="event", parent=parent):
        robot = m.categorical(f"{level}.robot_at", ts.robot_states, prior=np.eye(len(ts.robot_states))[0])
        hand = m.categorical(f"{level}.hand", ts.hand_states, prior=np.eye(len(ts.hand_states))[0])
        objects = tuple(m.categorical(f"{level}.object_{i}", OBJECT_STATES, prior=np.eye(3)[0])
                        for i in range(len(ts.targets)))
        doors = tuple(m.categorical(f"{level}.door_{a.name}", DOOR_STATES, prior=np.eye(2)[int(a.opened)])
                      for a in ts.articulations)
        skill = m.control(f"{level}.skill", ts.skills)
        m.transition(robot, given=(robot,), by=skill, table=robot_transition(ts, odds))
        for i, obj in enumerate(objects):
            own_doors = tuple(doors[j] for j in object_doors(ts, i))
            m.transition(obj, given=(obj, robot, hand, *own_doors), by=skill, table=object_transition(ts, i, odds))
        m.transition(hand, given=(hand, robot, *doors), by=skill, table=hand_transition(ts, odds))
        for j, door in enumerate(doors):
            m.transition(door, given=(door, robot, hand), by=skill, table=door_transition(ts, j, odds))
        ports["robot_at"] = f"{level}.robot_at"
        m.likelihood(ports["robot_at"], of=robot, table=noisy_identity(len(ts.robot_states), eps),
                     outcomes=ts.robot_states)
        ports["hand"] = f"{level}.hand"
        m.likelihood(ports["hand"], of=hand, table=hand_likelihood(ts, eps), outcomes=("empty", "holding"))
        for i, obj in enumerate(objects):
            ports[f"object_{i}"] = f"{level}.object_{i}"
            m.likelihood(ports[f"object_{i}"], of=obj, table=noisy_identity(3, eps), outcomes=OBJECT_STATES)
            m.preference(ports[f"object_{i}"], log_c=object_preference(ts, i, prefs))
            inside = ts.targets[i].start_inside
            if inside is not None:
                access = f"{level}.access_{i}"
                m.likelihood(access, of=(obj, doors[inside]), table=access_likelihood(), outcomes=ACCESS_OUTCOMES)
                m.preference(access, log_c=[0.0, prefs.access, prefs.access])
        for j, (door, art) in enumerate(zip(doors, ts.articulations)):
            ports[f"door_{art.name}"] = f"{level}.door_{art.name}"
            m.likelihood(ports[f"door_{art.name}"], of=door, table=noisy_identity(2, eps), outcomes=DOOR_STATES)
            if art.close_at_end:
                m.preference(ports[f"door_{art.name}"], log_c=[0.0, -prefs.door])
        # a wake-up (retries exhausted, a wait over): it carries no information
        ports["wake"] = f"{level}.wake"
        m.likelihood(ports["wake"], of=hand, table=np.ones((1, len(ts.hand_states))), outcomes=("wake",))
        policies = enumerate_policies([len(ts.skills)], policy_len)
        m.planner(policy_len=policy_len, gamma=gamma, use_states_info_gain=use_states_info_gain,
                  policy_prior=effort_prior(policies, ts.skills.index(WAIT), gamma * prefs.effort))
    return TaskHandles(level, ts, skill, robot, hand, objects, doors, ports)


class AnnounceChoice(EventSource):
    """After each task-level run: the chosen skill to the skill level's command port, and "start"
    to the pick & place level (both are declared below the task, so attach this last)."""

    def __init__(self, handles: TaskHandles, command_port: str, retry_port: str | None) -> None:
        self.handles, self.command_port, self.retry_port = handles, command_port, retry_port

    def modalities(self) -> tuple[str, ...]:
        return (self.command_port,) + ((self.retry_port,) if self.retry_port else ())

    def poll(self, graph) -> list[Event]:
        chosen = self.handles.chosen()
        if chosen is None:
            return []
        events = [Event(self.command_port, chosen, source=self.handles.level)]
        if self.retry_port:
            events.append(Event(self.retry_port, "start", source=self.handles.level))
        return events


def announce(model_or_graph: Model | Graph, handles: TaskHandles, command_port: str,
             retry_port: str | None = None) -> AnnounceChoice:
    m = as_model(model_or_graph)
    return m.graph.add_event_source(handles.level, AnnounceChoice(handles, command_port, retry_port))
