"""YCB-sized objects as MuJoCo free bodies: the ten object kinds of the benchmark.

Sizes are the YCB models' bounding boxes (the last dimension is the object's height standing
upright); masses are the YCB data set's. A body's origin is the centre of its bounding box.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco

from models.quaternion import from_yaw
from tasks.collision_groups import GROUP_OBJECT, OBJECT


# Rolling resistance (m) of the apple: a real apple is lumpy and barely rolls; with this it stays
# put in a drawer pulled open at about 1 m/s^2 (a perfect sphere with 0.002 rolls 4 cm or more).
APPLE_ROLLING = 0.01


class ObjectKindError(KeyError):
    """An object kind that is not one of the ten."""


@dataclass(frozen=True)
class ObjectKind:
    """shape: "box" (size = full x, y, height), "cylinder" (size = diameter, height), "sphere"
    (size = diameter) or "bowl" (diameter, height); mass kg; friction: sliding coefficient."""

    name: str
    shape: str
    size: tuple[float, ...]
    mass: float
    friction: float
    rgba: tuple[float, float, float, float]

    @property
    def height(self) -> float:
        return self.size[-1] if self.shape != "sphere" else self.size[0]

    @property
    def radius(self) -> float:
        """Radius of the smallest vertical cylinder around the object (for spacing on surfaces)."""
        if self.shape == "box":
            return math.hypot(self.size[0], self.size[1]) / 2
        return self.size[0] / 2


KINDS: dict[str, ObjectKind] = {kind.name: kind for kind in (
    ObjectKind("002_master_chef_can", "cylinder", (0.102, 0.139), 0.414, 0.8, (0.15, 0.30, 0.70, 1)),
    ObjectKind("003_cracker_box", "box", (0.158, 0.060, 0.210), 0.411, 0.8, (0.85, 0.15, 0.10, 1)),
    ObjectKind("004_sugar_box", "box", (0.089, 0.038, 0.175), 0.514, 0.8, (0.95, 0.85, 0.25, 1)),
    ObjectKind("005_tomato_soup_can", "cylinder", (0.066, 0.101), 0.349, 0.8, (0.80, 0.10, 0.12, 1)),
    ObjectKind("007_tuna_fish_can", "cylinder", (0.085, 0.033), 0.171, 0.8, (0.40, 0.55, 0.75, 1)),
    ObjectKind("008_pudding_box", "box", (0.110, 0.035, 0.089), 0.187, 0.8, (0.55, 0.35, 0.20, 1)),
    ObjectKind("009_gelatin_box", "box", (0.085, 0.028, 0.073), 0.097, 0.8, (0.90, 0.30, 0.45, 1)),
    ObjectKind("010_potted_meat_can", "box", (0.097, 0.050, 0.082), 0.370, 0.8, (0.20, 0.35, 0.80, 1)),
    ObjectKind("024_bowl", "bowl", (0.159, 0.053), 0.147, 0.8, (0.85, 0.25, 0.25, 1)),
    ObjectKind("013_apple", "sphere", (0.075,), 0.068, 1.0, (0.75, 0.15, 0.10, 1)),
)}


def kind(name: str) -> ObjectKind:
    try:
        return KINDS[name]
    except KeyError:
        raise ObjectKindError(f"unknown object kind {name!r}; known: {sorted(KINDS)}") from None


def _geom(body: mujoco.MjsBody, kind_: ObjectKind, geom_type, size, pos=(0, 0, 0), quat=(1, 0, 0, 0), mass=None):
    geom = body.add_geom(type=geom_type, size=list(size), pos=list(pos), quat=list(quat), rgba=list(kind_.rgba),
                         mass=kind_.mass if mass is None else mass)
    OBJECT.apply(geom)
    geom.group = GROUP_OBJECT
    geom.friction = [kind_.friction, 0.01, APPLE_ROLLING if kind_.shape == "sphere" else 0.002]
    # rolling resistance keeps the apple still, and a can put down on its side (a side grasp placed
    # with the hand pointing down) from rolling off its goal at 6 mm/s, as no real can does for long
    geom.condim = 6
    geom.solref = [0.01, 1.0]
    return geom


def _add_bowl(body: mujoco.MjsBody, kind_: ObjectKind) -> None:
    """A flat base disc and a ring of eight wall plates."""
    radius, half_h = kind_.size[0] / 2, kind_.size[1] / 2
    wall_mass = (kind_.mass - 0.04) / 8
    _geom(body, kind_, mujoco.mjtGeom.mjGEOM_CYLINDER, (radius * 0.62, 0.005), (0, 0, -half_h + 0.005), mass=0.04)
    for k in range(8):
        angle = k * math.pi / 4
        r = radius - 0.004
        _geom(body, kind_, mujoco.mjtGeom.mjGEOM_BOX, (0.004, radius * math.tan(math.pi / 8), half_h - 0.001),
              (r * math.cos(angle), r * math.sin(angle), 0.001), from_yaw(angle),
              mass=wall_mass)


def add_object(parent: mujoco.MjsBody, name: str, kind_: ObjectKind, pos, yaw: float) -> mujoco.MjsBody:
    """A free body `name` of `kind_` with its origin at pos (3,), rotated by yaw about z."""
    body = parent.add_body(name=name, pos=list(pos), quat=list(from_yaw(yaw)))
    body.add_freejoint(name=f"{name}_free")
    if kind_.shape == "box":
        _geom(body, kind_, mujoco.mjtGeom.mjGEOM_BOX, [s / 2 for s in kind_.size])
    elif kind_.shape == "cylinder":
        _geom(body, kind_, mujoco.mjtGeom.mjGEOM_CYLINDER, (kind_.size[0] / 2, kind_.size[1] / 2))
    elif kind_.shape == "sphere":
        _geom(body, kind_, mujoco.mjtGeom.mjGEOM_SPHERE, (kind_.size[0] / 2,))
    else:
        _add_bowl(body, kind_)
        # Keep the centre of mass at the body origin, as for the other kinds (goals are centres).
        body.explicitinertial = True
        body.mass, body.ipos = kind_.mass, [0.0, 0.0, 0.0]
        radius, height = kind_.size[0] / 2, kind_.size[1]
        side = kind_.mass * (3 * radius ** 2 + height ** 2) / 12
        body.inertia = [side, side, kind_.mass * radius ** 2 / 2]
    return body
