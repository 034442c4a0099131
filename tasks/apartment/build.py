"""Turn a furnished layout into a mujoco.MjSpec: floor, walls with doorways, furniture."""
from __future__ import annotations

from dataclasses import dataclass

import mujoco

from models.quaternion import from_yaw
from tasks.apartment.placement import Placement
from tasks.apartment.plans import WALL_HEIGHT, WALL_THICKNESS, FloorPlan
from tasks.furniture.parts import Articulation, Receptacle
from tasks.appearance import RGBA, configure_fast_rendering
from tasks.collision_groups import GROUP_STRUCTURE, STATIC

TIMESTEP = 1.0 / 240.0


@dataclass(frozen=True)
class Layout:
    """One of the 105 apartments: floor plan `macro` (0..4) furnished as variation `micro` (0..20)."""

    macro: int
    micro: int
    plan: FloorPlan
    placements: tuple[Placement, ...]

    def placement(self, name: str) -> Placement:
        for placement in self.placements:
            if placement.name == name:
                return placement
        raise KeyError(f"layout ({self.macro}, {self.micro}) has no piece named {name!r}")


@dataclass
class Apartment:
    """A freshly built scene spec and what it contains (names resolve in the compiled model)."""

    spec: mujoco.MjSpec
    layout: Layout
    receptacles: tuple[Receptacle, ...]
    articulations: tuple[Articulation, ...]

    def receptacle(self, name: str) -> Receptacle:
        for receptacle in self.receptacles:
            if receptacle.name == name:
                return receptacle
        raise KeyError(f"no receptacle named {name!r}")

    def articulation(self, body: str) -> Articulation:
        for articulation in self.articulations:
            if articulation.body == body:
                return articulation
        raise KeyError(f"no articulated body named {body!r}")


def _wall_box(spec: mujoco.MjSpec, name: str, x0: float, y0: float, x1: float, y1: float) -> None:
    geom = spec.worldbody.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX,
                                   size=[(x1 - x0) / 2, (y1 - y0) / 2, WALL_HEIGHT / 2],
                                   pos=[(x0 + x1) / 2, (y0 + y1) / 2, WALL_HEIGHT / 2], rgba=list(RGBA["wall"]))
    STATIC.apply(geom)
    geom.group = GROUP_STRUCTURE


def _add_walls(spec: mujoco.MjSpec, plan: FloorPlan) -> None:
    width, height, t = plan.size[0], plan.size[1], WALL_THICKNESS / 2
    _wall_box(spec, "wall_south", -t, -t, width + t, t)
    _wall_box(spec, "wall_north", -t, height - t, width + t, height + t)
    _wall_box(spec, "wall_west", -t, t, t, height - t)
    _wall_box(spec, "wall_east", width - t, t, width + t, height - t)
    for w, wall in enumerate(plan.walls):
        axis = 1 if wall.vertical else 0
        low, high = sorted((wall.start[axis], wall.end[axis]))
        cuts = [low + t] + [edge for door in sorted(wall.doorways) for edge in door] + [high - t]
        for k in range(0, len(cuts), 2):
            a, b = cuts[k], cuts[k + 1]
            if b - a < 1e-6:
                continue
            if wall.vertical:
                _wall_box(spec, f"wall_{w}_{k // 2}", wall.start[0] - t, a, wall.start[0] + t, b)
            else:
                _wall_box(spec, f"wall_{w}_{k // 2}", a, wall.start[1] - t, b, wall.start[1] + t)


def build_apartment(layout: Layout) -> Apartment:
    """A new MjSpec of the apartment (no objects, no robot): angles in radians, timestep 1/240 s,
    fast visuals."""
    spec = mujoco.MjSpec()
    spec.modelname = f"apartment_{layout.macro}_{layout.micro}"
    spec.compiler.degree = False                     # hinge ranges in radians (the fridge door)
    spec.option.timestep = TIMESTEP
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.noslip_iterations = 0
    configure_fast_rendering(spec)
    width, height = layout.plan.size
    floor = spec.worldbody.add_geom(name="apartment_floor", type=mujoco.mjtGeom.mjGEOM_PLANE,
                                    size=[width / 2 + 1, height / 2 + 1, 0.1], pos=[width / 2, height / 2, 0],
                                    rgba=list(RGBA["floor"]))
    STATIC.apply(floor)
    floor.group = GROUP_STRUCTURE
    _add_walls(spec, layout.plan)
    articulations, receptacles = [], []
    for placement in layout.placements:
        arts, recs = placement.piece.build(spec.worldbody, placement.name, (placement.x, placement.y),
                                           list(from_yaw(placement.yaw)))
        articulations += arts
        receptacles += recs
    return Apartment(spec=spec, layout=layout, receptacles=tuple(receptacles), articulations=tuple(articulations))
