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
