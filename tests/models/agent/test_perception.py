"""The map's answers in the agent, without a simulator: which components are the arm's obstacles
(an oracle filter written out here), when navigation takes a new floor grid and re-plans, the
camera entries as frames (stale images never fed), and the settings' validation."""
from __future__ import annotations

import numpy as np
import pytest

from fg_engine.exponential import GaussianMixtureMap, MixturePrior
from fg_engine.exponential.statistics import SufficientStatistics
from models.agent.map_navigation import MapRouting
from models.agent.perception import MapObstacles, MapSettings, PerceptionError, camera_frames, perception_for
from models.navigation import FreeSpace, GridPlanner
from models.navigation.route import Route
from models.obstacles import NO_OBSTACLES
from models.occupancy import OccupancyGrid
from models.vbgs import EllipsoidObstacles

NOWHERE = np.zeros((0, 3))                 # no arm points: nothing touched


class _Handles:
    def __init__(self, mixture):
        self.mixture = mixture


def _mixture(means, counts):
    """A map whose components sit at `means` (m, 3) with `counts` points each (statistics of
    tight blobs: every point at its component's mean)."""
    m = len(means)
    mixture = GaussianMixtureMap("map.mixture", level="map", components=m,
                                 prior=MixturePrior(covariance=np.eye(3) * 0.05 ** 2))
    points = np.hstack([means, np.full((m, 3), 0.5)])
    mixture.seed_components(np.arange(m), points)
    stats = SufficientStatistics.zeros(m)
    stats.counts[:] = counts
    stats.sum_x[:] = counts[:, None] * means
    stats.sum_xx[:] = counts[:, None, None] * np.einsum("ki,kj->kij", means, means)
    stats.sum_c[:] = counts[:, None] * 0.5
    stats.sum_cc[:] = counts * 0.75
    mixture.absorb(stats)
    return mixture


def test_arm_obstacles_are_the_map_components_near_the_base_off_the_floor_and_off_the_target():
    means = np.array([[0.5, 0.0, 0.8],      # kept
                      [0.6, 0.1, 0.01],     # floor: below the band
                      [3.0, 0.0, 0.8],      # beyond the arm's reach from the base
                      [1.0, 0.0, 0.75],     # within target_clearance of the target
                      [0.0, 1.0, 1.2],      # kept
                      [0.2, 0.2, 0.9]])     # too few points
    counts = np.array([50.0, 50.0, 50.0, 50.0, 50.0, 3.0])
    mixture = _mixture(means, counts)
    settings = MapSettings(min_count=20.0, arm_reach=1.6, target_clearance=0.15)
    source = MapObstacles(settings)
    source.update(_Handles(mixture), np.zeros(2))
    assert source.current() is NO_OBSTACLES                     # nothing before the targets are known
    source.exclude(np.array([[1.0, 0.0, 0.8], [9.0, 9.0, 9.0]]), NOWHERE)
    plug = mixture.plug_in()
    oracle = EllipsoidObstacles(plug.means[[0, 4]], plug.covariances[[0, 4]], settings.factor)
    probes = np.array([[0.5, 0.0, 1.2], [1.0, 0.0, 0.9], [0.6, 0.1, 0.2], [0.0, 0.5, 1.2]])
    for got, want in zip(source.current().nearest(probes), oracle.nearest(probes)):
        np.testing.assert_allclose(got, want)
    np.testing.assert_allclose(source.current().means, plug.means[[0, 4]])
    source.exclude(np.array([[0.0, 1.0, 1.25]]), NOWHERE)      # a new target (the hand's goal): 4 goes, 3 is back
    np.testing.assert_allclose(source.current().means, plug.means[[0, 3]])


def test_what_the_arm_touches_where_a_motion_starts_is_not_an_obstacle_for_that_motion():
    means = np.array([[0.5, 0.0, 0.8], [0.0, 1.0, 1.2], [-0.8, 0.0, 1.0]])
    mixture = _mixture(means, np.full(3, 50.0))
    settings = MapSettings(min_count=20.0, arm_reach=1.6, touch_clearance=0.3)
    source = MapObstacles(settings)
    source.update(_Handles(mixture), np.zeros(2))
    plug = mixture.plug_in()
    arm = np.array([[0.5, 0.0, 1.0], [0.0, 0.0, 1.0]])
    # the oracle: each ellipsoid's own surface distance to the arm's points (its nearest query)
    gap = [EllipsoidObstacles(plug.means[[k]], plug.covariances[[k]], settings.factor).nearest(arm)[0].min()
           for k in range(3)]
    keep = [k for k in range(3) if gap[k] > settings.touch_clearance]
    assert 0 < len(keep) < 3                                     # the case separates the components
    source.exclude(np.array([[9.0, 9.0, 9.0]]), arm)
    np.testing.assert_allclose(source.current().means, plug.means[keep])
    source.exclude(np.array([[9.0, 9.0, 9.0]]), NOWHERE)         # the next motion starts elsewhere
    np.testing.assert_allclose(source.current().means, plug.means)


