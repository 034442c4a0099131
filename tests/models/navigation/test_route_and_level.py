"""The route (Move done, stalls, replans) and the navigation level's exact Bayes updates."""
import numpy as np
import pytest

from fg_engine import EveryStep, ModelError, Model, Scheduler, WhenChanged
from models.navigation import FreeSpace, GridPlanner
from models.navigation.level import (declare_navigation, link_navigation_goal, navigation_transition,
                                     progress_likelihood, waypoint_states)
from models.navigation.route import Route, RouteRules
from models.occupancy import OccupancyGrid


def _planner() -> GridPlanner:
    occupied = np.zeros((60, 80), bool)
    occupied[:30, 40] = True                     # a wall to drive round
    return GridPlanner(FreeSpace(OccupancyGrid((0.0, 0.0), 0.05, occupied)))


def test_move_done_within_08_m_and_03_rad():
    route = Route(_planner())
    route.set_goal(np.array([3.5, 1.0, 0.5]))
    assert route.done(np.array([3.5 - 0.79, 1.0, 0.5 + 0.29]))
    assert not route.done(np.array([3.5 - 0.81, 1.0, 0.5]))
    assert not route.done(np.array([3.5, 1.0, 0.5 - 0.31]))
    route.set_goal(np.array([3.5, 1.0, np.nan]))          # any heading
    assert route.done(np.array([3.0, 1.0, 3.0]))


def test_waypoints_advance_and_a_stalled_route_replans():
    rules = RouteRules(pass_radius=0.3, stall_ticks=5, min_progress=0.05)
    route = Route(_planner(), rules)
    route.set_goal(np.array([3.5, 0.5, 0.0]))
    pose = np.array([0.5, 0.5, 0.0])
    assert route.observe(pose) == 0 and route.has_plan and route.waypoints.shape[0] >= 2
    np.testing.assert_allclose(route.waypoints[-1], [3.5, 0.5])
    first = route.waypoints[0].copy()
    assert route.observe(np.array([*first, 0.0])) == 1           # reached the first waypoint
    for _ in range(rules.stall_ticks):                           # no progress towards the next one
        route.observe(np.array([*first, 0.0]))
    assert route.replans == 1 and route.active == 0 and not np.allclose(route.waypoints[0], first)


def _upper_level(m: Model):
    with m.level("skill", clock="event"):
        s = m.categorical("mode", 2)
        u = m.control("go", ["stay", "move"])
        m.transition(s, given=(s,), by=u, table=np.stack([np.eye(2)] * 2, axis=-1))
    return u


def test_level_posterior_is_exact_bayes_and_arrival_is_reported():
    m = Model("nav")
    go = _upper_level(m)
    K = 8
    with m.level("arrivals", clock="event"):       # stands in for the skill level's arrival port
        flag = m.categorical("arrived_flag", 2)
        m.likelihood("skill.arrived", of=flag, table=np.eye(2))
    nav = declare_navigation(m, _planner(), parent="skill", max_waypoints=K, arrived_port="skill.arrived",
                             rules=RouteRules(pass_radius=0.2))
    goals = np.array([[np.nan] * 3, [3.5, 0.5, 0.0]])
    link_navigation_goal(m, go, goals, nav)
    graph = m.build()
    scheduler = Scheduler(graph)
    n = len(waypoint_states(K))
    A, B = progress_likelihood(n, 1e-4), navigation_transition(K, 0.1, 0.01)
    graph.observe(nav.pose_port, [0.5, 0.5, 0.0])
    scheduler.step()
    assert nav.progress.outcome == n - 1                          # idle: no goal yet
    go.probs = np.array([0.0, 1.0])
    graph.links[0].propagate(graph)                               # the control's level chose "move"
    graph.observe(nav.pose_port, [0.5, 0.5, 0.0])
    scheduler.step()
    np.testing.assert_allclose(nav.waypoint.probs, A[0] / A[0].sum())   # uniform prior after a new plan
    assert nav.goal_table[0].base_position is not None and nav.goal_table[0].face_goal
    np.testing.assert_allclose(nav.goal_table[0].base_position, nav.route.waypoints[0])
    q = nav.waypoint.probs.copy()
    first = nav.route.waypoints[0]
    graph.observe(nav.pose_port, [*first, 0.0])
    scheduler.step()
    assert nav.progress.outcome == 1
    expected = (B @ q) * A[1]
    np.testing.assert_allclose(nav.waypoint.probs, expected / expected.sum())
    events = []
    for pose in ([3.0, 0.5, 1.0], [3.3, 0.5, 0.1]):               # near but turned, then aligned
        graph.observe(nav.pose_port, pose)
        events += scheduler.step()
    assert nav.progress.outcome == waypoint_states(K).index("arrived")
    assert nav.waypoint.probs[waypoint_states(K).index("arrived")] > 0.99
    assert [e.modality for e in events] == ["skill.arrived"] and events[0].observation == 0
    np.testing.assert_allclose(flag.probs, [1.0, 0.0], atol=1e-12)
    assert nav.goal_table[K].base_heading == pytest.approx(0.0)   # align: the goal heading


