"""The classical baseline (tasks.baseline): mink IK against MuJoCo's own kinematics, the step-advance
rule on scripted readings, the stage-order sequencer against the skill catalog, pure pursuit's
lookahead against plane geometry, and a short episode whose first Move arrives."""
from __future__ import annotations

import robots  # noqa: F401  (GL backend before mujoco)

import mujoco
import numpy as np
import pytest

pytest.importorskip("mink")

from models.goals import GoalSet
from models.navigation import FreeSpace
from models.pick_place.approaches import default_approaches
from models.skills.catalog import skill_catalog
from models.skills.manipulation import wait
from models.skills.posture import ARM_READY, ARM_REST, hand_down
from models.skills.steps import Signal, Step
from models.task.structure import from_facts
from robots.action import ACTION_HIGH, ACTION_LOW
from robots.fetch import fetch_spec
from robots.robot import FetchRobot
from tasks.baseline.advance import AdvanceRule, Outcome, Reading, StepMonitor
from tasks.baseline.ik import FetchIK
from tasks.baseline.pursuit import lookahead_point
from tasks.baseline.sequencer import plan_skills


@pytest.fixture
def robot():
    model = fetch_spec().compile()
    fetch = FetchRobot(model, mujoco.MjData(model))
    fetch.set_arm(ARM_REST)
    yield fetch
    fetch.close()


def _site(robot) -> np.ndarray:
    return robot.data.site_xpos[robot.model.site("ee").id].copy()


# --- IK -------------------------------------------------------------------------------------------
def test_ik_model_matches_the_simulated_ee_pose(robot):
    ik = FetchIK()
    robot.set_base_pose(0.4, -0.3, 0.7)
    robot.set_arm(np.array([0.3, -0.5, 0.2, 1.2, -0.4, 0.9, 0.1]))
    obs = robot.observe()
    ik.sync(obs)
    position, orientation = ik.ee_pose()
    np.testing.assert_allclose(position, _site(robot), atol=1e-9)
    assert abs(abs(orientation @ obs["ee_quat"]) - 1.0) < 1e-9


def test_ik_velocities_move_the_ee_towards_its_goal(robot):
    """Error to the goal, read off MuJoCo's own `ee` site after each physics step, falls every tick."""
    ik = FetchIK()
    goal = GoalSet(ee_position=_site(robot) + np.array([0.25, 0.15, -0.2]), ee_orientation=hand_down(0.0),
                   joints=ARM_READY)
    errors = [np.linalg.norm(_site(robot) - goal.ee_position)]
    for _ in range(12):
        ik.sync(robot.observe())
        action = ik.action(goal)
        assert np.all(action >= ACTION_LOW) and np.all(action <= ACTION_HIGH)
        robot.step(action)
        errors.append(np.linalg.norm(_site(robot) - goal.ee_position))
    assert np.all(np.diff(errors) < 0), errors
    assert errors[-1] < 0.5 * errors[0]


def test_ik_base_goal_respects_the_differential_drive(robot):
    """A base goal beside the robot: the QP's base velocity has no sideways part, the base turns
    towards the goal first, and it gets there."""
    ik = FetchIK()
    goal = GoalSet(base_position=np.array([0.0, 0.6]), base_heading=0.0, joints=ARM_REST)
    ik.sync(robot.observe())
    velocity = ik.velocity(goal)
    yaw = robot.observe()["base_pose"][2]
    vx, vy, omega = velocity[ik._base_dof]
    assert abs(-np.sin(yaw) * vx + np.cos(yaw) * vy) < 1e-9
    assert omega > 0.1                                  # turning left, towards +y
    for _ in range(300):
        ik.sync(robot.observe())
        robot.step(ik.action(goal))
    pose = robot.observe()["base_pose"]
    assert np.linalg.norm(pose[:2] - goal.base_position) < 0.05 and abs(pose[2]) < 0.1


# --- the step-advance rule -------------------------------------------------------------------------
HAND = hand_down(0.0)


def _reading(ee=(0.0, 0.0, 0.0), joints=None, holding=False, base=(0.0, 0.0, 0.0), orientation=HAND) -> Reading:
    return Reading(np.asarray(ee, float), np.asarray(orientation, float), np.asarray(base, float),
                   np.zeros(7) if joints is None else np.asarray(joints, float), holding)


def test_goal_reached_needs_every_term_for_reached_ticks():
    target = np.array([0.5, 0.0, 0.8])
    step = Step("pregrasp", GoalSet(ee_position=target, ee_orientation=HAND, joints=ARM_READY))
    monitor = StepMonitor(step, AdvanceRule(reached_ticks=5))
    joints = np.nan_to_num(ARM_READY)
    near, far = target + [0.015, 0.0, 0.0], target + [0.03, 0.0, 0.0]
    script = [far] + [near] * 4 + [far] + [near] * 5
    outcomes = [monitor.update(_reading(p, joints)) for p in script]
    assert outcomes[:-1] == [Outcome.RUNNING] * 10 and outcomes[-1] is Outcome.DONE
    tilted = StepMonitor(step, AdvanceRule(reached_ticks=1))
    turned = np.array([np.cos(0.06), 0.0, 0.0, np.sin(0.06)])     # 0.12 rad about z
    from models import quaternion as quat
    assert tilted.update(_reading(near, joints, orientation=quat.multiply(turned, HAND))) is Outcome.RUNNING
    wrong_joint = joints.copy()
    wrong_joint[2] = 0.06
    assert tilted.update(_reading(near, wrong_joint)) is Outcome.RUNNING
    assert tilted.update(_reading(near, joints)) is Outcome.DONE


