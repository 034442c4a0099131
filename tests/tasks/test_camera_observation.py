"""The self filter's kernels against the plain numpy computation they replace: the same marked
points and pixels, bit for bit, on a small MuJoCo model (a robot of rotated boxes, capsules and a
sphere, and a held cup) at random poses."""
from __future__ import annotations

import mujoco
import numpy as np

from tasks.camera_observation import CameraObserver, SelfFilter

XML = """
<mujoco>
  <worldbody>
    <body name="base_link" pos="0 0 0.3">
      <freejoint/>
      <geom type="box" size="0.3 0.2 0.1"/>
      <geom type="capsule" size="0.05 0.2" pos="0.2 0 0.3" euler="30 40 10"/>
      <body name="arm" pos="0.3 0.1 0.5" euler="0 45 20">
        <joint type="hinge" axis="0 1 0"/>
        <geom type="box" size="0.2 0.04 0.03" pos="0.2 0 0"/>
        <geom type="sphere" size="0.06" pos="0.45 0 0"/>
      </body>
    </body>
    <body name="cup" pos="1 0 0.5">
      <freejoint/>
      <geom type="cylinder" size="0.04 0.06"/>
    </body>
  </worldbody>
</mujoco>
"""


def _reference_inside(model, data, geoms, points, margin):
    """Every point against every geom's grown box, in the geom's frame (no pre-filter)."""
    aabb = model.geom_aabb[geoms]
    rotations = data.geom_xmat[geoms].reshape(-1, 3, 3)
    centres = data.geom_xpos[geoms] + np.einsum("gij,gj->gi", rotations, aabb[:, :3])
    local = np.einsum("gji,gnj->gni", rotations, points[None] - centres[:, None])
    return (np.abs(local) <= aabb[:, None, 3:] + margin).all(axis=2).any(axis=0)


def _posed(seed):
    model = mujoco.MjModel.from_xml_string(XML)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(seed)
    data.qpos[:3] = rng.uniform(-0.5, 0.5, 3)
    quaternion = rng.normal(size=4)
    data.qpos[3:7] = quaternion / np.linalg.norm(quaternion)
    data.qpos[7] = rng.uniform(-1, 1)
    data.qpos[8:11] = data.qpos[:3] + rng.uniform(-0.3, 0.3, 3)
    mujoco.mj_forward(model, data)
    return model, data, rng


def test_inside_marks_the_same_points_as_the_box_by_box_test():
    for seed in range(5):
        model, data, rng = _posed(seed)
        self_filter = SelfFilter(model, data)
        cup = model.body("cup").id
        centre = data.xpos[model.body("base_link").id]
        points = np.vstack([centre + rng.normal(scale=0.4, size=(4000, 3)), rng.uniform(-3, 3, (1000, 3))])
        for held in (None, cup):
            got = self_filter.inside(points, held)
            expected = _reference_inside(model, data, self_filter.geoms(held), points, self_filter.margin)
            np.testing.assert_array_equal(got, expected)
            assert 200 < got.sum() < len(points)


def test_the_self_mask_marks_the_pixels_of_the_plain_projection():
    model, data, rng = _posed(7)
    size, max_depth = 32, 4.0
    observer = CameraObserver(None, model, data, every=1, size=size, max_depth=max_depth, held_body=lambda: None)
    intrinsics = np.array([30.0, 30.0, 16.0, 16.0])
    pose = np.eye(4)
    pose[:3, 3] = data.xpos[model.body("base_link").id] + [0.0, 0.0, 1.2]        # above the robot, looking down
    for _ in range(3):
        depth = rng.uniform(0.6, 1.6, (size, size)).astype(np.float32)
        depth[rng.uniform(size=(size, size)) < 0.2] = max_depth                   # empty pixels
        u = (np.arange(size) + 0.5 - intrinsics[2]) / intrinsics[0]
        v = -(np.arange(size) + 0.5 - intrinsics[3]) / intrinsics[1]
        rays = np.stack([*np.meshgrid(u, v), -np.ones((size, size))], axis=-1)
        valid = depth < max_depth
        points = pose[:3, 3] + (rays[valid] * depth[valid, None]) @ pose[:3, :3].T
        expected = np.zeros((size, size), dtype=np.uint8)
        expected[valid] = _reference_inside(model, data, observer.self_filter.geoms(None), points, 0.03)
        got = observer._self_mask(depth, intrinsics, pose)
        assert got.dtype == np.uint8 and got.shape == (size, size)
        np.testing.assert_array_equal(got, expected)
        assert 0 < got.sum() < valid.sum()
