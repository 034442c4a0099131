"""Building blocks shared by the furniture builders: box panels, receptacle volumes, handles.

Every piece of furniture is built in its own frame: x along its width, +y its front (the side a
robot approaches), z up, origin on the floor at the centre of its footprint.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from tasks.appearance import RGBA
from tasks.collision_groups import ARTICULATED, GROUP_MARKER, GROUP_STRUCTURE, STATIC, CollisionGroup

RECEPTACLE_SITE_PREFIX = "rcp_"
HANDLE_SITE_PREFIX = "handle_"


class FurnitureError(ValueError):
    """A furniture piece asked for with impossible dimensions."""


@dataclass(frozen=True)
class Receptacle:
    """A surface objects may rest on. Its geometry lives in the model as the box site
    `rcp_<name>` spanning the free volume above the surface (half height = clearance / 2).

    kind: "open" (counter, tables, TV stand, sofa, chair), "drawer" or "fridge".
    """

    name: str
    kind: str
    furniture: str

    @property
    def site(self) -> str:
        return RECEPTACLE_SITE_PREFIX + self.name


@dataclass(frozen=True)
class Articulation:
    """A drawer or a door: its body, joint, handle site and the predicate thresholds (joint units)."""

    body: str
    joint: str
    kind: str            # "drawer" (slide, metres) or "door" (hinge, radians)
    open_at: float       # q >= open_at counts as open
    closed_at: float     # q <= closed_at counts as closed
    upper: float         # joint range is [0, upper]

    @property
    def handle(self) -> str:
        return HANDLE_SITE_PREFIX + self.body


def box(body: mujoco.MjsBody, half: tuple[float, float, float], centre: tuple[float, float, float],
        colour: str, collision: CollisionGroup = STATIC, name: str = "") -> mujoco.MjsGeom:
    """Add a box geom of half extents `half` centred at `centre` (body frame)."""
    if min(half) <= 0:
        raise FurnitureError(f"box {name or colour!r} needs positive half extents, got {half}")
    geom = body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=list(half), pos=list(centre),
                         rgba=list(RGBA[colour]))
    collision.apply(geom)
    geom.group = GROUP_STRUCTURE
    geom.friction = [0.8, 0.005, 0.0001]
    return geom


def box_between(body: mujoco.MjsBody, low: tuple[float, float, float], high: tuple[float, float, float],
                colour: str, collision: CollisionGroup = STATIC) -> mujoco.MjsGeom:
    """Add the axis-aligned box spanning corner `low` to corner `high` (body frame)."""
    low_a, high_a = np.asarray(low, float), np.asarray(high, float)
    return box(body, tuple((high_a - low_a) / 2), tuple((high_a + low_a) / 2), colour, collision)


def receptacle_site(body: mujoco.MjsBody, name: str, centre_xy: tuple[float, float], half_xy: tuple[float, float],
                    surface_z: float, clearance: float) -> None:
    """Mark the free volume above a surface (body frame) as the receptacle site `rcp_<name>`."""
    if min(half_xy) <= 0 or clearance <= 0:
        raise FurnitureError(f"receptacle {name!r} needs a positive area and clearance")
    body.add_site(name=RECEPTACLE_SITE_PREFIX + name, type=mujoco.mjtGeom.mjGEOM_BOX,
                  size=[half_xy[0], half_xy[1], clearance / 2],
                  pos=[centre_xy[0], centre_xy[1], surface_z + clearance / 2],
                  rgba=[0.2, 0.8, 0.2, 0.0], group=GROUP_MARKER)


def handle(body: mujoco.MjsBody, centre: tuple[float, float, float], vertical: bool, length: float = 0.16) -> None:
    """A bar handle standing 0.04 m proud of a front face at y = centre[1] - 0.04, and its site."""
    x, y, z = centre
    half = (0.012, 0.012, length / 2) if vertical else (length / 2, 0.012, 0.012)
    box(body, half, (x, y, z), "metal", ARTICULATED)
    for side in (-1, 1):   # the two standoffs joining the bar to the face
        offset = (0, 0, side * length * 0.4) if vertical else (side * length * 0.4, 0, 0)
        box(body, (0.008, 0.02, 0.008), (x + offset[0], y - 0.02, z + offset[2]), "metal", ARTICULATED)
    body.add_site(name=HANDLE_SITE_PREFIX + body.name, pos=[x, y, z], size=[0.015, 0.015, 0.015],
                  rgba=[1.0, 0.2, 0.2, 0.0], group=GROUP_MARKER)
