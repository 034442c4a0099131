"""Top-down goal link (Bayesian model average of set-points) and the continuous level's events."""
from __future__ import annotations

import numpy as np

from fg_engine import Categorical, Gaussian, Graph, Scheduler
from fg_engine.continuous import Attractor, DynamicsFactor, GaussNewtonFlow, GoalAverage, GoalReached, GraspFailed


def test_goal_average_is_the_posterior_weighted_set_point():
    graph = Graph()
    graph.add_level("skills")
    graph.add_level("haif", parent="skills")
    u = graph.add_variable(Categorical("u", states=("left", "front", "right"), level="skills"))
    attractor = Attractor(3, 0.0)
    setpoints = np.array([[0.0, 1.0, 0.5], [1.0, 0.0, 0.5], [0.0, -1.0, 0.5]])
    link = graph.add_link(GoalAverage("approach", u, attractor, "haif", setpoints, gains=[1.0, 2.0, 4.0]))
    u.set_probs(np.array([0.2, 0.5, 0.3]))
    link.propagate(graph)
    np.testing.assert_allclose(attractor.setpoint, 0.2 * setpoints[0] + 0.5 * setpoints[1] + 0.3 * setpoints[2])
    assert np.isclose(attractor.gain, 0.2 * 1 + 0.5 * 2 + 0.3 * 4)


def test_linked_goal_drives_the_belief_and_goal_reached_fires_once_after_n_ticks():
    """A one-hot q(u) selects set-point k; the belief's flow reaches it; GoalReached fires on
    the N-th consecutive tick under the threshold, once."""
    graph = Graph()
    graph.add_level("haif")
    x = graph.add_variable(Gaussian("x", dim=2, order=2, level="haif"))
    u = Categorical("u", states=("a", "b"), probs=np.array([0.0, 1.0]))
    attractor = Attractor(2, 0.0)
    GoalAverage("goal", u, attractor, "haif", np.array([[1.0, 1.0], [2.0, -1.0]]), gains=[1.0, 1.0]).propagate(graph)
    graph.add_factor(DynamicsFactor("dyn", x, [(attractor, ())], 1.0, level="haif"))
    graph.level("haif").rules[Gaussian] = GaussNewtonFlow(step=0.1, iterations=1)
    distance = lambda g: float(np.linalg.norm(x.value - attractor.setpoint))   # noqa: E731
    reached = GoalReached("reached", distance, threshold=0.05, ticks=4, observation=0, source="haif")
    graph.level("haif").event_sources.append(reached)
    scheduler = Scheduler(graph)
    fired, under = [], 0
    for tick in range(200):
        events = scheduler.step()
        under = under + 1 if distance(graph) < 0.05 else 0
        if events:
            fired.append((tick, under, events[0].modality))
    assert len(fired) == 1
    tick, under_at_fire, modality = fired[0]
    assert under_at_fire == 4 and modality == "reached"
    np.testing.assert_allclose(x.value, [2.0, -1.0], atol=0.05)


def test_grasp_failed_reports_once_when_the_hand_stays_empty():
    graph = Graph()
    state = {"commanded": False, "holding": False}
    source = GraspFailed("grasp", lambda g: state["commanded"], lambda g: state["holding"], ticks=3)
    out = [len(source.poll(graph)) for _ in range(2)]          # nothing commanded
    state["commanded"] = True
    out += [len(source.poll(graph)) for _ in range(5)]          # fires on the 3rd tick, once
    state["holding"] = True
    out += [len(source.poll(graph)) for _ in range(3)]          # holding: no failure
    assert out == [0, 0, 0, 0, 1, 0, 0, 0, 0, 0]


