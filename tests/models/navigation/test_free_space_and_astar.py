"""Footprint inflation, free-space queries and A* against brute-force oracles."""
import math

import numpy as np
import pytest
from scipy.sparse import lil_matrix
from scipy.sparse.csgraph import dijkstra

from models.navigation import (FreeSpace, GridPlanner, NoPathError, clearance_cost, plan_waypoints,
                               thin_by_line_of_sight)
from models.occupancy import OccupancyGrid


def _grid(seed=3, shape=(30, 40), density=0.06, res=0.05) -> OccupancyGrid:
    rng = np.random.default_rng(seed)
    return OccupancyGrid(origin=(-1.0, 0.5), resolution=res, occupied=rng.random(shape) < density)


def _brute_clearance(grid: OccupancyGrid) -> np.ndarray:
    ny, nx = grid.shape
    ring = [(y, x) for y in range(-1, ny + 1) for x in range(-1, nx + 1) if y in (-1, ny) or x in (-1, nx)]
    walls = np.array([tuple(c) for c in np.argwhere(grid.occupied)] + ring, float)
    out = np.zeros(grid.shape)
    for cell in np.argwhere(~grid.occupied):
        out[tuple(cell)] = np.min(np.linalg.norm(walls - cell, axis=1)) * grid.resolution
    return out


def test_inflation_matches_brute_force_clearance():
    grid = _grid()
    space = FreeSpace(grid, footprint=0.1)
    expected = _brute_clearance(grid)
    np.testing.assert_allclose(space.clearance, expected)
    np.testing.assert_array_equal(space.traversable, expected > 0.1 + 0.05)


def test_lookups_nearest_free_and_line_of_sight():
    grid = _grid()
    space = FreeSpace(grid, footprint=0.1)
    xy = grid.to_world(np.array([[3, 4], [20, 30]]))
    np.testing.assert_allclose(space.clearance_at(xy), space.clearance[[3, 20], [4, 30]])
    assert space.clearance_at(np.array([-50.0, 0.0])) == 0.0 and not space.is_traversable(np.array([-50.0, 0.0]))
    free = np.argwhere(space.traversable)
    for cell in np.argwhere(~space.traversable)[:40]:
        got = space.nearest_free_cell(grid.to_world(cell))
        best = np.min(np.linalg.norm(free - cell, axis=1))
        assert space.traversable[got] and np.linalg.norm(np.array(got) - cell) == pytest.approx(best)
    wall = np.zeros((20, 20), bool)
    wall[:, 10] = True
    space = FreeSpace(OccupancyGrid((0.0, 0.0), 0.1, wall), footprint=0.0, margin_cells=0.0)
    assert space.line_of_sight(np.array([0.25, 0.25]), np.array([0.85, 1.75]))
    assert not space.line_of_sight(np.array([0.25, 0.25]), np.array([1.55, 0.25]))


def _sampled_line_of_sight(space: FreeSpace, a, b, clearance: float) -> bool:
    """The numpy definition: quarter-cell samples (linspace, both ends), one clearance lookup."""
    samples = max(2, int(np.ceil(4 * np.linalg.norm(b - a) / space.grid.resolution)) + 1)
    found = space.clearance_at(a + np.linspace(0.0, 1.0, samples)[:, None] * (b - a))
    return bool(((found > space.limit) & (found >= clearance)).all())


def test_compiled_line_of_sight_equals_its_numpy_definition_on_random_segments():
    space = FreeSpace(_grid(seed=5, density=0.01), footprint=0.0, margin_cells=0.0)
    rng = np.random.default_rng(0)
    lo, hi = np.array([-1.2, 0.3]), np.array([1.2, 2.2])       # a little beyond the grid on every side
    outcomes = []
    for _ in range(2000):
        a, b = rng.uniform(lo, hi), rng.uniform(lo, hi)
        if rng.random() < 0.5:                                  # short segments too
            b = a + rng.normal(scale=0.1, size=2)
        least = float(rng.choice([0.0, 0.1, 0.2]))
        expected = _sampled_line_of_sight(space, a, b, least)
        assert space.line_of_sight(a, b, least) == expected, (a, b, least)
        outcomes.append(expected)
    assert 0.1 < np.mean(outcomes) < 0.9                        # both answers are exercised


def _dijkstra_lengths(free: np.ndarray, start: tuple[int, int], res: float, cost=None) -> np.ndarray:
    ny, nx = free.shape
    cost = np.ones(free.shape) if cost is None else cost
    adjacency = lil_matrix((ny * nx, ny * nx))
    for iy, ix in np.argwhere(free):
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                y, x = iy + dy, ix + dx
                if (dy or dx) and 0 <= y < ny and 0 <= x < nx and free[y, x]:
                    adjacency[iy * nx + ix, y * nx + x] = res * math.hypot(dy, dx) * 0.5 * (cost[iy, ix] + cost[y, x])
    return dijkstra(adjacency.tocsr(), indices=start[0] * nx + start[1]).reshape(ny, nx)


