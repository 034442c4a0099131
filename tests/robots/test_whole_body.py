"""Whole-body HAIF on the simulated Fetch (robots.robot.FetchRobot, the base driving under its own
servos, never teleported): an end-effector target at table height 1.5 m beyond the arm's
stationary reach is reached within 0.02 m in at most 600 control steps, and base goals written
waypoint by waypoint (as the navigation level does: the active waypoint, faced, advanced within
0.3 m) drive the base through them while the arm holds its travel configuration."""
from __future__ import annotations

import numpy as np
import pytest

from models.goals import GoalSet
from robot_scenes import build
from robots.haif import fetch_whole_body

TABLE_HEIGHT = 0.75


def tick(robot, controller):
    robot.step(controller.step(robot.observe()))


def stationary_reach(controller, rng, samples=3000):
    """Largest horizontal distance from the shoulder (first joint) to the ee point over random
    configurations inside the limits, base at the origin."""
    handles = controller.handles
    chain = handles.arm.chain
    lower = np.where(np.isfinite(chain.lower), chain.lower, -np.pi)
    upper = np.where(np.isfinite(chain.upper), chain.upper, np.pi)
    base = np.zeros(3)
    shoulder = handles.arm.predicted_poses(np.zeros(chain.n_joints), handles.to_root(base))[0][:3]
    best = 0.0
    for q in rng.uniform(lower, upper, size=(samples, chain.n_joints)):
        ee = handles.ee_position(q, base)
        best = max(best, float(np.linalg.norm(ee[:2] - shoulder[:2])))
    return best, shoulder


@pytest.mark.parametrize("direction", [0.0, np.pi / 2], ids=["front", "beside"])
def test_target_beyond_reach_is_reached_by_driving_and_turning(direction):
    _, _, robot = build()
    controller = fetch_whole_body(robot)
    reach, shoulder = stationary_reach(controller, np.random.default_rng(0))
    heading = np.array([np.cos(direction), np.sin(direction)])
    target = np.array([*(shoulder[:2] + (reach + 1.5) * heading), TABLE_HEIGHT])
    controller.write_goal(GoalSet(ee_position=target))
    error, steps = np.inf, 0
    while error >= 0.02 and steps < 600:
        tick(robot, controller)
        steps += 1
        error = float(np.linalg.norm(robot.observe()["ee_pos"] - target))
    assert error < 0.02
    held = []
    for _ in range(30):                                  # and it stays there (no oscillation through the target)
        tick(robot, controller)
        held.append(float(np.linalg.norm(robot.observe()["ee_pos"] - target)))
    assert max(held) < 0.02
    x, y, yaw = robot.observe()["base_pose"]
    assert np.hypot(x, y) > 1.0                          # the base drove
    if direction != 0.0:
        assert abs(yaw) > 0.5                            # and turned towards the side target


def test_move_goal_follows_waypoints_with_the_arm_held():
    _, _, robot = build()
    controller = fetch_whole_body(robot)
    travel = robot.observe()["joint"].copy()
    waypoints = np.array([[1.5, 0.0], [1.5, 1.5], [0.5, 2.0]])
    passed, worst_arm, active = [], 0.0, 0
    for _ in range(600):
        obs = robot.observe()
        if active < len(waypoints) - 1 and np.linalg.norm(obs["base_pose"][:2] - waypoints[active]) < 0.3:
            active += 1
        controller.write_goal(GoalSet(base_position=waypoints[active], face_goal=True, joints=travel))
        robot.step(controller.step(obs))
        obs = robot.observe()
        worst_arm = max(worst_arm, float(np.max(np.abs(obs["joint"] - travel))))
        near = np.linalg.norm(waypoints - obs["base_pose"][:2], axis=1) < 0.3
        passed += [i for i in np.flatnonzero(near) if i not in passed]
        if passed and passed[-1] == len(waypoints) - 1 and near[-1]:
            break
    assert passed == [0, 1, 2]                           # every waypoint, in order
    assert worst_arm < 0.1                               # the arm held its travel configuration (rad)


def test_a_heading_goal_turns_the_base_on_the_spot_and_reports_it():
    """Base heading alone (position and arm free): MuJoCo's base yaw ends within 0.1 rad of the
    goal, the base stays within 0.1 m of where it stood, and the level reports goal reached."""
    _, _, robot = build()
    controller = fetch_whole_body(robot)
    start = robot.observe()["base_pose"].copy()
    controller.write_goal(GoalSet(base_heading=1.2, joints=robot.observe()["joint"]))
    reached = None
    for step in range(300):
        tick(robot, controller)
        if reached is None and any(e.modality == "wb.goal_reached" for e in controller.events):
            reached = step
            break
    x, y, yaw = robot.observe()["base_pose"]
    assert reached is not None
    assert abs(np.angle(np.exp(1j * (yaw - 1.2)))) < 0.1
    assert np.hypot(x - start[0], y - start[1]) < 0.1
