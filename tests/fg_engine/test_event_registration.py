"""Event sources are checked when attached: a modality must be a port or a declared sink."""
from __future__ import annotations

import numpy as np
import pytest

from fg_engine import Event, Graph, Model, Scheduler
from fg_engine.continuous import GoalReached
from fg_engine.discrete import WhenBelief
from fg_engine.errors import UnknownModalityError


def two_levels(modality: str, to_caller: bool = False) -> Model:
    m = Model("up")
    with m.level("top", clock="event"):
        item = m.categorical("item", 2)
        m.likelihood("outcome", of=item, table=np.eye(2))
    with m.level("bottom", parent="top"):
        cell = m.categorical("cell", 2, prior=[0.0, 1.0])
        m.emit(WhenBelief(cell, ["1"], 0.9, Event(modality, 1)), to_caller=to_caller)
    return m


def test_a_typo_in_the_modality_is_refused_at_registration_naming_it() -> None:
    with pytest.raises(UnknownModalityError, match="'outcme'.*outcome"):
        two_levels("outcme")


def test_a_port_above_receives_the_event_and_ticks_its_level() -> None:
    graph = two_levels("outcome").build()
    scheduler = Scheduler(graph)
    scheduler.step()            # step 0: both run, the event fires and wakes the top level
    np.testing.assert_allclose(graph.variable("item").probs, [0.0, 1.0], atol=1e-12)


def test_a_declared_sink_goes_back_to_the_caller() -> None:
    graph = two_levels("reached", to_caller=True).build()
    assert graph.sinks() == ["reached"]
    events = Scheduler(graph).step()
    assert [(e.modality, e.observation) for e in events] == [("reached", 1)]


def test_goal_reached_for_an_unknown_modality_is_refused() -> None:
    graph = Graph("controller")
    graph.add_level("arm")
    source = GoalReached("arm.goal_reachd", lambda g: 0.0, 0.1, 1)
    with pytest.raises(UnknownModalityError, match="arm.goal_reachd"):
        graph.add_event_source("arm", source)
    graph.declare_sink("arm.goal_reached")
    with pytest.raises(UnknownModalityError):
        graph.add_event_source("arm", source)
    graph.add_event_source("arm", source, to_caller=True)
    assert graph.level("arm").event_sources == [source]