def test_astar_paths_are_shortest_8_connected_paths():
    grid = _grid(seed=7, density=0.2)
    space = FreeSpace(grid, footprint=0.0, margin_cells=0.0)
    planner = GridPlanner(space)
    start = tuple(int(c) for c in np.argwhere(space.main)[0])
    lengths = _dijkstra_lengths(space.traversable, start, grid.resolution)
    rng = np.random.default_rng(0)
    goals = np.argwhere(space.main)
    for goal in goals[rng.choice(len(goals), 25, replace=False)]:
        cells = planner.cells(start, tuple(goal))
        assert tuple(cells[0]) == start and tuple(cells[-1]) == tuple(goal)
        assert np.all(np.abs(np.diff(cells, axis=0)).max(axis=1) == 1)
        assert space.traversable[cells[:, 0], cells[:, 1]].all()
        assert planner.length(cells) == pytest.approx(lengths[tuple(goal)])
    other = np.argwhere(space.traversable & ~space.main)
    if len(other):
        with pytest.raises(NoPathError):
            planner.cells(start, tuple(other[0]))


def test_clearance_cost_paths_are_cheapest_and_keep_off_walls():
    grid = _grid(seed=7, density=0.05)
    space = FreeSpace(grid, footprint=0.05, margin_cells=0.0)
    cost = clearance_cost(space, comfort=0.3, penalty=4.0)
    np.testing.assert_allclose(cost, 1.0 + 4.0 * np.clip(0.3 - space.clearance, 0.0, None) / 0.3)
    planner, shortest = GridPlanner(space, cost), GridPlanner(space)
    start = tuple(int(c) for c in np.argwhere(space.main)[0])
    costs = _dijkstra_lengths(space.traversable, start, grid.resolution, cost)
    goals = np.argwhere(space.main)
    for goal in goals[np.random.default_rng(1).choice(len(goals), 15, replace=False)]:
        cells = planner.cells(start, tuple(goal))
        steps = np.hypot(*np.diff(cells, axis=0).T) * grid.resolution
        paid = float(np.sum(steps * 0.5 * (cost[cells[:-1, 0], cells[:-1, 1]] + cost[cells[1:, 0], cells[1:, 1]])))
        assert paid == pytest.approx(costs[tuple(goal)])
        assert planner.length(cells) >= planner.length(shortest.cells(start, tuple(goal))) - 1e-9
    with pytest.raises(ValueError, match="shape"):
        GridPlanner(space, np.ones((3, 3)))


def test_thinned_waypoints_keep_line_of_sight_and_ends():
    occupied = np.zeros((40, 60), bool)
    occupied[:28, 20] = True        # a wall with a gap at the top: the path must bend round it
    occupied[12:, 40] = True
    grid = OccupancyGrid((0.0, 0.0), 0.05, occupied)
    space = FreeSpace(grid, footprint=0.1)
    planner = GridPlanner(space)
    start, goal = np.array([0.4, 0.4]), np.array([2.6, 1.8])
    cells = planner.cells(space.nearest_free_cell(start), space.nearest_free_cell(goal))
    points = plan_waypoints(planner, start, goal)
    np.testing.assert_allclose(points[0], grid.to_world(cells[0]))
    np.testing.assert_allclose(points[-1], grid.to_world(cells[-1]))
    assert 3 <= len(points) < len(cells) / 5
    assert all(space.line_of_sight(a, b) for a, b in zip(points, points[1:]))
    straight = thin_by_line_of_sight(space, grid.to_world(np.array([[5, k] for k in range(3, 15)])))
    assert len(straight) == 2


def test_thinning_keeps_the_clearance_of_the_stretch_it_replaces():
    occupied = np.zeros((40, 60), bool)
    occupied[:20, 30] = True                    # a wall from below: its top corner at (1.5, 1.0)
    grid = OccupancyGrid((0.0, 0.0), 0.05, occupied)
    space = FreeSpace(grid, footprint=0.1, margin_cells=0.0)
    # a path that rounds the corner 0.5 m above it, then comes down on the far side
    path = np.array([[0.5, 1.2]] + [[x, 1.5] for x in np.arange(0.6, 2.45, 0.05)] + [[2.5, 1.2]])
    thinned = thin_by_line_of_sight(space, path)
    floor = space.clearance_at(path).min() - grid.resolution
    for a, b in zip(thinned, thinned[1:]):
        assert space.line_of_sight(a, b, floor)
    assert len(thinned) > 2                     # the straight cut grazes the corner: refused
    assert len(thin_by_line_of_sight(space, path, slack=1.0)) == 2
