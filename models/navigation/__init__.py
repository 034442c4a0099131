"""Navigation: footprint-inflated free space, cheapest-path waypoints and the `navigation` level.

free_space.FreeSpace (inflation and every free-space query), astar.GridPlanner (scipy's Dijkstra on
the 8-connected grid graph), waypoints (line-of-sight thinning), progress (the waypoint tracker with
Move-done and stall tests) and level.declare_navigation (the level in the agent's graph).
"""
from models.navigation.astar import GridPlanner, NoPathError, clearance_cost, grid_graph
from models.navigation.free_space import FOOTPRINT, FreeSpace
from models.navigation.waypoints import plan_waypoints, thin_by_line_of_sight

__all__ = ["FOOTPRINT", "FreeSpace", "GridPlanner", "NoPathError", "clearance_cost", "grid_graph", "plan_waypoints",
           "thin_by_line_of_sight"]
