"""Small scenes for the robot tests, each built with MjSpec around add_fetch."""
from __future__ import annotations

import robots  # noqa: F401  (GL backend before mujoco)
import mujoco
import numpy as np

from robots.fetch import ARM_REST, add_fetch
from robots.robot import FetchRobot


def empty_spec() -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[30, 30, 0.1])
    spec.worldbody.add_light(name="light", pos=[0, 0, 5], dir=[0, 0, -1], castshadow=False,
                             type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    return spec


def add_box(spec, name, centre, half, rgba=(0.8, 0.3, 0.2, 1.0), free=False, mass=0.2):
    body = spec.worldbody.add_body(name=name, pos=list(centre))
    if free:
        body.add_freejoint(name=f"{name}_free")
    body.add_geom(name=f"{name}_geom", type=mujoco.mjtGeom.mjGEOM_BOX, size=list(half), rgba=list(rgba), mass=mass)
    return body


def build(decorate=None, graspable=(), handles=(), arm=ARM_REST):
    """Spec with floor + Fetch, `decorate(spec)` adds the rest; returns (model, data, robot)."""
    spec = empty_spec()
    add_fetch(spec)
    if decorate is not None:
        decorate(spec)
    model = spec.compile()
    data = mujoco.MjData(model)
    robot = FetchRobot(model, data, graspable=graspable, handles=handles)
    robot.set_arm(arm)
    return model, data, robot


def rest_ee_position(arm=ARM_REST) -> np.ndarray:
    """The ee point of a Fetch at the origin with the arm at `arm`."""
    _, _, robot = build(arm=arm)
    return robot.observe()["ee_pos"]
