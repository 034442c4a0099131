"""The `skill` level: the active step of the chosen skill's goal sequence.

    skills = declare_skills(model, [move("move_to_pick_0"), pick("pick_0", ...), ...], parent="task",
                            signals=SignalPorts.for_controller("whole_body", arrived="skill.arrived"),
                            report=task.outcome_events, retry_port=retry.outcome_port)
    link_command(model, task.skill, skills)           # the task's choice -> the first step's prior
    link_approach(model, retry, skills, {"pick_0": lambda a: pick("pick_0", c, front, a), ...})
    # down: skills.goal_table (one GoalSet per state) is the table the whole-body goal link averages

State `<level>.step` over every skill's states (`Skill.state_names`: its steps, its detours, its
recovery, done, failed), then `idle` (the start, before the first command: absorbing, holding
`idle_goal`).
Event-clocked: it runs on the task level's command (port `<level>.command`, outcomes the
skill names) and on each signal (one port per Signal, `SignalPorts`).

    B[s' | step j]: stays with `stay`, fails (into the recovery, else failed) with `fail` when the
        step has failure signals, takes each branch with `fail`, else goes on (Skill.routes: to
        step j + 1, or done after the last step, or a detour's `then`; the recovery goes back to
        the first step); done and failed are absorbing.
    A_m[occurred | s']: 1 - eps when signal m leads into s' (the predecessor's ending or failing
        signal) or when s' is a step that ignores m (neither it nor a predecessor listens to m);
        eps otherwise. A_command[k | s']: 1 - eps for
        the states of skill k.

So each event gives q = normalise(B q . A_m[occurred]): an ending signal advances, an ignored one
(e.g. a waypoint's goal reached during Move) keeps the step, a failure enters the recovery. The
likelihood sees only the new state, and most steps are both entered and ended by "goal reached",
so it is B that tells advancing from staying: `stay` must be small (an advance keeps about
(1 - stay - fail) / (1 - fail) of the mass) and eps smaller still (an ignored signal keeps about
stay / (stay + eps)). The mass an advance leaves behind accumulates over a skill's steps, and a
failure route carries only `fail` of the mass that takes it, so at stay = 1e-3 a second refused
grasp left 2 % of the belief one step past the stand; 1e-4 (eps 1e-8) keeps it under 0.3 %. On
entering done or failed the level sends `report(skill name, success)` up; entering a recovery sends
"failure" and entering done "success" to `retry_port` (the pick & place level).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping, Sequence

import numpy as np

from fg_engine import Event, EventSource, Graph, Link, Model
from fg_engine.discrete.links import BayesianModelAverage
from fg_engine.errors import ModelError
from fg_engine.variables import Categorical, Control
from models.goals import GoalSet
from models.haif.events import EventParams
from models.pick_place import Approach, PickPlaceHandles
from models.skills.model_binding import as_model
from models.skills.posture import ARM_REST
from models.skills.steps import Signal, Skill, SkillError

#: the skill level's initial state: no skill chosen yet
IDLE = "idle"


@dataclass(frozen=True)
class SignalPorts:
    """Signal -> (port, observation index meaning "it occurred") as the emitting level sends it."""

    ports: Mapping[Signal, tuple[str, int]]

    @classmethod
    def for_controller(cls, prefix: str = "whole_body", arrived: str = "skill.arrived",
                       params: EventParams = EventParams(), arrived_index: int = 0,
                       give_up: str = "skill.give_up") -> "SignalPorts":
        """The whole-body controller's event ports `<prefix>.<signal>` with the observation
        indices of its EventParams, the navigation level's arrival port and the pick & place
        level's give-up port (observation 0)."""
        index = {Signal.GOAL_REACHED: params.goal_reached_observation, Signal.GRASPED: params.grasped_observation,
                 Signal.GRASP_FAILED: params.grasp_failed_observation, Signal.TIMEOUT: params.timeout_observation}
        ports = {s: (f"{prefix}.{s.value}", index[s]) for s in index}
        ports[Signal.ARRIVED] = (arrived, arrived_index)
        ports[Signal.GIVE_UP] = (give_up, 0)
        return cls(ports)


def skill_transition(skills: Sequence[Skill], stay: float, fail: float) -> np.ndarray:
    """B[s', s] over the concatenated state_names of `skills`: from each step `stay` on itself,
    `fail` along each failure or branch route, the rest along its ending route."""
    n = sum(len(k.state_names) for k in skills)
    B = np.zeros((n, n))
    offset = 0
    for skill in skills:
        routes = skill.routes()
        for here, out in enumerate(routes):
            B[offset + here, offset + here] += stay
            for route in out:
                weight = fail if route.kind != "end" else 1.0 - stay - fail * (len(out) - 1)
                B[offset + route.target, offset + here] += weight
        done = offset + len(routes)
        B[done, done] = B[done + 1, done + 1] = 1.0
        offset += len(skill.state_names)
    return B


