"""Cameras: depth of a box at a known pose, back-projected, lands on its face."""
from __future__ import annotations

import robots  # noqa: F401  (GL backend before mujoco, for mujoco.Renderer here)
import mujoco
import numpy as np
import pytest

from robot_scenes import add_box, build
from robots.cameras import CameraError

FACE_X, FACE_Y, FACE_Z = 1.8, (0.05, 0.65), (0.0, 1.0)       # the box's front face (x = 1.8)
MARGIN = 0.02


@pytest.fixture(scope="module")
def scene():
    model, data, robot = build(lambda spec: add_box(spec, "box", (2.0, 0.35, 0.5), (0.2, 0.3, 0.5), rgba=(0.9, 0.1, 0.1, 1)))
    yield model, data, robot
    robot.close()


def analytic_face_depth(model, data, camera="head_camera", size=128):
    """Per pixel, the optical-axis depth of the ray's hit on the face plane, NaN where it misses
    (the face shrunk by MARGIN). Written from the pinhole model: f = (size / 2) / tan(fovy / 2)."""
    cam = model.camera(camera).id
    focal = 0.5 * size / np.tan(np.deg2rad(model.cam_fovy[cam]) / 2)
    rotation = data.cam_xmat[cam].reshape(3, 3)                # columns: camera x (right), y (up), z (back)
    origin = data.cam_xpos[cam]
    depth = np.full((size, size), np.nan)
    for row in range(size):
        for col in range(size):
            direction_cam = np.array([(col + 0.5 - size / 2) / focal, (size / 2 - row - 0.5) / focal, -1.0])
            direction = rotation @ direction_cam
            t = (FACE_X - origin[0]) / direction[0]
            hit = origin + t * direction
            if t > 0 and FACE_Y[0] + MARGIN < hit[1] < FACE_Y[1] - MARGIN and FACE_Z[0] + MARGIN < hit[2] < FACE_Z[1] - MARGIN:
                depth[row, col] = t                           # direction_cam has unit depth
    return depth


def test_depth_image_matches_the_pinhole_model_on_the_box_face(scene):
    model, data, robot = scene
    rgb, depth = robot.rgbd("head_camera")
    assert rgb.shape == (128, 128, 3) and rgb.dtype == np.uint8
    assert depth.shape == (128, 128) and depth.dtype == np.float32
    expected = analytic_face_depth(model, data)
    on_face = ~np.isnan(expected)
    assert on_face.sum() > 500
    np.testing.assert_allclose(depth[on_face], expected[on_face], atol=0.01)
    assert np.all(rgb[on_face][:, 0] > 2 * rgb[on_face][:, 1])   # the face is red
    assert depth.max() <= 10.0


def test_point_cloud_of_the_box_face_lies_on_the_face(scene):
    _, _, robot = scene
    cloud = robot.point_cloud("head_camera")
    assert cloud.shape[1] == 6 and cloud.shape[0] > 1000
    xyz, colour = cloud[:, :3], cloud[:, 3:]
    in_face_region = ((FACE_Y[0] + MARGIN < xyz[:, 1]) & (xyz[:, 1] < FACE_Y[1] - MARGIN)
                      & (FACE_Z[0] + MARGIN < xyz[:, 2]) & (xyz[:, 2] < FACE_Z[1] - MARGIN) & (xyz[:, 0] > 1.0))
    assert in_face_region.sum() > 500
    np.testing.assert_allclose(xyz[in_face_region, 0], FACE_X, atol=0.01)
    assert np.all(colour[in_face_region, 0] > 2 * colour[in_face_region, 1])
    assert np.all((0.0 <= colour) & (colour <= 1.0))
    floor = (xyz[:, 0] > 0.6) & (xyz[:, 2] < 0.3) & ~((xyz[:, 0] > 1.7) & (xyz[:, 1] > FACE_Y[0] - 0.05))
    assert floor.sum() > 500
    np.testing.assert_allclose(xyz[floor, 2], 0.0, atol=0.01)  # the floor is at z = 0


def test_arm_camera_renders_and_unknown_cameras_are_named_errors(scene):
    _, _, robot = scene
    rgb, depth = robot.rgbd("arm_camera")
    assert rgb.shape == (128, 128, 3) and np.all(depth > 0)
    with pytest.raises(CameraError, match="'no_such_camera'"):
        robot.rgbd("no_such_camera")


@pytest.mark.parametrize("camera", ["head_camera", "arm_camera"])
def test_frames_equal_mujocos_own_renderer(scene, camera):
    """Oracle: mujoco.Renderer (one RGB pass, one depth pass) with the same scene options."""
    model, data, robot = scene
    rgb, depth = robot.rgbd(camera)
    with mujoco.Renderer(model, 128, 128) as renderer:
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        option = mujoco.MjvOption()
        option.sitegroup[:] = 0
        renderer.update_scene(data, camera=camera, scene_option=option)
        expected_rgb = renderer.render().copy()
        renderer.enable_depth_rendering()
        renderer.update_scene(data, camera=camera, scene_option=option)
        expected_depth = np.minimum(renderer.render(), 10.0)
    np.testing.assert_array_equal(rgb, expected_rgb)
    np.testing.assert_allclose(depth, expected_depth, rtol=1e-5)


def test_the_end_effector_marker_is_not_in_the_images(scene):
    model, data, robot = scene
    site, cam = model.site("ee").id, model.camera("arm_camera").id
    assert model.site_rgba[site, 3] > 0                       # visible in a viewer
    # Project the ee point into the arm camera (pinhole, as analytic_face_depth) and read its pixel.
    local = data.cam_xmat[cam].reshape(3, 3).T @ (data.site_xpos[site] - data.cam_xpos[cam])
    focal = 64 / np.tan(np.deg2rad(model.cam_fovy[cam]) / 2)
    col, row = int(64 + focal * local[0] / -local[2]), int(64 - focal * local[1] / -local[2])
    _, depth = robot.rgbd("arm_camera")
    assert -local[2] < 0.1 and depth[row - 2:row + 3, col - 2:col + 3].min() > 0.3   # sees past it