def test_a_passage_narrower_than_the_margin_is_planned_on_the_fallback():
    occupied = np.zeros((30, 80), bool)
    occupied[:, 40] = True
    occupied[13:17, 40] = False                  # a 0.2 m gap in a wall at x = 2.0
    grid = OccupancyGrid((0.0, 0.0), 0.05, occupied)
    wide, narrow = FreeSpace(grid, footprint=0.1, margin_cells=2.0), FreeSpace(grid, footprint=0.05, margin_cells=0.0)
    built = []

    def fallback():
        built.append(1)
        return GridPlanner(narrow)

    route = Route(GridPlanner(wide), fallback=fallback)
    route.set_goal(np.array([3.5, 1.3, 0.0]))
    route.observe(np.array([0.5, 1.3, 0.0]))
    assert not route.failed and built == [1]
    path = np.vstack([[0.5, 1.3], route.waypoints])
    assert all(narrow.line_of_sight(a, b) for a, b in zip(path, path[1:]))          # through the gap
    assert np.allclose(route.waypoints[-1], [3.5, 1.3]) and len(route.waypoints) >= 2
    alone = Route(GridPlanner(wide))
    alone.set_goal(np.array([3.5, 1.3, 0.0]))
    alone.observe(np.array([0.5, 1.3, 0.0]))
    assert alone.failed and np.allclose(alone.waypoints, [[3.5, 1.3]])      # the straight-line last resort


def test_each_move_drives_with_its_own_arm_posture():
    m = Model("nav")
    go = _upper_level(m)
    nav = declare_navigation(m, _planner(), parent="skill", max_waypoints=4)
    carry = np.array([-0.45, -1.15, 0.1, 0.45, 0.0, 2.05, 0.0])
    arms = np.stack([np.zeros(7), carry])
    link = link_navigation_goal(m, go, np.array([[np.nan] * 3, [3.5, 0.5, 0.0]]), nav, arms=arms)
    graph = m.build()
    scheduler = Scheduler(graph)
    graph.observe(nav.pose_port, [0.5, 0.5, 0.0])
    scheduler.step()
    go.probs = np.array([0.0, 1.0])
    link.propagate(graph)
    graph.observe(nav.pose_port, [0.5, 0.5, 0.0])
    scheduler.step()
    assert nav.route.has_plan
    assert all(np.array_equal(row.joints, carry) for row in nav.goal_table)
    go.probs = np.array([1.0, 0.0])
    link.propagate(graph)
    assert all(np.array_equal(row.joints, np.zeros(7)) for row in nav.goal_table)
    with pytest.raises(Exception, match="arm postures"):
        link_navigation_goal(m, go, np.array([[np.nan] * 3] * 2), nav, arms=np.zeros((2, 3)))


def test_the_level_runs_when_its_state_or_route_changes_and_settles_as_every_step_would():
    """Driven along its route, the level runs on a change of the observed state or the route and
    on the two steps after; its belief then matches a level run every step to 1e-6 at every step."""
    def declared(clock):
        m = Model("nav")
        go = _upper_level(m)
        nav = declare_navigation(m, _planner(), parent="skill", max_waypoints=8, rules=RouteRules(pass_radius=0.2))
        link = link_navigation_goal(m, go, np.array([[np.nan] * 3, [3.5, 0.5, 0.0]]), nav)
        graph = m.build()
        if clock is not None:
            graph.level("navigation").clock = clock
        return graph, go, nav, link, Scheduler(graph)

    on_change, every = declared(None), declared(EveryStep())
    runs, keys = [], []
    for k in range(60):
        for graph, go, nav, link, scheduler in (on_change, every):
            if k == 1:
                go.probs = np.array([0.0, 1.0])
                link.propagate(graph)
            route = nav.route
            x = 0.5 + 0.1 * k if k < 30 else 3.5                  # along the bottom, then waiting there
            graph.observe(nav.pose_port, [x, 0.5, 0.0])
            ran = len(scheduler.free_energy_history["navigation"])
            scheduler.step()
            if nav is on_change[2]:
                runs.append(len(scheduler.free_energy_history["navigation"]) > ran)
                keys.append((nav.progress.outcome, route.revision))
        np.testing.assert_allclose(on_change[2].waypoint.probs, every[2].waypoint.probs, atol=1e-6)
    nav = on_change[2]
    assert nav.progress.outcome == waypoint_states(8).index("arrived") and nav.route.goal is not None
    changed = [k for k in range(60) if k == 0 or keys[k] != keys[k - 1]]
    assert [k for k, ran in enumerate(runs) if ran] == sorted({c + d for c in changed for d in range(3)})
    assert sum(runs) < 10 and len(changed) >= 3                   # start, new goal, plan, ..., arrival
    assert all(runs[:4])                                          # the start, the new goal, its plan


def test_when_changed_runs_on_a_new_key_then_settles_then_waits_for_events():
    key = [0]
    clock = WhenChanged(lambda: key[0], settle=2)
    due = [clock.due(0, False)]
    due += [clock.due(k, False) for k in range(1, 5)]                 # step 0, its two settle steps, then idle
    key[0] = 1
    due += [clock.due(k, False) for k in range(5, 9)]
    due += [clock.due(9, True)]                                       # an event wakes it anyway
    assert due == [True, True, True, False, False, True, True, True, False, True]
    with pytest.raises(ModelError, match="settle"):
        WhenChanged(lambda: 0, settle=-1)
