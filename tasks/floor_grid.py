"""The privileged floor map: rasterise the scene's walls, furniture and articulated parts onto a
models.occupancy.OccupancyGrid (not inflated)."""
from __future__ import annotations

import mujoco
import numpy as np

from models.occupancy import OccupancyGrid
from tasks.collision_groups import ARTICULATED, STATIC

RESOLUTION = 0.05
Z_BAND = (0.02, 1.5)       # heights a Fetch base, torso and tucked arm occupy
_SIGNS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)


def obstacle_geoms(model: mujoco.MjModel) -> np.ndarray:
    """Ids of the geoms that are walls, furniture or articulated parts (not the floor plane, the
    robot or objects): they are recognised by their collision group."""
    kinds = np.isin(model.geom_contype, [STATIC.contype, ARTICULATED.contype])
    return np.flatnonzero(kinds & (model.geom_type != mujoco.mjtGeom.mjGEOM_PLANE))


def _hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull (k, 2) of points (n, 2) (monotone chain)."""
    pts = sorted(set(map(tuple, np.round(points, 9))))
    if len(pts) <= 2:
        return np.array(pts)

    def half(seq):
        out = []
        for p in seq:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])) <= 0:
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(reversed(pts))
    return np.array(lower[:-1] + upper[:-1])


def _mark_polygon(occupied: np.ndarray, frame: OccupancyGrid, centres: np.ndarray, hull: np.ndarray) -> None:
    """Mark every cell the polygon touches (cell centres within half a cell diagonal of it); frame:
    a grid of occupied's shape giving the cell arithmetic, centres (ny, nx, 2) its cell centres."""
    res = frame.resolution
    pad = res * np.sqrt(0.5)
    ny, nx = occupied.shape
    lo_y, lo_x = frame.to_cell(hull.min(axis=0) - pad)
    hi = np.ceil((hull.max(axis=0) + pad - np.asarray(frame.origin)) / res).astype(int)   # exclusive bound
    ix0, iy0 = max(lo_x, 0), max(lo_y, 0)
    ix1, iy1 = min(hi[0], nx), min(hi[1], ny)
    if ix0 >= ix1 or iy0 >= iy1:
        return
    px, py = centres[iy0:iy1, ix0:ix1, 0], centres[iy0:iy1, ix0:ix1, 1]
    if len(hull) < 3:                      # degenerate: a segment or a point, use its box
        inside = (px >= hull[:, 0].min() - pad) & (px <= hull[:, 0].max() + pad) \
            & (py >= hull[:, 1].min() - pad) & (py <= hull[:, 1].max() + pad)
    else:
        edges = np.roll(hull, -1, axis=0) - hull
        normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1) / np.linalg.norm(edges, axis=1, keepdims=True)
        offsets = (px[..., None] - hull[:, 0]) * normals[:, 0] + (py[..., None] - hull[:, 1]) * normals[:, 1]
        inside = offsets.max(axis=-1) <= pad
    occupied[iy0:iy1, ix0:ix1] |= inside


def footprint_polygon(model: mujoco.MjModel, data: mujoco.MjData, geom: int) -> tuple[np.ndarray, tuple[float, float]]:
    """The floor shadow of geom `geom` in its current pose: the convex hull (k, 2) of its bounding
    box's corners projected on the floor, and the box's (lowest, highest) world height."""
    centre, half = model.geom_aabb[geom, :3], model.geom_aabb[geom, 3:]
    rot = data.geom_xmat[geom].reshape(3, 3)
    corners = data.geom_xpos[geom] + (centre + _SIGNS * half) @ rot.T
    return _hull(corners[:, :2]), (float(corners[:, 2].min()), float(corners[:, 2].max()))


def floor_grid(model: mujoco.MjModel, data: mujoco.MjData, bounds: tuple[float, float, float, float],
               resolution: float = RESOLUTION) -> OccupancyGrid:
    """Occupancy of the rectangle bounds = (x0, y0, x1, y1) by obstacle geoms in their current pose
    (data must have run mj_kinematics) that reach into the Z_BAND heights."""
    x0, y0, x1, y1 = bounds
    nx, ny = int(np.ceil((x1 - x0) / resolution)), int(np.ceil((y1 - y0) / resolution))
    occupied = np.zeros((ny, nx), dtype=bool)
    frame = OccupancyGrid(origin=(x0, y0), resolution=resolution, occupied=occupied)
    centres = frame.centres()
    for g in obstacle_geoms(model):
        hull, (low, high) = footprint_polygon(model, data, int(g))
        if high < Z_BAND[0] or low > Z_BAND[1]:
            continue
        _mark_polygon(occupied, frame, centres, hull)
    return OccupancyGrid(origin=(x0, y0), resolution=resolution, occupied=occupied)
