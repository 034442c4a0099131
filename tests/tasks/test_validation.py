"""Episode validation: a fixed sample of generated episodes passes every check, each check catches
a deliberately broken episode, and the grid search and clearance it relies on match independent
oracles (networkx shortest paths, brute-force distances, MuJoCo's kinematics)."""
from __future__ import annotations

import dataclasses

import mujoco
import networkx as nx
import numpy as np
import pytest
from conftest import TASK_NAMES

from models.occupancy import OccupancyGrid
from robots.fetch import ARM_JOINTS, ARM_REST, fetch_spec
from tasks.context import layout_context
from tasks.episode_generation import make_episode, robot_start
from tasks.reachability import Reachability, bfs, path_to
from tasks.start_pose import rest_discs
from tasks.validation import check_episode, goal_problems, path_problems, settle, sweep_contacts

VALID_SAMPLE = [(task, split, index) for task in TASK_NAMES for split, index in (("train", 13), ("val", 2), ("test", 30))]


@pytest.mark.parametrize("task, split, index", VALID_SAMPLE)
def test_sampled_episodes_are_valid(task, split, index):
    for seed in (0, 1):
        result = check_episode(make_episode(task, split, index), seed)
        assert result.valid, result.problems
        assert result.max_displacement <= 0.01 and result.max_penetration <= 0.005 and result.path_cells > 0


def _table_centre(episode) -> np.ndarray:
    context = layout_context(episode.macro, episode.micro, episode.articulation)
    return context.surfaces["table_0"].centre


def test_settling_catches_floating_and_sunken_objects():
    episode = make_episode("TidyHouse", "train", 3)
    pose = robot_start(episode, 0)
    for dz, problem in ((0.05, "moved"), (-0.02, "moved")):
        objects = list(episode.objects)
        first = objects[0]
        objects[0] = dataclasses.replace(first, pos=(first.pos[0], first.pos[1], first.pos[2] + dz))
        moved, _, problems = settle(dataclasses.replace(episode, objects=tuple(objects)), pose)
        assert moved > 0.01 and any(problem in p and first.name in p for p in problems)
    table = _table_centre(episode)
    _, _, problems = settle(episode, (float(table[0]), float(table[1]), 0.0))
    assert any("robot start touches" in p for p in problems)


def test_goal_check_catches_goals_off_their_surface():
    episode = make_episode("SetTable", "val", 7)
    assert goal_problems(episode) == []
    bowl, apple = episode.targets
    lifted = dataclasses.replace(bowl, goal=(bowl.goal[0], bowl.goal[1], bowl.goal[2] + 0.1))
    floor = dataclasses.replace(apple, goal=(apple.goal[0] + 3.0, apple.goal[1], 0.04))
    problems = goal_problems(dataclasses.replace(episode, targets=(lifted, floor)))
    assert len(problems) == 2 and "target 1 goal" in problems[0] and "target 2 goal" in problems[1]
    distractor = next(spec for spec in episode.objects if spec.name not in (bowl.object, apple.object))
    covering = dataclasses.replace(distractor, pos=(bowl.goal[0] + 0.05, bowl.goal[1], bowl.goal[2]))
    objects = tuple(covering if spec is distractor else spec for spec in episode.objects)
    assert goal_problems(dataclasses.replace(episode, objects=objects)) == \
        [f"target 1 goal is covered by {distractor.name}"]


def test_path_check_catches_blocked_starts_and_unreachable_regions():
    episode = make_episode("PrepareGroceries", "test", 6)
    pose = robot_start(episode, 0)
    cells, problems = path_problems(episode, pose)
    assert cells > 0 and problems == []
    table = _table_centre(episode)
    _, problems = path_problems(episode, (float(table[0]), float(table[1]), 0.0))
    assert problems and "not on traversable floor" in problems[0]
    far = dataclasses.replace(episode.targets[0], goal=(-6.0, -6.0, 0.9))
    _, problems = path_problems(dataclasses.replace(episode, targets=(far,) + episode.targets[1:]), pose)
    assert problems == ["target 1: no path to its place region (floor within 0.8 m)"]


