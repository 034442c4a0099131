"""The agent on a real episode: every level and the robot's ports are in its one graph, a skill the
task level chooses is the skill level's state (and the controller's goal) within the same tick,
and the scheduler's step is the only place levels are updated."""
import robots  # noqa: F401

import gymnasium as gym
import numpy as np
import pytest

import tasks  # noqa: F401
from models.goals import average_goal_sets
from robots.fetch_agent import make_agent

LEVELS = {"task", "pick_place", "skill", "navigation", "whole_body"}
PORTS = {"whole_body.arm.joints", "whole_body.wheels", "whole_body.base_pose", "whole_body.is_holding",
         "whole_body.arm.obstacles", "navigation.base_pose"}


@pytest.fixture(scope="module")
def episode():
    env = gym.make("aif/SetTable-v0", split="val", index=0)
    obs, info = env.reset(seed=0)
    yield env, obs, info
    env.close()


def test_the_graph_holds_every_level_and_the_robots_ports(episode):
    _, obs, info = episode
    agent = make_agent()
    agent.reset(obs, info)
    graph = agent.levels.graph
    assert set(graph.levels) == LEVELS
    assert PORTS <= set(graph.ports())
    parents = {name: graph.level(name).parent for name in LEVELS}
    assert parents == {"task": None, "pick_place": "task", "skill": "pick_place", "navigation": "skill",
                       "whole_body": "navigation"}
    fed = {reading.port for reading in agent.binding.sensors}
    assert PORTS <= fed                               # the observation dict reaches every robot port


def test_a_chosen_skill_is_the_level_below_within_one_tick(episode):
    _, obs, info = episode
    agent = make_agent()
    agent.reset(obs, info)
    agent.step(obs)
    levels = agent.levels
    chosen = levels.task.chosen()
    assert chosen == "move_to_pick_0"                # SetTable: go to the drawer first
    assert levels.skills.active() == f"{chosen}.navigate"
    route = levels.navigation.route
    np.testing.assert_allclose(route.goal, levels.catalog.navigation_goals[levels.task.skill.index(chosen)])
    # the route is planned at the navigation level's next run; from then on the controller's goal
    # is the navigation level's averaged waypoint goal
    agent.step(obs)
    assert route.has_plan
    expected = average_goal_sets(levels.navigation.goal_table, levels.navigation.waypoint.probs)
    np.testing.assert_allclose(levels.controller.goal.goal.base_position, expected.base_position)


def test_levels_are_updated_only_inside_the_schedulers_step(episode):
    env, _, _ = episode
    obs, info = env.reset(seed=0)
    agent = make_agent()
    agent.reset(obs, info)
    scheduler = agent.scheduler
    calls = {"step": 0, "outside": 0}
    levels = []
    inside = [False]
    step, run = scheduler.step, scheduler._run

    def counted_step(*args, **kwargs):
        calls["step"] += 1
        inside[0] = True
        try:
            return step(*args, **kwargs)
        finally:
            inside[0] = False

    def counted_run(*args, **kwargs):
        calls["outside"] += not inside[0]
        levels.append(args[0].name)
        return run(*args, **kwargs)

    scheduler.step, scheduler._run = counted_step, counted_run
    controls = 60
    for _ in range(controls):
        obs, *_ = env.step(agent.step(obs))
    assert calls["step"] == controls and calls["outside"] == 0
    # whole_body every tick; navigation when its waypoint or route changes; the rest on events
    assert levels.count("whole_body") == controls
    assert 1 <= levels.count("navigation") < controls


def test_without_replanning_a_failed_skill_is_never_reported_to_the_task_level(episode):
    _, obs, info = episode
    from models.agent.hierarchy import AgentConfig, build_agent_graph
    from models.skills.level import OnEntering
    from robots.haif import fetch_chain, fetch_geometry

    for replan, expected in ((True, 2), (False, 0)):
        levels = build_agent_graph(info["facts"], fetch_chain(), fetch_geometry(), AgentConfig(replan=replan))
        failed = [source for source in levels.graph.level("skill").event_sources
                  if isinstance(source, OnEntering) and source.variable is levels.skills.step
                  and levels.skills.step.states[source.index] == "pick_0.failed"]
        events = [e for source in failed for e in source.events]
        assert len(events) == expected                      # pick: object and hand reports, or none
        assert all(e.modality.startswith("task.") for e in events)