def _corridor(blocked: bool) -> OccupancyGrid:
    occupied = np.zeros((80, 80), bool)
    if blocked:
        occupied[0:40, 40:42] = True                 # a wall across the straight line, open above y = 2 m
    return OccupancyGrid((0.0, 0.0), 0.05, occupied)


def test_a_grid_that_blocks_the_route_replans_it_and_a_small_change_is_ignored():
    route = Route(GridPlanner(FreeSpace(_corridor(False))))
    routing = MapRouting(route, _corridor(False), margin_cells=1.0, min_changed=20)
    pose = np.array([0.5, 0.5, 0.0])
    route.set_goal(np.array([3.5, 0.5, np.nan]))
    route.observe(pose)
    assert len(route.waypoints) == 1                          # open floor: straight to the goal
    nudged = _corridor(False).occupied.copy()
    nudged[75, 5:15] = True                                   # 10 cells: below min_changed
    assert not routing.update(OccupancyGrid((0.0, 0.0), 0.05, nudged), pose)
    assert routing.updates == 0
    assert routing.update(_corridor(True), pose)             # the wall cuts the route: re-planned at once
    assert routing.replans == 1 and routing.planner.space.grid is routing.grid
    space = FreeSpace(_corridor(True))
    assert len(route.waypoints) > 1 and space.is_traversable(route.waypoints).all()
    assert all(space.line_of_sight(a, b) for a, b in zip(route.waypoints[:-1], route.waypoints[1:]))
    assert route.waypoints[:, 1].max() > 40 * 0.05            # round the wall's open end
    assert not routing.update(_corridor(False), pose)        # the wall gone: new grid, route still clear
    assert routing.updates == 2 and routing.replans == 1
    assert next(iter(route._planners())) is routing.planner and list(route._planners())[1] is routing.fallback


def _camera_obs(fresh: float) -> dict:
    obs = {"camera_fresh": np.array([fresh])}
    for camera in ("head", "arm"):
        pose = np.eye(4)
        pose[:3, 3] = [0.0, 0.0, 1.0]
        mask = np.zeros((4, 4), np.uint8)
        mask[0, :] = 1
        obs.update({f"{camera}_rgb": np.full((4, 4, 3), 128, np.uint8), f"{camera}_depth": np.full((4, 4), 2.0, np.float32),
                    f"{camera}_intrinsics": np.array([2.0, 2.0, 2.0, 2.0]), f"{camera}_pose": pose,
                    f"{camera}_self": mask})
    return obs


def test_fresh_images_become_frames_without_their_self_pixels_and_stale_ones_none():
    frames = camera_frames(_camera_obs(1.0), max_range=8.0)
    assert set(frames) == {"head_camera", "arm_camera"}
    points = frames["head_camera"].points()
    assert points.shape == (12, 6)                            # 16 pixels, the self-masked row of 4 left out
    np.testing.assert_allclose(points[:, 2], -1.0)            # 2 m along the optical axis (-z) from z = 1
    assert camera_frames(_camera_obs(0.0), max_range=8.0) == {}
    assert camera_frames(_camera_obs(1.0), max_range=1.5)["arm_camera"].points().shape == (0, 6)
    with pytest.raises(PerceptionError, match="camera observations"):
        camera_frames({"base_pose": np.zeros(3)}, max_range=8.0)


@pytest.mark.parametrize("change, words", [({"every": 0}, "every"), ({"sigma": 0.0}, "sigma"),
                                           ({"band": (1.0, 0.5)}, "band"), ({"max_range": -1.0}, "max_range")])
def test_bad_settings_are_refused(change, words):
    with pytest.raises(PerceptionError, match=words):
        MapSettings(**change)


def test_map_choices():
    assert perception_for("privileged") is None
    assert perception_for("vbgs").env_options() == {"cameras": True, "camera_every": 15}
    assert perception_for("vbgs").controller_params()["flow"].obstacle_range == 0.3
    assert perception_for("vbgs-nav").controller_params() == {}
    assert perception_for("vbgs-nav").settings.as_dict()["map"] == "vbgs-nav"
    with pytest.raises(PerceptionError, match="unknown map 'lidar'"):
        perception_for("lidar")


def test_the_tree_search_finds_the_exact_nearest_means_also_far_outside_them():
    from models.vbgs import TreeNearestComponents

    rng = np.random.default_rng(3)
    means = rng.uniform([0, 0, 0], [3, 3, 2], (300, 3))
    ids = np.arange(1000, 1300)
    points = np.vstack([rng.uniform([0, 0, 0], [3, 3, 2], (200, 3)), rng.uniform([8, 0, 0], [12, 3, 2], (200, 3))])
    got = TreeNearestComponents(16).candidates(means, ids, points)
    brute = ids[np.argsort(np.linalg.norm(points[:, None] - means[None], axis=2), axis=1)[:, :16]]
    np.testing.assert_array_equal(np.sort(got, axis=1), np.sort(brute, axis=1))
    assert TreeNearestComponents(16).candidates(means[:5], ids[:5], points).shape == (1, 5)    # few: all of them
