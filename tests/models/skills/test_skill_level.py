"""The skill level: exact Bayes step advance on controller events, failures routed to pick_place."""
import numpy as np

from fg_engine import Event, Model, Scheduler
from models.pick_place import declare_pick_place, default_approaches, link_start, report_exhausted
from models.skills.level import (SignalPorts, declare_skills, link_approach, link_command, signal_likelihood,
                                 skill_transition)
from models.skills.manipulation import move, pick
from models.skills.steps import Signal
from task_stub import declare_task_stub

TARGET = np.array([1.0, 2.0, 0.8])
REPORTS = ["move_to_pick_0:ok", "move_to_pick_0:failed", "pick_0:ok", "pick_0:failed"]


def _report(name, success):
    return [Event("task.report", f"{name}:{'ok' if success else 'failed'}", source="skill")]


def _agent():
    m = Model("agent")
    u = declare_task_stub(m, REPORTS)
    approaches = default_approaches()
    retry = declare_pick_place(m, approaches, parent="task")
    skills = [move("move_to_pick_0"), pick("pick_0", TARGET, 0.0, approaches[0])]
    handles = declare_skills(m, skills, parent="pick_place", report=_report, retry_port=retry.outcome_port,
                             retried=["pick_0"], signals=SignalPorts.for_controller("whole_body", "skill.arrived"))
    report_exhausted(m, retry, "skill.give_up")
    link_command(m, u, handles)
    link_start(m, u, retry)
    link_approach(m, retry, handles, {"pick_0": lambda a: pick("pick_0", TARGET, 0.0, a)})
    return m.build(), u, retry, handles, skills


def _command(graph, scheduler, u, handles, name):
    u.probs = np.eye(u.size)[u.index(name)]                 # the task level chose `name`
    for link in graph.links:
        if link.source == "task":
            link.propagate(graph)
    return scheduler.step([Event(handles.command_port, name), Event("pick_place.outcome", "start")])


def test_events_advance_the_steps_by_exact_bayes_and_a_failure_goes_to_pick_place():
    graph, u, retry, handles, skills = _agent()
    scheduler = Scheduler(graph)
    assert scheduler.step() == []                              # the start reports nothing
    _command(graph, scheduler, u, handles, "pick_0")
    step = handles.step
    np.testing.assert_allclose(step.probs, np.eye(step.size)[step.index("pick_0.stand")], atol=1e-12)
    n = step.size                                             # the skills' states, then idle
    B = np.zeros((n, n))
    B[:-1, :-1], B[-1, -1] = skill_transition(skills, 1e-4, 0.1), 1.0
    A = {s: np.append(signal_likelihood(skills, s, 1e-8), 1.0 - 1e-8) for s in Signal}
    expected_states = []
    reached, failed = (Signal.GOAL_REACHED, "whole_body.goal_reached"), (Signal.GRASP_FAILED, "whole_body.grasp_failed")
    reports = []
    for signal, port in [reached] * 5 + [failed, reached, failed]:
        q = step.probs.copy()
        events = scheduler.step([Event(port, 1 if signal is Signal.GRASP_FAILED else 0)])   # EventParams' indices
        expected = (B @ q) * A[signal]
        np.testing.assert_allclose(step.probs, expected / expected.sum(), atol=1e-12)
        assert step.probs.max() > 0.99                        # no belief split between two routes
        expected_states.append(handles.active())
        reports.append([(e.modality, e.observation) for e in events])
    # stand -> unfold -> pregrasp -> reach -> grasp; a goal reached during the grasp is ignored; a
    # refused grasp opens the hand there and closes it again; refused again, it enters the
    # recovery and tells pick_place, which moves to the next approach
    assert expected_states == ["pick_0.unfold", "pick_0.pregrasp", "pick_0.reach", "pick_0.grasp", "pick_0.grasp",
                               "pick_0.reopen", "pick_0.regrasp", "pick_0.back_off"]
    assert reports == [[]] * 7 + [[("pick_place.outcome", "failure")]]
    # the first retry is the same approach (a refused grasp is retried from the same stand)
    assert retry.approach() == default_approaches()[1] == default_approaches()[0]
    first = step.index("pick_0.stand")
    np.testing.assert_allclose(handles.goal_table[first].base_position, skills[1].steps[0].goal.base_position)
    scheduler.step([Event("whole_body.goal_reached", 0)])            # backed off: start over
    assert handles.active() == "pick_0.stand"
    for port in ["goal_reached"] * 4 + ["grasp_failed", "goal_reached", "grasp_failed"]:   # refused twice again
        scheduler.step([Event(f"whole_body.{port}", int(port == "grasp_failed"))])
    assert handles.active() == "pick_0.back_off" and retry.approach() == default_approaches()[2]
    retried = pick("pick_0", TARGET, 0.0, default_approaches()[2])
    np.testing.assert_allclose(handles.goal_table[first].base_position, retried.steps[0].goal.base_position)
    assert not np.allclose(handles.goal_table[first].base_position, skills[1].steps[0].goal.base_position)