def signal_likelihood(skills: Sequence[Skill], signal: Signal, eps: float) -> np.ndarray:
    """A_m[occurred, s'] as a vector (n,): 1 - eps where `signal` leads into s' or s' ignores it.

    A step ignores a signal it does not listen to, unless a predecessor listens to it (then the
    signal is the predecessor's ending or failure and must not look like staying: without this, a
    grasp failure would look as likely in the step after the grasp as in the recovery)."""
    occurred = []
    for skill in skills:
        own = skill.all_steps()
        leads = [False] * (len(own) + 2)
        preds: list[list] = [[] for _ in leads]
        for step, out in zip(own, skill.routes()):
            for route in out:
                leads[route.target] |= signal in route.signals
                preds[route.target].append(step)
        ignores = [signal not in step.listens() and not any(signal in p.listens() for p in before)
                   for step, before in zip(own, preds)] + [False, False]
        occurred += [a or b for a, b in zip(leads, ignores)]
    return np.where(np.array(occurred), 1.0 - eps, eps)


def command_likelihood(skills: Sequence[Skill], eps: float) -> np.ndarray:
    """A_command[k, s'] (n_skills, n): 1 - eps on skill k's states, the rest shared."""
    sizes = [len(k.state_names) for k in skills]
    owner = np.repeat(np.arange(len(skills)), sizes)
    A = np.full((len(skills), len(owner)), eps / max(len(skills) - 1, 1))
    A[owner, np.arange(len(owner))] = 1.0 - eps if len(skills) > 1 else 1.0
    return A


class OnEntering(EventSource):
    """Sends `events` once each time q(state) rises to `threshold` (re-armed when it falls below)."""

    def __init__(self, variable: Categorical, state: str, events: Sequence[Event], threshold: float = 0.5) -> None:
        self.variable, self.index, self.events = variable, variable.index(state), tuple(events)
        self.threshold, self.armed = float(threshold), True

    def modalities(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(e.modality for e in self.events))

    def poll(self, graph) -> list[Event]:
        if self.variable.probs[self.index] < self.threshold:
            self.armed = True
            return []
        if not self.armed:
            return []
        self.armed = False
        return list(self.events)


class StepEntries(EventSource):
    """Counts entries into the most probable state of `variable`: polled after every run of its
    level, `count` grows whenever that state differs from the one after the last run. A skill that
    fails and is chosen again within one tick goes failed -> first step in two runs of the level;
    the controller's goal link sees only the tick's end, the same step as before, and re-arms its
    events on the count (its timeout would otherwise stay spent and the step wait forever)."""

    def __init__(self, variable: Categorical) -> None:
        self.variable, self.count, self._last = variable, 0, None

    def modalities(self) -> tuple[str, ...]:
        return ()

    def poll(self, graph) -> list[Event]:
        state = int(np.argmax(self.variable.probs))
        if state != self._last:
            self.count += 1
            self._last = state
        return []


@dataclass
class SkillHandles:
    """The level name, its state, the skills in state order and the goal table (one GoalSet per
    state of `step`, rewritten in place by the approach link); entries: counts the steps entered."""

    level: str
    step: Categorical
    skills: tuple[Skill, ...]
    goal_table: list[GoalSet]
    entries: StepEntries

    @property
    def command_port(self) -> str:
        return f"{self.level}.command"

    def skill_index(self, name: str) -> int:
        for k, skill in enumerate(self.skills):
            if skill.name == name:
                return k
        raise SkillError(f"no skill named {name!r}; skills are {[k.name for k in self.skills]}")

    def first_state(self, name: str) -> int:
        return self.step.index(self.skills[self.skill_index(name)].state_names[0])

    def active(self) -> str:
        """The most probable state, e.g. 'pick_0.grasp'."""
        return self.step.states[int(np.argmax(self.step.probs))]

    def write_skill(self, skill: Skill) -> None:
        """Replace the goal rows of the skill named skill.name (same states) in place."""
        old = self.skills[self.skill_index(skill.name)]
        if old.state_names != skill.state_names:
            raise SkillError(f"skill {skill.name!r} changed its steps: {old.state_names} -> {skill.state_names}")
        first = self.step.index(skill.state_names[0])
        self.goal_table[first:first + len(skill.state_names)] = skill.goals()


