"""Stand feasibility: box distances against the closest-point construction, the folded arm's points
against the forward kinematics, and the approach search on a scene with a tall box beside a target."""
import numpy as np
from hypothesis import given, settings, strategies as st

from models import quaternion as quat
from models.kinematics import forward_kinematics
from models.navigation import FreeSpace
from models.occupancy import OccupancyGrid
from models.pick_place import default_approaches
from models.skills.posture import ARM_REST
from models.skills.stands import StandCheck, arm_points, box_distances, feasible_approach
from robots.haif import fetch_chain, fetch_geometry


def _closest_point_distance(point, centre, half, rotation):
    local = rotation.T @ (point - centre)
    clamped = np.clip(local, -half, half)
    if np.any(clamped != local):
        return float(np.linalg.norm(local - clamped))
    return -float(np.min(half - np.abs(local)))


@settings(deadline=None, max_examples=30)
@given(st.integers(0, 10_000))
def test_box_distances_match_the_closest_point_construction(seed):
    rng = np.random.default_rng(seed)
    centres, halves = rng.normal(size=(4, 3)), rng.uniform(0.05, 0.6, size=(4, 3))
    rotations = np.array([quat.to_matrix(quat.normalize(rng.normal(size=4))) for _ in range(4)])
    points = rng.normal(scale=1.2, size=(9, 3))
    expected = [[_closest_point_distance(p, c, h, r) for c, h, r in zip(centres, halves, rotations)] for p in points]
    np.testing.assert_allclose(box_distances(points, centres, halves, rotations), expected, atol=1e-12)


def test_arm_points_lie_on_the_links_up_to_the_wrist():
    chain, geometry = fetch_chain(), fetch_geometry()
    points = arm_points(chain, ARM_REST, np.asarray(geometry.root_offset_pos), np.asarray(geometry.root_offset_quat))
    frames, _ = forward_kinematics(chain, ARM_REST, np.asarray(geometry.root_offset_pos),
                                   np.asarray(geometry.root_offset_quat))
    links = frames[:-1]
    np.testing.assert_allclose(points[0], links[0])
    np.testing.assert_allclose(points[-1], links[-1])              # the last joint frame; the hand is left out
    for p in points:                                               # every point on some link segment
        gaps = []
        for a, b in zip(links[:-1], links[1:]):
            s = np.clip((p - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
            gaps.append(np.linalg.norm(a + s * (b - a) - p))
        assert min(gaps) < 1e-12
    assert np.max(points[:, 0]) > 0.55 and np.min(points[:, 1]) < -0.2   # forward and to the right


def test_a_stand_whose_folded_arm_meets_a_tall_box_is_moved_round_the_target():
    grid = OccupancyGrid((0.0, 0.0), 0.05, np.zeros((80, 80), bool))      # 4 m x 4 m of free floor
    chain, geometry = fetch_chain(), fetch_geometry()
    arm = arm_points(chain, ARM_REST, np.asarray(geometry.root_offset_pos), np.asarray(geometry.root_offset_quat))
    target, front = np.array([2.0, 2.0, 0.9]), np.pi                       # the robot works from -x
    approach = default_approaches()[0]
    stand = approach.stand(target, front)
    # a fridge-like box just right of the line from the stand to the target (the arm's side)
    tall = (np.array([[2.0, 1.65, 1.0]]), np.array([[0.3, 0.12, 1.0]]), np.eye(3)[None])
    check = StandCheck(FreeSpace(grid), *tall, arm)
    assert not check.clear(stand) and check.arm_margin(stand) < 0.0
    moved = feasible_approach(check, approach, target, front)
    assert moved != approach and check.clear(moved.stand(target, front))
    np.testing.assert_allclose(np.linalg.norm(moved.stand(target, front)[:2] - target[:2]), moved.stand_distance)
    nothing = StandCheck(FreeSpace(grid), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3, 3)), arm)
    assert feasible_approach(nothing, approach, target, front) == approach
