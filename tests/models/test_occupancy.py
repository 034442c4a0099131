import numpy as np
import pytest

from models.occupancy import GridError, OccupancyGrid


def test_cell_and_world_round_trip_and_free_queries():
    occupied = np.zeros((4, 6), dtype=bool)
    occupied[2, 3] = True
    grid = OccupancyGrid(origin=(-1.0, 2.0), resolution=0.5, occupied=occupied)
    # centre of cell (iy=2, ix=3): x = -1 + 3.5 * 0.5, y = 2 + 2.5 * 0.5
    centre = grid.to_world(np.array([2, 3]))
    np.testing.assert_allclose(centre, [0.75, 3.25])
    np.testing.assert_array_equal(grid.to_cell(centre), [2, 3])
    free = grid.is_free(np.array([[0.75, 3.25], [0.2, 2.2], [-1.1, 2.1], [5.0, 2.1]]))
    np.testing.assert_array_equal(free, [False, True, False, False])  # occupied, free, outside, outside


def test_grid_is_read_only_and_validated():
    grid = OccupancyGrid((0, 0), 0.05, np.zeros((2, 2), dtype=bool))
    with pytest.raises(ValueError):
        grid.occupied[0, 0] = True
    with pytest.raises(GridError, match="bool"):
        OccupancyGrid((0, 0), 0.05, np.zeros((2, 2)))
    with pytest.raises(GridError, match="resolution"):
        OccupancyGrid((0, 0), 0.0, np.zeros((2, 2), dtype=bool))


def test_centres_and_lookup_agree_with_to_world_and_to_cell():
    rng = np.random.default_rng(3)
    grid = OccupancyGrid(origin=(-1.3, 0.7), resolution=0.25, occupied=rng.random((5, 7)) < 0.3)
    centres = grid.centres()
    assert centres.shape == (5, 7, 2)
    for iy, ix in [(0, 0), (4, 6), (2, 3)]:
        np.testing.assert_array_equal(centres[iy, ix], grid.to_world(np.array([iy, ix])))
        np.testing.assert_array_equal(grid.to_cell(centres[iy, ix]), [iy, ix])
    values = rng.normal(size=(5, 7))
    points = np.array([centres[1, 2], centres[4, 0] + [0.1, -0.1], [-1.4, 0.8], [0.5, 3.0]])
    np.testing.assert_array_equal(grid.lookup(values, points, np.nan)[:2], [values[1, 2], values[4, 0]])
    assert np.isnan(grid.lookup(values, points, np.nan)[2:]).all()              # off the grid


def test_the_compiled_cell_index_is_to_cell_on_every_axis():
    """cell_index (what the navigation and floor-map kernels call) gives to_cell's cells, on cell
    borders too (points on multiples of the resolution, where floor decides)."""
    from fg_engine.compiled import kernel
    from models.occupancy import cell_index

    @kernel
    def cells(points, x0, y0, resolution):
        out = np.empty((points.shape[0], 2), np.int64)
        for k in range(points.shape[0]):
            out[k, 0] = int(cell_index(points[k, 1], y0, resolution))
            out[k, 1] = int(cell_index(points[k, 0], x0, resolution))
        return out

    grid = OccupancyGrid((-1.3, 0.7), 0.05, np.zeros((40, 60), bool))
    rng = np.random.default_rng(4)
    points = np.concatenate([rng.uniform(-2.0, 3.0, (500, 2)),
                             np.array(grid.origin) + rng.integers(-5, 60, (200, 2)) * grid.resolution])
    np.testing.assert_array_equal(cells(points, *grid.origin, grid.resolution), grid.to_cell(points))
