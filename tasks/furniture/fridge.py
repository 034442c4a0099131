"""The refrigerator: a freezer block, a fridge compartment with a middle shelf, a hinged door."""
from __future__ import annotations

import mujoco

from tasks.furniture.parts import Articulation, FurnitureError, Receptacle, box_between, handle, receptacle_site
from tasks.collision_groups import ARTICULATED

WIDTH, DEPTH, HEIGHT = 0.76, 0.72, 1.80
WALL = 0.04
COMPARTMENT_FLOOR = 0.80
SHELF_TOP = 1.22
DOOR_THICKNESS = 0.05
DOOR_RANGE = 2.36


def add_fridge(parent: mujoco.MjsBody, pos: tuple[float, float], yaw_quat: list[float], hinge_side: int):
    """Build the fridge under `parent`. hinge_side: -1 hinges the door on the fridge's left edge
    (seen from the front), +1 on its right edge; the open door swings out past that edge.
    Returns (articulations, receptacles, body name)."""
    if hinge_side not in (-1, 1):
        raise FurnitureError(f"fridge hinge_side must be -1 or +1, got {hinge_side!r}")
    body = parent.add_body(name="fridge", pos=[pos[0], pos[1], 0.0], quat=yaw_quat)
    hw, hd = WIDTH / 2, DEPTH / 2
    box_between(body, (-hw, -hd, 0.0), (hw, hd, COMPARTMENT_FLOOR), "fridge")                        # freezer
    box_between(body, (-hw, -hd, COMPARTMENT_FLOOR), (-hw + WALL, hd, HEIGHT), "fridge")             # left side
    box_between(body, (hw - WALL, -hd, COMPARTMENT_FLOOR), (hw, hd, HEIGHT), "fridge")               # right side
    box_between(body, (-hw + WALL, -hd, COMPARTMENT_FLOOR), (hw - WALL, -hd + WALL, HEIGHT), "fridge_inside")  # back
    box_between(body, (-hw + WALL, -hd + WALL, HEIGHT - WALL), (hw - WALL, hd, HEIGHT), "fridge")     # top
    box_between(body, (-hw + WALL, -hd + WALL, SHELF_TOP - 0.02), (hw - WALL, hd - 0.03, SHELF_TOP), "fridge_inside")
    box_between(body, (-hw + 0.02, hd - 0.01, 0.05), (hw - 0.02, hd + 0.01, COMPARTMENT_FLOOR - 0.03), "fridge")  # freezer front
    receptacle = Receptacle(name="fridge_shelf", kind="fridge", furniture="fridge")
    receptacle_site(body, receptacle.name, (0.0, (-hd + WALL + hd - 0.03) / 2 - 0.01),
                    (hw - WALL - 0.03, (hd - 0.03 - (-hd + WALL)) / 2 - 0.04), SHELF_TOP,
                    HEIGHT - WALL - SHELF_TOP - 0.02)

    door = body.add_body(name="fridge_door", pos=[hinge_side * hw, hd + 0.002, 0.0])
    door.add_joint(name="fridge_door_hinge", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, -hinge_side],
                   range=[0.0, DOOR_RANGE], damping=3.0, frictionloss=1.0, armature=0.2)
    far = -hinge_side * WIDTH                                   # the door's free edge, door frame
    low_x, high_x = sorted((0.0, far))
    geom = box_between(door, (low_x, 0.0, COMPARTMENT_FLOOR + 0.01), (high_x, DOOR_THICKNESS, HEIGHT - 0.01),
                       "fridge", ARTICULATED)
    geom.density = 150.0
    handle(door, (far + hinge_side * 0.07, DOOR_THICKNESS + 0.04, 1.30), vertical=True, length=0.30)
    articulation = Articulation(body="fridge_door", joint="fridge_door_hinge", kind="door", open_at=1.42,
                                closed_at=0.15, upper=DOOR_RANGE)
    return [articulation], [receptacle], "fridge"
