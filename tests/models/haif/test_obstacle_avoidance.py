"""A sphere on the end-effector's straight path: without obstacle repulsion the arm passes
through it; with it (the sphere fed to the controller's obstacle port by an obstacle source) no
arm segment enters the sphere and the target is still reached. The sphere sits at the midpoint of the straight line from the
start to the target. Segments: consecutive joint origins (MuJoCo's xanchor) and on to the
end-effector point; kinematic arm as in examples/reach.py."""
from __future__ import annotations

from types import SimpleNamespace

import robots  # noqa: F401  (chooses the GL backend before mujoco is imported)
import mujoco
import numpy as np
import pytest

from arms import compiled
from models.goals import GoalSet
from models.haif.arm import ArmParams
from models.haif.obstacle_queries import along_segments
from models.haif.standalone import standalone_arm
from models.obstacles import SphereObstacles, StaticObstacles
from robots.chain import extract_chain

RADIUS = 0.07


def segment_clearance(points, centre):
    """Smallest distance from `centre` to the polyline `points` (k, 3)."""
    a, b = points[:-1], points[1:]
    t = np.clip(np.einsum("ij,ij->i", centre - a, b - a) / np.einsum("ij,ij->i", b - a, b - a), 0, 1)
    return float(np.min(np.linalg.norm(a + t[:, None] * (b - a) - centre, axis=1)))


def run(obstacles, target_q, steps=300):
    model, data, ee, root = compiled("fetch")
    chain = extract_chain(model, ee, root=root, data=data)
    joints = [model.joint(n).id for n in chain.names]
    qpos = model.jnt_qposadr[joints]
    site = model.site(ee).id

    def place(q):
        data.qpos[qpos] = q
        mujoco.mj_forward(model, data)
        return data.site_xpos[site].copy()

    home = np.zeros(7)
    target = place(np.asarray(target_q, float))
    start = place(home)
    centre = 0.5 * (start + target)
    source = StaticObstacles(SphereObstacles(centre[None], np.array([RADIUS]))) if obstacles else None
    controller = standalone_arm(chain, arm=ArmParams(ee_max_speed=0.2, velocity_precision=1e-4), obstacles=source)
    controller.reset({"joint": home})
    controller.write_goal(GoalSet(ee_position=target))
    velocity, closest, violation = np.zeros(7), np.inf, 0.0
    for _ in range(steps):
        command = controller.step({"joint": data.qpos[qpos], "joint_vel": velocity})[2:9]
        ee_pos = place(data.qpos[qpos] + command / 30.0)
        velocity = command
        closest = min(closest, segment_clearance(np.vstack([data.xanchor[joints], ee_pos]), centre))
        q = data.qpos[qpos]
        violation = max(violation, float(np.max(np.maximum(np.maximum(chain.lower - q, q - chain.upper), 0))))
        if np.linalg.norm(ee_pos - target) < 0.01:
            break
    return closest, float(np.linalg.norm(ee_pos - target)), violation


@pytest.mark.parametrize("target_q", [[0.8, 0, 0, 0, 0, 0, 0], [0.6, 0.2, 0, -0.4, 0, 0.5, 0],
                                      [-0.7, 0.2, 0.3, -0.5, 0, 0.6, 0]], ids=["swing", "reach_down", "reach_left"])
def test_sphere_on_the_path_is_avoided_and_the_target_reached(target_q):
    free_clearance, free_error, _ = run(False, target_q)
    assert free_clearance < RADIUS and free_error < 0.01          # the sphere is in the way of the plain reach
    clearance, error, violation = run(True, target_q)
    assert clearance > RADIUS
    assert error < 0.01
    assert violation <= 1e-3


def test_along_segments_samples_each_segment_between_consecutive_pose_beliefs():
    beliefs = [SimpleNamespace(mean=np.array([[x, y, 0.0, 1, 0, 0, 0], [0] * 7])) for x, y in ((0, 0), (1, 0), (1, 2))]
    np.testing.assert_allclose(along_segments(beliefs, np.array([0.0, 0.5, 1.0])),
                               [[0, 0, 0], [0.5, 0, 0], [1, 0, 0], [1, 0, 0], [1, 1, 0], [1, 2, 0]])
