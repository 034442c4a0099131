"""Distances in the floor plane, on Python floats (the goal checks and the route ask every tick,
where numpy's call overhead on two numbers is most of the cost)."""
from __future__ import annotations

import math


def planar_distance(point, x: float, y: float) -> float:
    """|point[:2] - (x, y)| in metres."""
    dx, dy = float(point[0]) - x, float(point[1]) - y
    return math.sqrt(dx * dx + dy * dy)
