"""From a cell path to the waypoints the base drives through.

`thin_by_line_of_sight` keeps a waypoint only where the straight segment from the last kept one
would leave traversable floor; `plan_waypoints` runs A*
between the nearest free cells of start and goal and returns the thinned world points.
"""
from __future__ import annotations

import numpy as np

from models.navigation.astar import GridPlanner
from models.navigation.free_space import FreeSpace


def thin_by_line_of_sight(space: FreeSpace, points: np.ndarray, slack: float | None = None) -> np.ndarray:
    """points (n, 2) along a traversable path -> the subsequence (m, 2) with the first and last
    point, each kept point a far later point in line of sight of the previous one (the end itself
    when visible, else found by bisection between the next point and the end). A shortcut must also keep the
    clearance of the stretch it replaces, less `slack` m (default one cell): a path planned
    through the middle of a room does not become one that grazes its corners."""
    points = np.asarray(points, float)
    if len(points) <= 2:
        return points.copy()
    slack = space.grid.resolution if slack is None else float(slack)
    clearance = space.clearance_at(points)

    def visible(i: int, j: int) -> bool:
        return space.line_of_sight(points[i], points[j], clearance[i:j + 1].min() - slack)

    kept, i = [0], 0
    while i < len(points) - 1:
        # the furthest visible point by bisection (log n sight checks; sight along a path is nearly
        # monotone, and every kept segment is checked, so a miss only keeps one more waypoint)
        lo, hi = i + 1, len(points) - 1
        if visible(i, hi):
            lo = hi
        while hi - lo > 1:
            mid = (lo + hi) // 2
            lo, hi = (mid, hi) if visible(i, mid) else (lo, mid)
        j = lo
        kept.append(j)
        i = j
    return points[kept]


def plan_waypoints(planner: GridPlanner, start: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """World waypoints (m, 2) from start (2,) to goal (2,): A* between their nearest free cells,
    thinned by line of sight; the first row is the start's free cell centre, the last the goal's.
    Raises NoPathError when they lie in different components."""
    space = planner.space
    cells = planner.cells(space.nearest_free_cell(start), space.nearest_free_cell(goal))
    return thin_by_line_of_sight(space, space.grid.to_world(cells))
