"""The map level: camera frames to world points (checked by re-projection), exclusion of the
robot's own points, the level's clock, and its obstacle and floor answers on a seen box."""
from __future__ import annotations

import numpy as np
import pytest

from fg_engine.errors import ObservationError
from fg_engine.graph import Graph
from fg_engine.scheduler import Scheduler
from models.vbgs import CameraFrame, PinholeIntrinsics, declare_map


def _look_at(position, target):
    forward = np.asarray(target, float) - position
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    return np.stack([right, np.cross(right, forward), -forward], axis=1)


def _box_frame(position, box_lo=(1.0, -0.3, 0.0), box_hi=(1.6, 0.3, 0.8), size=64, fovy=60.0):
    """Ray-cast an axis-aligned box on a floor (z = 0) from `position`, looking at the box."""
    intrinsics = PinholeIntrinsics.from_fovy(size, size, fovy)
    position = np.asarray(position, float)
    rotation = _look_at(position, (np.array(box_lo) + box_hi) / 2)
    rays = intrinsics.rays().reshape(-1, 3) @ rotation.T                 # world direction at unit depth
    with np.errstate(divide="ignore", invalid="ignore"):
        floor = np.where(rays[:, 2] < 0, -position[2] / rays[:, 2], np.inf)
        t_lo, t_hi = (np.array(box_lo) - position) / rays, (np.array(box_hi) - position) / rays
        enter, leave = np.minimum(t_lo, t_hi).max(1), np.maximum(t_lo, t_hi).min(1)
    depth = np.where((enter > 0) & (enter < leave), np.minimum(enter, floor), floor).reshape(size, size)
    on_box = ((enter > 0) & (enter < leave) & (enter <= floor)).reshape(size, size)
    rgb = np.where(on_box[..., None], [200, 40, 40], [90, 90, 90]).astype(np.uint8)
    return CameraFrame(rgb, np.minimum(depth, 10.0), intrinsics, position, rotation, max_depth=10.0)


def test_frame_points_reproject_to_their_pixel_centres():
    frame = _box_frame([0.0, 0.0, 1.2])
    points = frame.points()
    local = (points[:, :3] - frame.position) @ frame.rotation                # camera frame
    depth = -local[:, 2]
    u = frame.intrinsics.fx * local[:, 0] / depth + frame.intrinsics.cx
    v = -frame.intrinsics.fy * local[:, 1] / depth + frame.intrinsics.cy
    valid = frame.depth < frame.max_depth
    rows, cols = np.nonzero(valid)
    np.testing.assert_allclose(u, cols + 0.5, atol=1e-9)
    np.testing.assert_allclose(v, rows + 0.5, atol=1e-9)
    np.testing.assert_allclose(depth, frame.depth[valid], rtol=1e-6)
    assert np.all(points[:, 3:] <= 1.0) and np.all(points[:, 3:] >= 0.0)


def test_excluded_pixels_and_points_never_reach_the_map():
    graph = Graph("agent")
    robot_zone = lambda points: points[:, 2] > 0.5                     # e.g. points on the robot's own links
    handles = declare_map(graph, every=1, cameras=("head_camera",), components=50, exclude=robot_zone)
    frame = _box_frame([0.0, 0.0, 1.2])
    mask = np.zeros(frame.depth.shape, dtype=bool)
    mask[:, :32] = True                                                  # e.g. the held object's pixels
    masked = CameraFrame(frame.rgb, frame.depth, frame.intrinsics, frame.position, frame.rotation,
                         frame.max_depth, exclude=mask)
    graph.observe("head_camera", masked)
    Scheduler(graph).run_level("map")
    kept = masked.points()
    kept = kept[kept[:, 2] <= 0.5]
    assert handles.mixture.stats.counts.sum() == pytest.approx(len(kept))
    assert len(kept) < 0.5 * frame.depth.size


def test_the_level_absorbs_frames_on_its_own_clock():
    graph = Graph("agent")
    handles = declare_map(graph, every=3, components=100)
    scheduler = Scheduler(graph)
    frames = [_box_frame([-0.5, 0.4 * np.sin(step), 1.2]) for step in range(7)]
    for step, frame in enumerate(frames):
        assert handles.due(step) == (step % 3 == 0)
        graph.observe("head_camera", frame)
        scheduler.step()
    assert handles.mixture.frames == 3                                   # steps 0, 3, 6 (head only)
    assert np.isfinite(graph.free_energy("map"))
    with pytest.raises(ObservationError, match="arm_camera"):
        graph.observe("arm_camera", np.zeros((3, 5)))


def test_a_seen_box_is_an_obstacle_and_occupies_its_floor_cells():
    graph = Graph("agent")
    handles = declare_map(graph, every=1, components=3000)
    scheduler = Scheduler(graph)
    for angle in np.linspace(-0.6, 0.6, 8):
        graph.observe("head_camera", _box_frame([1.3 - 1.5 * np.cos(angle), 1.5 * np.sin(angle), 1.2]))
        scheduler.step()
    assert handles.mixture.in_use.sum() < 3000                          # capacity to spare (a full map stretches)
    distance, _ = handles.obstacles().nearest(np.array([[1.3, 0.0, 1.6], [1.3, 0.0, 0.4], [-1.0, 2.0, 0.4]]))
    assert 0.5 < distance[0] < 0.85                                     # 0.8 m above the box top
    # the box centre is 0.3 m from its nearest face; the map holds the faces as ellipsoids of some
    # thickness, so the centre is nearer than that to an obstacle (or inside one)
    assert distance[1] < 0.3
    assert distance[2] > 1.0
    # a component with few points keeps the prior's thickness (sigma^2 >= nu0 0.05^2 / (nu0 + n)): a
    # floor patch of under ~15 points reaches 0.05 m at 2 sigma, so such patches are not counted here
    grid = handles.floor(origin=(-1.0, -1.5), shape=(60, 60), min_count=20)
    centres = grid.to_world(np.stack(np.indices(grid.shape), axis=-1))
    footprint = (np.abs(centres[..., 0] - 1.3) < 0.3) & (np.abs(centres[..., 1]) < 0.3)
    near = (np.abs(centres[..., 0] - 1.3) < 0.5) & (np.abs(centres[..., 1]) < 0.5)      # 2-sigma ellipsoids bulge out of the faces
    assert grid.occupied[footprint].mean() > 0.8
    assert grid.occupied[~near].sum() == 0                              # the bare floor stays free
