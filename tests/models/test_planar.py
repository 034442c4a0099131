"""models.planar.planar_distance: the floor-plane distance the goal checks and the route share."""
from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings, strategies as st

from models.planar import planar_distance

coordinates = st.floats(-1e3, 1e3, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(px=coordinates, py=coordinates, x=coordinates, y=coordinates, z=coordinates)
def test_is_the_distance_in_the_plane_and_ignores_height(px, py, x, y, z):
    distance = planar_distance(np.array([px, py, z]), x, y)
    # the squares underflow below about 1e-154 m (hypot does not): irrelevant on a floor plan
    assert math.isclose(distance, math.hypot(px - x, py - y), rel_tol=1e-15, abs_tol=1e-150)
    assert distance == planar_distance((x, y), px, py)            # symmetric, to the bit