def declare_skills(model_or_graph: Model | Graph, skills: Sequence[Skill], *, level: str = "skill",
                   parent: str | None = None, signals: SignalPorts = SignalPorts.for_controller(),
                   report: Callable[[str, bool], Sequence[Event]] | None = None, retry_port: str | None = None,
                   retried: Sequence[str] = (), stay: float = 1e-4, fail: float = 0.1,
                   eps: float = 1e-8, idle_goal: GoalSet = GoalSet(joints=ARM_REST)) -> SkillHandles:
    """Declare the skill level (event-clocked); see the module docstring. `retried`: names of the
    skills whose recoveries and successes are reported to `retry_port`."""
    skills = tuple(skills)
    names = [k.name for k in skills]
    if not skills or len(set(names)) != len(names):
        raise SkillError(f"declare_skills needs skills with unique names, got {names}")
    m = as_model(model_or_graph)
    # a last state `idle` (the start: no skill yet; absorbing, it ignores every signal) holds `idle_goal`
    states = [s for k in skills for s in k.state_names] + [IDLE]
    table = [g for k in skills for g in k.goals()] + [idle_goal]
    n = len(states)
    B = np.zeros((n, n))
    B[:-1, :-1], B[-1, -1] = skill_transition(skills, stay, fail), 1.0
    A_command = np.hstack([command_likelihood(skills, eps), np.full((len(skills), 1), 1.0 / len(skills))])
    with m.level(level, clock="event", parent=parent):
        step = m.categorical(f"{level}.step", states, prior=np.eye(n)[-1])
        m.transition(step, given=(step,), table=B)
        m.likelihood(f"{level}.command", of=step, table=A_command, outcomes=names)
        for signal, (port, index) in signals.ports.items():
            occurred = np.append(signal_likelihood(skills, signal, eps), 1.0 - eps)
            A = np.stack([1.0 - occurred, occurred]) if index == 1 else np.stack([occurred, 1.0 - occurred])
            if index not in (0, 1):
                raise ModelError(f"signal {signal.value!r}: observation index must be 0 or 1, got {index}")
            m.likelihood(port, of=step, table=A)
        for skill in skills:
            done, failed = skill.state_names[-2], skill.state_names[-1]
            tell = skill.name in retried and retry_port is not None
            if tell and skill.recovery is None:
                raise SkillError(f"skill {skill.name!r} is retried but has no recovery step")
            success = list(report(skill.name, True)) if report else []
            failure = list(report(skill.name, False)) if report else []
            if tell:
                success.append(Event(retry_port, "success", source=level))
                m.emit(OnEntering(step, skill.state_names[-3], [Event(retry_port, "failure", source=level)]))
            if success:
                m.emit(OnEntering(step, done, success))
            if failure:
                m.emit(OnEntering(step, failed, failure))
        entries = m.emit(StepEntries(step))
    return SkillHandles(level, step, skills, table, entries)


def link_command(model_or_graph: Model | Graph, control: Control, handles: SkillHandles,
                 name: str | None = None) -> BayesianModelAverage:
    """p(step) = sum_a q(control = a) D_a, D_a one-hot on the first step of the skill named after
    the control's state a (every control state must name a skill)."""
    m = as_model(model_or_graph)
    priors = np.zeros((handles.step.size, control.size))
    for a, action in enumerate(control.states):
        priors[handles.first_state(action), a] = 1.0
    return m.link_prior(control, handles.step, priors, name=name)


class ApproachLink(Link):
    """pick_place -> skill: the most probable approach rebuilds the goal rows of the retried skills."""

    def __init__(self, name: str, retry: PickPlaceHandles, handles: SkillHandles,
                 builders: Mapping[str, Callable[[Approach], Skill]]) -> None:
        super().__init__(name, retry.level, handles.level)
        self.retry, self.handles, self.builders = retry, handles, dict(builders)

    def reads(self) -> str:
        return self.retry.approach_state.name

    def writes(self) -> str:
        return self.handles.step.name

    def propagate(self, graph: Graph) -> None:
        approach = self.retry.approach()
        for build in self.builders.values():
            self.handles.write_skill(build(approach))


def link_approach(model_or_graph: Model | Graph, retry: PickPlaceHandles, handles: SkillHandles,
                  builders: Mapping[str, Callable[[Approach], Skill]], name: str | None = None) -> ApproachLink:
    """Declare the approach link; builders: skill name -> function of the approach giving the skill."""
    m = as_model(model_or_graph)
    for skill_name in builders:
        handles.skill_index(skill_name)
    return m.graph.add_link(ApproachLink(name or f"{retry.level}->{handles.level}.goals", retry, handles, builders))