def test_grasp_step_ends_when_holding_and_fails_when_nothing_snaps():
    target = np.array([0.5, 0.0, 0.8])
    grasp = Step("grasp", GoalSet(ee_position=target, ee_orientation=HAND, gripper=1.0), ends_on=Signal.GRASPED,
                 fails_on=(Signal.GRASP_FAILED, Signal.TIMEOUT))
    ok = StepMonitor(grasp, AdvanceRule())
    assert ok.update(_reading(target + [0.1, 0, 0])) is Outcome.RUNNING
    assert ok.update(_reading(target + [0.1, 0, 0], holding=True)) is Outcome.DONE
    refused = StepMonitor(grasp, AdvanceRule(grasp_ticks=10))
    outcomes = [refused.update(_reading(target)) for _ in range(10)]
    assert outcomes == [Outcome.RUNNING] * 9 + [Outcome.FAILED]


def test_release_needs_an_empty_hand_and_timeouts_fail():
    low = np.array([0.5, 0.0, 0.8])
    release = Step("release", GoalSet(ee_position=low, ee_orientation=HAND, gripper=-1.0))
    monitor = StepMonitor(release, AdvanceRule(reached_ticks=1))
    assert monitor.update(_reading(low, holding=True)) is Outcome.RUNNING
    assert monitor.update(_reading(low, holding=False)) is Outcome.DONE
    stuck = StepMonitor(release, AdvanceRule(timeout_ticks=20, stall_ticks=1000))
    outcomes = [stuck.update(_reading(low + [0.1, 0, 0], holding=True)) for _ in range(20)]
    assert outcomes == [Outcome.RUNNING] * 19 + [Outcome.FAILED]
    stalled = StepMonitor(release, AdvanceRule(stall_ticks=7, min_progress=0.02))
    outcomes = [stalled.update(_reading(low + [0.1 - 0.001 * k, 0, 0], holding=True)) for k in range(8)]
    assert outcomes == [Outcome.RUNNING] * 7 + [Outcome.FAILED]     # 7 ticks after the first, < 0.02 gained
    optional = Step("release", release.goal, fails_on=(), also_ends_on=(Signal.TIMEOUT,))
    stalled = StepMonitor(optional, AdvanceRule(stall_ticks=7, min_progress=0.02))
    outcomes = [stalled.update(_reading(low + [0.1 - 0.001 * k, 0, 0], holding=True)) for k in range(8)]
    assert outcomes == [Outcome.RUNNING] * 7 + [Outcome.DONE]       # a step its timeout ends


def test_move_ends_on_the_route_rule_and_wait_on_its_timeout():
    move = Step("navigate", GoalSet(joints=ARM_REST), ends_on=Signal.ARRIVED)
    goal = np.array([2.0, 0.0])
    monitor = StepMonitor(move, AdvanceRule(), arrived=lambda pose: np.linalg.norm(pose[:2] - goal) <= 0.8)
    assert monitor.update(_reading(base=(1.0, 0.0, 0.0))) is Outcome.RUNNING
    assert monitor.update(_reading(base=(1.3, 0.0, 0.0))) is Outcome.DONE
    hold = Step("hold", GoalSet(joints=ARM_REST), ends_on=Signal.TIMEOUT, fails_on=())
    waiting = StepMonitor(hold, AdvanceRule(timeout_ticks=3))
    assert [waiting.update(_reading()) for _ in range(3)] == [Outcome.RUNNING, Outcome.RUNNING, Outcome.DONE]
    # the catalog's wait ends once the arm is folded (a reached goal never times out)
    folded = StepMonitor(wait().steps[0], AdvanceRule(reached_ticks=2, timeout_ticks=100))
    assert [folded.update(_reading(joints=ARM_REST)) for _ in range(2)] == [Outcome.RUNNING, Outcome.DONE]


# --- sequencer, sensing and pursuit ---------------------------------------------------------------
@pytest.fixture(scope="module")
def set_table():
    import gymnasium as gym
    import tasks

    env = gym.make(tasks.ENV_IDS["SetTable"], split="val", index=0)
    try:
        obs, info = env.reset(seed=0)
    finally:
        env.close()
    return obs, info


