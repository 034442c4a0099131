"""Whole-body reaching past an obstacle on the simulated Fetch (the base drives under its own
servos): the ee target at table height lies 1.5 m beyond the arm's stationary reach (1.17 m from
the shoulder), and a sphere (fed to the controller's obstacle port by an obstacle source, not in
the MuJoCo scene) sits on the path the end-effector takes without it. With the obstacle's
repulsors no arm segment (consecutive joint origins, MuJoCo's xanchor, and on to the ee site)
comes within the sphere's radius, the target is reached within 0.02 m in at most 600 steps and
held, and no joint leaves its limits by more than 1e-3 rad."""
from __future__ import annotations

import numpy as np
import pytest

from models.goals import GoalSet
from models.haif.arm import ArmParams
from models.haif.schedule import FlowParams
from models.obstacles import SphereObstacles, StaticObstacles
from robot_scenes import build
from robots.haif import fetch_whole_body

RADIUS = 0.07
BEYOND_REACH = 1.17 + 1.5                  # m ahead of the start ee point (see test_whole_body.py)
TABLE_HEIGHT = 0.75
# Near the sphere the level runs on the general rules; their implicit step (FlowParams.obstacle_step)
# is 8 here: the default 1 suits the fixed-base arm but leaves the whole body short of the target
# after 600 steps, and 20 thrashed.
FLOW = FlowParams(obstacle_step=8.0)


def segment_clearance(points: np.ndarray, centre: np.ndarray) -> float:
    """Smallest distance from `centre` (3,) to the polyline `points` (k, 3)."""
    a, b = points[:-1], points[1:]
    t = np.clip(np.einsum("ij,ij->i", centre - a, b - a) / np.einsum("ij,ij->i", b - a, b - a), 0.0, 1.0)
    return float(np.min(np.linalg.norm(a + t[:, None] * (b - a) - centre, axis=1)))


def run(centre: np.ndarray | None, steps: int = 600, hold: int = 30):
    """Drive to the target; returns (ee path (n, 3), closest segment distance to `centre`,
    error when the loop ended, largest error over `hold` more ticks, worst limit violation)."""
    model, data, robot = build()
    chain = robot.arm_chain()
    joints = [model.joint(name).id for name in chain.names]
    site = model.site("ee").id
    obs = robot.observe()
    target = np.array([obs["ee_pos"][0] + BEYOND_REACH, obs["ee_pos"][1], TABLE_HEIGHT])
    source = None if centre is None else StaticObstacles(SphereObstacles(centre[None], np.array([RADIUS])))
    controller = fetch_whole_body(robot, obstacles=source, arm=ArmParams(ee_max_speed=0.3), flow=FLOW)
    controller.write_goal(GoalSet(ee_position=target))
    path, closest, violation, error, held = [], np.inf, 0.0, np.inf, []

    def tick():
        nonlocal closest, violation
        robot.step(controller.step(robot.observe()))
        path.append(data.site_xpos[site].copy())
        if centre is not None:
            closest = min(closest, segment_clearance(np.vstack([data.xanchor[joints], path[-1]]), centre))
        q = robot.observe()["joint"]
        violation = max(violation, float(np.max(np.maximum(np.maximum(chain.lower - q, q - chain.upper), 0.0))))
        return float(np.linalg.norm(path[-1] - target))

    while error >= 0.02 and len(path) < steps:
        error = tick()
    if error < 0.02:
        held = [tick() for _ in range(hold)]
    return np.array(path), closest, error, max(held, default=np.inf), violation


@pytest.mark.parametrize("fraction", [0.3, 0.5], ids=["near_the_robot", "halfway"])
def test_sphere_on_the_ee_path_is_avoided_while_the_base_drives_to_the_target(fraction):
    free_path, _, free_error, _, _ = run(None)
    assert free_error < 0.02
    centre = free_path[int(fraction * len(free_path))]          # on the path the ee takes without the sphere
    path, clearance, error, held, violation = run(centre)
    assert clearance > RADIUS
    assert error < 0.02 and held < 0.02
    assert violation <= 1e-3



def _drive(centre: np.ndarray | None, flow: FlowParams, steps: int = 600):
    """(largest distance of the ee belief from MuJoCo's ee site, ticks with an arm segment within
    the repulsors' range of the sphere, smallest segment clearance, final ee error)."""
    model, data, robot = build()
    site, chain = model.site("ee").id, robot.arm_chain()
    joints = [model.joint(name).id for name in chain.names]
    obs = robot.observe()
    target = np.array([obs["ee_pos"][0] + BEYOND_REACH, obs["ee_pos"][1], TABLE_HEIGHT])
    source = None if centre is None else StaticObstacles(SphereObstacles(centre[None], np.array([RADIUS])))
    controller = fetch_whole_body(robot, obstacles=source, arm=ArmParams(ee_max_speed=0.3), flow=flow)
    controller.write_goal(GoalSet(ee_position=target))
    drift, in_range, clearance = 0.0, 0, np.inf
    for _ in range(steps):
        robot.step(controller.step(robot.observe()))
        drift = max(drift, float(np.linalg.norm(controller.handles.arm.ee.mean[0, :3] - data.site_xpos[site])))
        if centre is not None:
            gap = segment_clearance(np.vstack([data.xanchor[joints], data.site_xpos[site]]), centre) - RADIUS
            in_range += gap < ArmParams().obstacle_gamma
            clearance = min(clearance, gap)
    return drift, in_range, clearance, float(np.linalg.norm(data.site_xpos[site] - target))


def test_a_long_implicit_step_near_the_sphere_keeps_the_beliefs_on_the_arm():
    """The repulsor's tangent-plane Jacobian keeps (I - h J) well posed: with the fused plan's own
    long step (h = 100) also near the sphere, the ee belief leads MuJoCo's ee site by no more than
    it does without the sphere (0.2 m, on the first tick towards the far target), plus 0.02 m.
    The point repulsor's sideways stiffness made the beliefs jump by hundreds of metres here, once
    h k (1/d - 1/gamma) / d^3 reached 1. The sphere is still avoided and the target reached."""
    long_step = FlowParams(obstacle_step=100.0)
    free_path, _, _, _, _ = run(None)
    free_drift, _, _, _ = _drive(None, long_step)
    drift, in_range, clearance, error = _drive(free_path[int(0.3 * len(free_path))], long_step)
    assert in_range > 20                                     # the repulsors acted
    assert drift < free_drift + 0.02 and clearance > 0.0
    assert error < 0.02