def test_a_successful_pick_reports_to_the_task_and_pick_place():
    graph, u, retry, handles, _ = _agent()
    scheduler = Scheduler(graph)
    scheduler.step()
    _command(graph, scheduler, u, handles, "pick_0")
    events = []
    for port in ["goal_reached"] * 4 + ["grasped"] + ["goal_reached"] * 3:
        events = scheduler.step([Event(f"whole_body.{port}", 0)])
    assert handles.active() == "pick_0.done"
    assert [(e.modality, e.observation) for e in events] == [("task.report", "pick_0:ok"),
                                                             ("pick_place.outcome", "success")]
    # Move: waypoint goal-reached events are ignored, the navigation level's arrival ends it
    _command(graph, scheduler, u, handles, "move_to_pick_0")
    scheduler.step([Event("whole_body.goal_reached", 0)])
    assert handles.active() == "move_to_pick_0.navigate"
    events = scheduler.step([Event("skill.arrived", 0)])
    assert handles.active() == "move_to_pick_0.done"
    assert [(e.modality, e.observation) for e in events] == [("task.report", "move_to_pick_0:ok")]
    _command(graph, scheduler, u, handles, "move_to_pick_0")
    events = scheduler.step([Event("whole_body.timeout", 0)])
    assert handles.active() == "move_to_pick_0.failed"
    assert [(e.modality, e.observation) for e in events] == [("task.report", "move_to_pick_0:failed")]


def test_when_every_approach_failed_the_skill_fails_and_the_task_hears_it():
    graph, u, retry, handles, _ = _agent()
    scheduler = Scheduler(graph)
    scheduler.step()
    _command(graph, scheduler, u, handles, "pick_0")
    approaches = []
    for attempt in range(len(default_approaches())):
        for _ in range(4):                                             # stand, unfold, pregrasp, reach
            scheduler.step([Event("whole_body.goal_reached", 0)])
        assert handles.active() == "pick_0.grasp"
        approaches.append(retry.approach())
        scheduler.step([Event("whole_body.grasp_failed", 1)])
        scheduler.step([Event("whole_body.goal_reached", 0)])         # reopened: the regrasp
        assert handles.active() == "pick_0.regrasp"
        events = scheduler.step([Event("whole_body.grasp_failed", 1)])
        if handles.active() == "pick_0.back_off":
            assert [e.observation for e in events] == ["failure"]
            scheduler.step([Event("whole_body.goal_reached", 0)])     # backed off: next approach
    assert approaches == list(default_approaches())                  # each approach once, in order
    # the last failure exhausted pick_place, which gave up: the skill failed and told the task
    assert handles.active() == "pick_0.failed"
    assert [(e.modality, e.observation) for e in events] == [
        ("pick_place.outcome", "failure"), ("skill.give_up", 0), ("task.report", "pick_0:failed")]


def test_a_pick_whose_back_up_times_out_is_done_holding_its_object():
    graph, u, retry, handles, skills = _agent()
    scheduler = Scheduler(graph)
    scheduler.step()
    _command(graph, scheduler, u, handles, "pick_0")
    for port in ["goal_reached"] * 4 + ["grasped"] + ["goal_reached"] * 2:
        scheduler.step([Event(f"whole_body.{port}", 0)])
    assert handles.active() == "pick_0.back_up"
    q = handles.step.probs.copy()
    events = scheduler.step([Event("whole_body.timeout", 0)])        # something behind the base
    n = handles.step.size
    B = np.zeros((n, n))
    B[:-1, :-1], B[-1, -1] = skill_transition(skills, 1e-4, 0.1), 1.0
    expected = (B @ q) * np.append(signal_likelihood(skills, Signal.TIMEOUT, 1e-8), 1.0 - 1e-8)
    np.testing.assert_allclose(handles.step.probs, expected / expected.sum(), atol=1e-12)
    assert handles.active() == "pick_0.done"
    assert [(e.modality, e.observation) for e in events] == [("task.report", "pick_0:ok"),
                                                             ("pick_place.outcome", "success")]
    # a timeout one step earlier (the fold) still fails into the recovery
    _command(graph, scheduler, u, handles, "pick_0")
    for port in ["goal_reached"] * 4 + ["grasped"] + ["goal_reached"]:
        scheduler.step([Event(f"whole_body.{port}", 0)])
    assert handles.active() == "pick_0.fold"
    scheduler.step([Event("whole_body.timeout", 0)])
    assert handles.active() == "pick_0.back_off"


def test_a_recovery_that_times_out_goes_on_to_the_next_approach():
    """An arm jammed against furniture never settles into the recovery's posture: its timeout
    ends it like goal reached, into the next approach's stand (failing the skill there restarted
    it from the first approach, at the same stand)."""
    graph, u, retry, handles, skills = _agent()
    scheduler = Scheduler(graph)
    scheduler.step()
    _command(graph, scheduler, u, handles, "pick_0")
    stands = []
    for _ in range(3):
        scheduler.step([Event("whole_body.timeout", 0)])             # the stand is not reached
        assert handles.active() == "pick_0.back_off"
        scheduler.step([Event("whole_body.timeout", 0)])             # nor the folded posture
        assert handles.active() == "pick_0.stand"
        stands.append(handles.goal_table[handles.step.index("pick_0.stand")].base_position)
    expected = [pick("pick_0", TARGET, 0.0, a).steps[0].goal.base_position for a in default_approaches()[1:4]]
    np.testing.assert_allclose(stands, expected)