def test_goal_timeout_fires_once_on_a_stall_or_the_deadline_and_never_after_reaching():
    from fg_engine.continuous import GoalTimeout
    graph, errors, reached = Graph(), iter([]), {"yes": False}
    source = GoalTimeout("timeout", lambda g: next(errors), threshold=1.0, max_ticks=10, stall_ticks=3,
                         min_progress=0.1, reached=lambda g: reached["yes"])
    errors = iter([5.0, 4.0, 3.9, 3.8, 3.7, 3.0, 2.9])           # falls, then < 10 % for 3 ticks
    assert [len(source.poll(graph)) for _ in range(5)] == [0, 0, 0, 0, 1]
    errors = iter([1.5] * 3)
    assert [len(source.poll(graph)) for _ in range(3)] == [0, 0, 0]   # fired: silent until reset
    source.reset()
    errors = iter(50.0 * 0.8 ** np.arange(12))                      # steady progress: the deadline
    assert [len(source.poll(graph)) for _ in range(12)] == [0] * 9 + [1, 0, 0]
    source.reset()
    reached["yes"] = True
    errors = iter([9.0] * 20)
    assert sum(len(source.poll(graph)) for _ in range(20)) == 0      # reached: no timeout
    source.reset()
    reached["yes"] = False
    errors = iter([np.inf] * 20)
    assert sum(len(source.poll(graph)) for _ in range(20)) == 0      # no goal: no timeout


def test_grasped_reports_once_per_attempt_when_the_flag_turns():
    from fg_engine.continuous import Grasped
    graph = Graph()
    state = {"commanded": False, "holding": False}
    source = Grasped("grasped", lambda g: state["commanded"], lambda g: state["holding"])
    out = [len(source.poll(graph))]
    state["commanded"] = True
    out += [len(source.poll(graph)) for _ in range(2)]
    state["holding"] = True
    out += [len(source.poll(graph)) for _ in range(3)]
    state["commanded"], state["holding"] = False, False          # released
    out += [len(source.poll(graph))]
    state["commanded"], state["holding"] = True, True            # a new attempt that holds at once
    out += [len(source.poll(graph))]
    assert out == [0, 0, 0, 1, 0, 0, 0, 1]


def test_differenced_velocities_equal_their_numpy_definition_bit_for_bit_periodic_ones_wrapped():
    """(p - p_prev) / dt with the periodic components' differences wrapped by fg_engine.angles.wrap."""
    from fg_engine.angles import wrap
    from fg_engine.continuous import Action, Proprioception
    x = Gaussian("x", dim=3, order=2)
    periodic = np.array([False, True, False])
    sensor = Proprioception("p", "wheels", (x,), Action("a", dim=3), position_precision=1.0, velocity_precision=1.0,
                            dt=1.0 / 30.0, differenced=True, periodic=periodic)
    rng = np.random.default_rng(3)
    previous = None
    for _ in range(500):
        positions = rng.uniform(-4.0, 4.0, 3)            # jumps across +-pi on the periodic one
        sensor.observe(positions)
        step = np.zeros(3) if previous is None else positions - previous
        step[periodic] = wrap(step[periodic])
        expected = np.concatenate([positions, step / (1.0 / 30.0)])
        assert sensor.sensed.tobytes() == expected.tobytes()
        previous = positions


def test_differenced_proprioception_and_the_action_box():
    """Positions only: velocity = (p - p_prev) / dt, zero on the first datum and after forget();
    the action box follows the sensed positions."""
    from fg_engine.continuous import Action, Proprioception
    x = Gaussian("x", dim=2, order=2)
    a = Action("a", dim=2)
    def box(p, low, high):
        low[:], high[:] = -np.abs(p), np.abs(p) + 1.0
    sensor = Proprioception("p", "wheels", (x,), a, position_precision=1.0, velocity_precision=1.0, dt=0.5,
                            differenced=True, action_box=box)
    sensor.observe(np.array([1.0, 2.0]))
    np.testing.assert_array_equal(sensor.sensed, [1.0, 2.0, 0.0, 0.0])
    sensor.observe(np.array([1.5, 1.0]))
    np.testing.assert_array_equal(sensor.sensed, [1.5, 1.0, 1.0, -2.0])
    np.testing.assert_array_equal(a.low, [-1.5, -1.0])
    np.testing.assert_array_equal(a.high, [2.5, 2.0])
    sensor.forget()
    sensor.observe(np.array([3.0, 3.0]))
    np.testing.assert_array_equal(sensor.sensed[2:], [0.0, 0.0])
