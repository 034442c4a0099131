"""The `pick_place` level: the retry model of the seed paper (its figure 2c).

    retry = declare_pick_place(model, approaches=default_approaches(), parent="task")
    ...declare the skill level...
    report_exhausted(model, retry, "skill.give_up")     # no approach left: the skill fails
    # task level: link_start(model, task_control, retry) and, each time it chooses, the event
    # Event(retry.outcome_port, "start"); the skill level reports "success" / "failure"

State `<level>.approach` over approach_0 .. approach_{M-1}, succeeded, exhausted: the approach in
use (or how the attempt ended). Outcomes of the modality `<level>.outcome`: start, success, failure.

    B[s' | approach_k]: approach_{k+1} (exhausted after the last) with probability `fail`,
                        succeeded with 1 - fail; succeeded and exhausted are absorbing.
    A[o | s']: start <- approach_0; success <- succeeded; failure <- approach_k (k >= 1), exhausted;
               1 - eps for the outcome that leads into s', the rest shared by the other outcomes.

So each failure moves the belief to the next approach, q = normalise(B q . A[failure]), and a
success ends the attempt. The task level's link sets the prior to approach_0 each time it runs,
and its "start" event consumes that prior (posterior = normalise(D . A[start])). On entering
`exhausted` the level emits Event(exhausted_port, exhausted_observation): to the skill level's
give-up port (`report_exhausted`, after the skill level is declared), which fails the skill and so
reports the failure to the task level with what it means for the task's states.
`handles.approach()` is the most probable approach (the level's action, which the skill level's
approach link turns into goal parameters).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from fg_engine import Event, Graph, Model
from fg_engine.discrete import WhenBelief
from fg_engine.discrete.links import BayesianModelAverage
from fg_engine.variables import Categorical, Control
from models.pick_place.approaches import Approach, ApproachError
from models.skills.model_binding import as_model

OUTCOMES = ("start", "success", "failure")


def approach_states(count: int) -> list[str]:
    return [f"approach_{k}" for k in range(count)] + ["succeeded", "exhausted"]


def retry_transition(count: int, fail: float) -> np.ndarray:
    """B[s', s] over approach_states(count)."""
    n = count + 2
    B = np.zeros((n, n))
    for k in range(count):
        B[k + 1 if k + 1 < count else n - 1, k] = fail
        B[count, k] = 1.0 - fail
    B[count, count] = B[n - 1, n - 1] = 1.0
    return B


def retry_likelihood(count: int, eps: float) -> np.ndarray:
    """A[o, s'] over OUTCOMES x approach_states(count)."""
    lead = np.full(count + 2, OUTCOMES.index("failure"))
    lead[0], lead[count] = OUTCOMES.index("start"), OUTCOMES.index("success")
    A = np.full((len(OUTCOMES), count + 2), eps / (len(OUTCOMES) - 1))
    A[lead, np.arange(count + 2)] = 1.0 - eps
    return A


@dataclass
class PickPlaceHandles:
    level: str
    approach_state: Categorical
    approaches: tuple[Approach, ...]

    @property
    def outcome_port(self) -> str:
        return f"{self.level}.outcome"

    def approach(self) -> Approach:
        """The most probable approach in use (the last one once the attempt has ended)."""
        q = self.approach_state.probs[: len(self.approaches)]
        return self.approaches[int(np.argmax(q))]

    @property
    def start_prior(self) -> np.ndarray:
        return np.eye(self.approach_state.size)[0]


def declare_pick_place(model_or_graph: Model | Graph, approaches: Sequence[Approach], *,
                       level: str = "pick_place", parent: str | None = None, fail: float = 0.3,
                       eps: float = 1e-3, exhausted_port: str | None = None,
                       exhausted_observation: int = 1) -> PickPlaceHandles:
    """Declare the retry level (event-clocked) over `approaches` in retry order."""
    approaches = tuple(approaches)
    if not approaches or not all(isinstance(a, Approach) for a in approaches):
        raise ApproachError("declare_pick_place needs a non-empty sequence of Approach")
    if not 0.0 < fail < 1.0:
        raise ApproachError(f"failure probability must lie in (0, 1), got {fail}")
    m = as_model(model_or_graph)
    count = len(approaches)
    with m.level(level, clock="event", parent=parent):
        state = m.categorical(f"{level}.approach", approach_states(count), prior=np.eye(count + 2)[0])
        m.transition(state, given=(state,), table=retry_transition(count, fail))
        m.likelihood(f"{level}.outcome", of=state, table=retry_likelihood(count, eps), outcomes=OUTCOMES)
        if exhausted_port is not None:
            m.emit(WhenBelief(state, ["exhausted"], 0.5, Event(exhausted_port, exhausted_observation, source=level)))
    return PickPlaceHandles(level, state, approaches)


def report_exhausted(model_or_graph: Model | Graph, handles: PickPlaceHandles, port: str,
                     observation: int = 0) -> WhenBelief:
    """Attach the exhausted report to a port declared after this level (e.g. the skill level's
    give-up port, SignalPorts' Signal.GIVE_UP)."""
    m = as_model(model_or_graph)
    source = WhenBelief(handles.approach_state, ["exhausted"], 0.5, Event(port, observation, source=handles.level))
    return m.graph.add_event_source(handles.level, source)


def link_start(model_or_graph: Model | Graph, control: Control, handles: PickPlaceHandles,
               name: str | None = None) -> BayesianModelAverage:
    """Top-down from the task level's control: every choice starts at approach_0."""
    m = as_model(model_or_graph)
    priors = np.repeat(handles.start_prior[:, None], control.size, axis=1)
    return m.link_prior(control, handles.approach_state, priors, name=name)
