"""The pick & place retry model: exact Bayes on outcomes and the approach order on failures."""
import numpy as np
import pytest

from fg_engine import Event, EventSource, Model, Scheduler
from models.pick_place import (Approach, ApproachError, Grasp, declare_pick_place, default_approaches, link_start,
                               retry_likelihood, retry_transition)


class StartRetry(EventSource):
    """The task level's announcement: each time it chooses, the retry model starts afresh."""

    def poll(self, graph):
        return [Event("pick_place.outcome", "start", source="task")]

    def modalities(self):
        return ("pick_place.outcome",)


def _model(approaches):
    m = Model("retry")
    with m.level("task", clock="event"):
        s = m.categorical("task.s", 2)
        u = m.control("task.skill", ["pick_0", "place_0"])
        m.transition(s, given=(s,), by=u, table=np.stack([np.eye(2)] * 2, axis=-1))
        flag = m.categorical("task.flag", 2)
        m.likelihood("task.pick_place_failed", of=flag, table=np.eye(2))
    retry = declare_pick_place(m, approaches, parent="task", fail=0.3, eps=1e-3,
                               exhausted_port="task.pick_place_failed", exhausted_observation=1)
    link_start(m, u, retry)
    m.graph.add_event_source("task", StartRetry())      # a downward announcement: after the port exists
    return m.build(), retry


def test_tables():
    B, A = retry_transition(3, 0.3), retry_likelihood(3, 1e-3)
    np.testing.assert_allclose(B.sum(axis=0), 1.0)
    np.testing.assert_allclose(A.sum(axis=0), 1.0)
    np.testing.assert_allclose(B[:, 0], [0, 0.3, 0, 0.7, 0])
    np.testing.assert_allclose(B[:, 2], [0, 0, 0, 0.7, 0.3])     # after the last approach: exhausted
    np.testing.assert_allclose(A[:, 1], [5e-4, 5e-4, 0.999])


def test_failures_walk_the_approaches_and_success_ends_it():
    approaches = default_approaches()[:3]
    graph, retry = _model(approaches)
    scheduler = Scheduler(graph)
    scheduler.step()              # the task level runs, its link sets D = approach_0, "start" consumes it
    B, A = retry_transition(3, 0.3), retry_likelihood(3, 1e-3)
    port = retry.outcome_port
    np.testing.assert_allclose(retry.approach_state.probs, np.eye(5)[0], atol=1e-15)
    q = retry.approach_state.probs.copy()
    order = [retry.approach()]
    for k in range(2):
        events = scheduler.step([Event(port, "failure")])
        expected = (B @ q) * A[2]
        np.testing.assert_allclose(retry.approach_state.probs, expected / expected.sum(), atol=1e-12)
        q = retry.approach_state.probs.copy()
        order.append(retry.approach())
        assert events == []
    assert order == list(approaches)                             # approach 0, 1, 2 in turn
    events = scheduler.step([Event(port, "failure")])            # the last one failed too: exhausted
    # the exhausted event woke the task level in the same tick; its link and "start" restarted the
    # approaches: posterior = normalise(D . A[start]) with D = approach_0
    assert [(e.modality, e.observation) for e in events] == [("task.pick_place_failed", 1),
                                                             ("pick_place.outcome", "start")]
    np.testing.assert_allclose(retry.approach_state.probs, np.eye(5)[0], atol=1e-15)
    q = retry.approach_state.probs.copy()
    scheduler.step([Event(port, "success")])
    expected = (B @ q) * A[1]
    np.testing.assert_allclose(retry.approach_state.probs, expected / expected.sum(), atol=1e-12)
    assert retry.approach_state.probs[3] > 0.99                  # succeeded


def test_approach_geometry_and_validation():
    top = Approach(np.pi / 2, stand_distance=0.6, grasp=Grasp.TOP, pregrasp=0.2)
    target = np.array([1.0, 2.0, 0.8])
    np.testing.assert_allclose(top.stand(target, front=0.0), [1.0, 2.6, -np.pi / 2], atol=1e-12)
    np.testing.assert_allclose(top.pregrasp_point(target, 0.0), [1.0, 2.0, 1.0])
    side = Approach(0.0, grasp=Grasp.SIDE, pregrasp=0.1)
    np.testing.assert_allclose(side.pregrasp_point(target, np.pi), [0.9, 2.0, 0.8], atol=1e-12)
    with pytest.raises(ApproachError):
        Approach(stand_distance=3.0)
    with pytest.raises(ApproachError):
        declare_pick_place(Model("x"), [])
