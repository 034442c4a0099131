"""Navigation on the perception map's floor grid: the route's planner follows the map.

`MapPlanner` stands where the navigation level's route expects a `GridPlanner` (it answers `space`,
`cells` and `length` the same way) over a free space that the map replaces as it grows; the A*
graph is rebuilt only when a plan is asked for on a new space. `MapRouting.update(grid, pose)` takes
the map's latest floor grid: when it differs from the planned-on grid in at least `min_changed`
cells, the free space is replaced, and when the rest of the current route (from the base through
its active waypoint and the ones after it) is no longer traversable and in line of sight for the
footprint on the new grid, the route is re-planned from the base pose at once. Cells the map has not seen are free (an optimistic planner: a wall
enters the plan once the cameras have seen it).
"""
from __future__ import annotations

import numpy as np

from typing import Callable

from models.navigation import FreeSpace, GridPlanner
from models.navigation.route import Route
from models.occupancy import OccupancyGrid


class MapPlanner:
    """GridPlanner's interface over a replaceable FreeSpace; `search(space)` builds the planner
    (default GridPlanner, e.g. a lambda adding a cell cost)."""

    def __init__(self, space: FreeSpace, search: Callable[[FreeSpace], GridPlanner] = GridPlanner) -> None:
        self._space, self._astar, self._make = space, None, search

    @property
    def space(self) -> FreeSpace:
        return self._space

    @space.setter
    def space(self, space: FreeSpace) -> None:
        self._space, self._astar = space, None

    def _search(self) -> GridPlanner:
        if self._astar is None:
            self._astar = self._make(self._space)
        return self._astar

    def cells(self, start: tuple[int, int], goal: tuple[int, int]) -> np.ndarray:
        return self._search().cells(start, goal)

    def length(self, cells: np.ndarray) -> float:
        return self._search().length(cells)

    @property
    def expanded(self) -> int:
        return 0 if self._astar is None else self._astar.expanded


class MapRouting:
    """Keeps `route` planning on the map's floor grid. margin_cells: the planner's FreeSpace margin
    (the agent's planning clearance); min_changed: cells that must differ before the grid is
    replaced; search: MapPlanner's A* builder. The route's fallback planner (for a passage
    narrower than the margin) becomes a MapPlanner on the map's footprint-only free space, so that
    no route is ever planned on the privileged grid."""

    def __init__(self, route: Route, first: OccupancyGrid, margin_cells: float, min_changed: int = 20,
                 search: Callable[[FreeSpace], GridPlanner] = GridPlanner) -> None:
        self.route, self.margin_cells, self.min_changed = route, float(margin_cells), int(min_changed)
        self.grid = first
        self.planner = MapPlanner(FreeSpace(first, margin_cells=self.margin_cells), search)
        self.fallback = MapPlanner(FreeSpace(first), search)
        route.planner = self.planner
        # the route's fallback plans on the map's own footprint grid, never on the privileged one
        route.set_fallback(lambda: self.fallback)
        self.updates = 0                 # grids taken
        self.replans = 0                 # routes re-planned because the map blocked them

    def update(self, grid: OccupancyGrid, pose: np.ndarray) -> bool:
        """Take the map's floor grid (same frame as the first); returns whether the route was re-planned."""
        if int(np.count_nonzero(grid.occupied != self.grid.occupied)) < self.min_changed:
            return False
        self.grid = grid
        self.planner.space = FreeSpace(grid, margin_cells=self.margin_cells)
        self.fallback.space = FreeSpace(grid)
        self.updates += 1
        if self.route.goal is None or not self.route.has_plan or self._clear(np.asarray(pose, float)[:2]):
            return False
        self.route.plan(np.asarray(pose, float))
        self.replans += 1
        return True

    def _clear(self, xy: np.ndarray) -> bool:
        """Whether the route from the base (from its nearest free cell when it stands on an inflated
        one) through the active waypoint and the rest is traversable and in line of sight for the
        footprint (a route through a passage narrower than the margin stays clear)."""
        space = self.fallback.space
        start = xy if space.is_traversable(xy) else space.nearest_free(xy)
        rest = np.vstack([start[None], self.route.waypoints[self.route.active:]])
        return bool(space.is_traversable(rest).all()) and all(space.line_of_sight(a, b) for a, b in zip(rest[:-1], rest[1:]))