def test_footprint_sweep_touches_furniture_only_where_it_stands():
    episode = make_episode("TidyHouse", "val", 0)
    context = layout_context(episode.macro, episode.micro, episode.articulation)
    table = context.surfaces["table_0"].centre[:2]
    assert any(name.startswith("geom") and "'table_0'" in name
               for name in sweep_contacts(episode, np.array([table])))
    assert sweep_contacts(episode, np.array([robot_start(episode, 0)[:2]])) == []
    surface = context.surfaces["table_0"]          # the table top reaches 0.04 m past its receptacle
    beside = table + surface.rotation[:2, 0] * (surface.half[0] + 0.04 + 0.27)
    assert any("'table_0'" in name for name in sweep_contacts(episode, np.array([beside])))


def _random_grid(rng: np.random.Generator, shape=(30, 40), density=0.25) -> np.ndarray:
    return rng.random(shape) < density


def test_bfs_paths_match_networkx_shortest_paths():
    rng = np.random.default_rng(11)
    free = ~_random_grid(rng)
    graph = nx.Graph()
    for iy, ix in np.argwhere(free):
        for dy, dx in ((0, 1), (1, -1), (1, 0), (1, 1)):
            y, x = iy + dy, ix + dx
            if 0 <= y < free.shape[0] and 0 <= x < free.shape[1] and free[y, x]:
                graph.add_edge((int(iy), int(ix)), (int(y), int(x)))
    start = tuple(int(c) for c in np.argwhere(free)[0])
    graph.add_node(start)
    lengths = nx.single_source_shortest_path_length(graph, start)
    parent = bfs(free, start)
    assert {tuple(map(int, c)) for c in np.argwhere(parent >= 0)} == set(lengths)
    for goal, length in lengths.items():
        path = path_to(parent, goal)
        assert len(path) == length + 1 and path[0] == start and path[-1] == goal
        assert all(max(abs(a - c), abs(b - d)) == 1 for (a, b), (c, d) in zip(path, path[1:]))
        assert all(free[c] for c in path)
    blocked = tuple(int(c) for c in np.argwhere(~free)[0])
    assert path_to(parent, blocked) == [] and not (bfs(free, blocked) >= 0).any()


def test_clearance_matches_brute_force_distances():
    rng = np.random.default_rng(5)
    occupied = _random_grid(rng, (25, 35), 0.08)
    grid = OccupancyGrid(origin=(-1.0, 2.0), resolution=0.05, occupied=occupied)
    reach = Reachability(grid, footprint=0.1)
    ny, nx_ = occupied.shape
    ring = [(y, x) for y in range(-1, ny + 1) for x in range(-1, nx_ + 1) if y in (-1, ny) or x in (-1, nx_)]
    walls = np.array([tuple(c) for c in np.argwhere(occupied)] + ring, float)
    for cell in np.argwhere(~occupied):
        expected = np.min(np.linalg.norm(walls - cell, axis=1)) * grid.resolution
        assert reach.clearance[tuple(cell)] == pytest.approx(expected)
        assert reach.traversable[tuple(cell)] == (expected > 0.1 + 0.05)
    xy = grid.to_world(np.array([[3, 4], [20, 30]]))
    np.testing.assert_allclose(reach.clearance_at(xy), reach.clearance[[3, 20], [4, 30]])


@pytest.mark.parametrize("yaw", [0.0, 1.1, -2.5])
def test_rest_arm_discs_follow_mujoco_kinematics(yaw):
    model = fetch_spec().compile()
    data = mujoco.MjData(model)
    x, y = 1.5, -0.7
    for joint, q in zip(("base_x_joint", "base_y_joint", "base_yaw_joint", *ARM_JOINTS), (x, y, yaw, *ARM_REST)):
        data.qpos[model.joint(joint).qposadr[0]] = q
    mujoco.mj_kinematics(model, data)
    centres, radii = rest_discs()
    c, s = np.cos(yaw), np.sin(yaw)
    world = np.array([x, y]) + centres @ np.array([[c, s], [-s, c]])
    geoms = [g for g in range(model.ngeom) if model.geom_contype[g] and model.geom(g).name != "base_link_collision"
             and model.geom_type[g] != mujoco.mjtGeom.mjGEOM_PLANE]
    np.testing.assert_allclose(world, data.geom_xpos[geoms, :2], atol=1e-9)
    assert np.all(radii > 0) and centres[:, 0].max() > 0.5        # the rest arm reaches ahead of the base
