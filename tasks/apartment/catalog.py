"""The 105 layouts: `layout(macro, micro)` draws furnishings until one passes every check.

Deterministic: variation (macro, micro) seeds its own numpy Generator. A draw is kept when the
clearance rules hold and, on the compiled apartment's floor grid, every room is in one connected
drivable region with the doors closed and with the fridge open, and every receptacle has
surface within reach of it.
"""
from __future__ import annotations

from functools import lru_cache

import mujoco
import numpy as np

from tasks.apartment.build import Apartment, Layout, build_apartment
from tasks.apartment.micro import furnish
from tasks.apartment.plans import N_MACRO, N_MICRO, LayoutError, floor_plan
from tasks.floor_grid import floor_grid
from tasks.reachability import Reachability

MAX_DRAWS = 20000
PLACE_REACH = 0.7          # a surface point counts as reachable within this of drivable floor
FRIDGE_OPEN = 2.356


def grid_bounds(layout: Layout) -> tuple[float, float, float, float]:
    width, height = layout.plan.size
    return (-0.5, -0.5, width + 0.5, height + 0.5)


def surface_lattice(model: mujoco.MjModel, data: mujoco.MjData, site: int, n: int = 5) -> np.ndarray:
    """World points (n * n, 3) on the surface under a receptacle site, edge to edge."""
    half = model.site_size[site]
    u = np.linspace(-1, 1, n)
    local = np.array([[a * half[0], b * half[1], -half[2]] for a in u for b in u])
    return data.site_xpos[site] + local @ data.site_xmat[site].reshape(3, 3).T


def _passes(apartment: Apartment) -> bool:
    model = apartment.spec.compile()
    data = mujoco.MjData(model)
    layout = apartment.layout
    fridge_joint = model.joint("fridge_door_hinge").qposadr[0]
    for door in (0.0, FRIDGE_OPEN):
        data.qpos[fridge_joint] = door
        mujoco.mj_kinematics(model, data)
        reach = Reachability(floor_grid(model, data, grid_bounds(layout)))
        for room in layout.plan.rooms.values():
            centre = np.array([[(room.x0 + room.x1) / 2, (room.y0 + room.y1) / 2]])
            inside = reach.grid.to_cell(np.array([[room.x0 + 0.1, room.y0 + 0.1], [room.x1 - 0.1, room.y1 - 0.1]]))
            block = reach.main[inside[0, 0]:inside[1, 0], inside[0, 1]:inside[1, 1]]
            if not block.any() or not np.isfinite(reach.reach_distance(centre)).all():
                return False
        for receptacle in apartment.receptacles:
            points = surface_lattice(model, data, model.site(receptacle.site).id)
            if (reach.reach_distance(points[:, :2]) <= PLACE_REACH).sum() < 4:
                return False
    return True


@lru_cache(maxsize=None)
def layout(macro: int, micro: int) -> Layout:
    """Layout `micro` (0..20) of floor plan `macro` (0..4)."""
    plan = floor_plan(macro)
    if not 0 <= micro < N_MICRO:
        raise LayoutError(f"micro variation must be in 0..{N_MICRO - 1}, got {micro!r}")
    rng = np.random.default_rng([macro, micro, 7919])
    for _ in range(MAX_DRAWS):
        placements = furnish(plan, rng)
        if placements is None:
            continue
        candidate = Layout(macro=macro, micro=micro, plan=plan, placements=tuple(placements))
        if _passes(build_apartment(candidate)):
            return candidate
    raise LayoutError(f"no furnishing of floor plan {macro} passed the checks in {MAX_DRAWS} draws (micro {micro})")


def all_layouts() -> list[Layout]:
    return [layout(m, u) for m in range(N_MACRO) for u in range(N_MICRO)]