def test_sequencer_follows_the_stage_list_with_the_catalog_skills(set_table):
    facts = set_table[1]["facts"]
    space = FreeSpace(facts.floor)
    plan = plan_skills(facts, space)
    assert [p.skill.name for p in plan] == [
        "move_to_pick_0", "open_drawer_1", "pick_0", "move_to_place_0", "place_0", "move_to_pick_0",
        "close_drawer_1", "move_to_pick_1", "open_fridge_door", "pick_1", "move_to_place_1", "place_1",
        "move_to_pick_1", "close_fridge_door"]
    catalog = skill_catalog(facts, from_facts(facts), space, default_approaches())
    by_name = {s.name: (s, g) for s, g in zip(catalog.skills, catalog.navigation_goals)}
    for planned in plan:
        skill, goal = by_name[planned.skill.name]
        assert [s.name for s in planned.skill.steps] == [s.name for s in skill.steps]
        for mine, theirs in zip(planned.skill.steps, skill.steps):
            for term in ("ee_position", "ee_orientation", "base_position", "joints"):
                a, b = getattr(mine.goal, term), getattr(theirs.goal, term)
                assert (a is None and b is None) or np.array_equal(a, b, equal_nan=True)
        if planned.navigation_goal is not None:
            np.testing.assert_array_equal(planned.navigation_goal, goal)
    assert facts.stages[0].name == plan[1].stage


def test_a_pick_is_built_where_the_object_is_seen(set_table):
    """The bowl starts in a closed drawer; once the drawer is open the observation sees it 0.3 m
    further out: the pick's grasp goes there. An object seen far from the facts' is another stage's."""
    from tasks.baseline import BaselineAgent

    obs, info = set_table
    agent = BaselineAgent()
    agent.reset(obs, info)
    planned = next(p for p in agent.plan if p.skill.name == "pick_0")
    seen = planned.expected + np.array([-0.3, 0.0, 0.0])
    rebuilt = agent._sensed(planned, {"obj_start": seen})
    grasp = next(s for s in rebuilt.skill.steps if s.name == "grasp")
    np.testing.assert_array_equal(grasp.goal.ee_position, seen)
    assert [s.name for s in rebuilt.skill.steps] == [s.name for s in planned.skill.steps]
    far = agent._sensed(planned, {"obj_start": planned.expected + np.array([2.0, 0.0, 0.0])})
    assert far is planned


def test_pursuit_docks_along_the_goal_heading_and_backs_off_a_wall(robot):
    """Open 6 m square: the Move to a pose facing +y ends (route's Move-done rule) on the line the
    goal heading draws through the goal, facing along it; a base 0.6 m from a wall backs off first."""
    from models.navigation import GridPlanner
    from models.navigation.route import Route
    from models.occupancy import OccupancyGrid
    from tasks.baseline.pursuit import PurePursuit

    grid = OccupancyGrid((-3.0, -3.0), 0.05, np.zeros((120, 120), bool))
    route = Route(GridPlanner(FreeSpace(grid)))
    pursuit = PurePursuit(route)
    goal = np.array([1.5, 1.0, np.pi / 2])
    route.set_goal(goal)
    pursuit.start(robot.observe()["base_pose"])
    for tick in range(600):
        pose = robot.observe()["base_pose"]
        if route.done(pose):
            break
        forward, turn = pursuit.command(pose)
        robot.step(np.r_[forward, turn, np.zeros(8)])
    assert route.done(pose), pose
    assert abs(pose[0] - goal[0]) < 0.1 and pose[1] < goal[1]          # on the dock line, before the goal
    robot.set_base_pose(2.4, 0.0, 0.0)                                   # 0.6 m from the wall at x = 3
    route.set_goal(np.array([0.0, 0.0, 0.0]))
    pursuit.start(robot.observe()["base_pose"])
    forward, turn = pursuit.command(robot.observe()["base_pose"])
    assert forward < 0 and turn == 0.0


def test_lookahead_point_on_the_circle():
    path = np.array([[1.0, 0.0], [1.0, 2.0]])
    point = lookahead_point(np.zeros(2), path, 1.25)     # on x = 1 at distance 1.25: y = 0.75
    np.testing.assert_allclose(point, [1.0, 0.75], atol=1e-12)
    np.testing.assert_allclose(lookahead_point(np.zeros(2), path, 5.0), [1.0, 2.0])


# --- a short episode --------------------------------------------------------------------------------
def test_first_move_of_an_episode_arrives():
    from tasks.baseline import make_baseline
    from tasks.episode_runner import run_episode

    agent = make_baseline()
    poses = []
    row = run_episode(agent, "TidyHouse", "val", 0, 0, max_steps=500,
                      observer=lambda env, obs, action, a: poses.append((len(a.records), obs["base_pose"].copy())))
    assert row["failure"] is None
    first = agent.skill_records()[0]
    assert first["skill"] == "move_to_pick_0" and first["success"]
    stand = agent.plan[0].navigation_goal
    last_of_move = [pose for count, pose in poses if count == 1][-1]
    assert np.linalg.norm(last_of_move[:2] - stand[:2]) <= 0.8
