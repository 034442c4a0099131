"""A compiled, empty apartment in a given articulation state, with its floor map and surfaces,
cached so that every episode of a layout reuses one compile."""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import mujoco

from models.occupancy import OccupancyGrid
from tasks.apartment.build import Apartment, Layout, build_apartment
from tasks.apartment.catalog import grid_bounds, layout
from tasks.floor_grid import floor_grid
from tasks.reachability import Reachability
from tasks.surfaces import Surface, read_surfaces

Articulation = tuple[tuple[str, float], ...]      # (joint name, position) pairs; unnamed joints at 0


@dataclass(eq=False)
class LayoutContext:
    layout: Layout
    apartment: Apartment
    model: mujoco.MjModel
    data: mujoco.MjData
    grid: OccupancyGrid
    reach: Reachability
    surfaces: dict[str, Surface]


def set_articulation(model: mujoco.MjModel, data: mujoco.MjData, articulation: Articulation) -> None:
    for joint, q in articulation:
        data.qpos[model.joint(joint).qposadr[0]] = q


@lru_cache(maxsize=32)
def layout_context(macro: int, micro: int, articulation: Articulation = ()) -> LayoutContext:
    """The empty apartment (macro, micro) with the joints of `articulation` set."""
    chosen = layout(macro, micro)
    apartment = build_apartment(chosen)
    model = apartment.spec.compile()
    data = mujoco.MjData(model)
    set_articulation(model, data, articulation)
    mujoco.mj_kinematics(model, data)
    grid = floor_grid(model, data, grid_bounds(chosen))
    return LayoutContext(chosen, apartment, model, data, grid, Reachability(grid),
                         read_surfaces(model, data, apartment.receptacles))
