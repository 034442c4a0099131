"""Collision groups and geom groups shared by every scene part.

Collision rule (MuJoCo): two geoms touch when (contype_a & conaffinity_b) | (contype_b & conaffinity_a).
The robot's geoms are (contype 2, conaffinity 1) (robots.fetch). Static furniture and articulated parts
(drawers, doors) ignore each other, so a drawer slides inside its carcass on its joint alone and an
open door may swing through nothing; objects touch everything; the validation probe (a footprint
cylinder) touches walls, furniture and articulated parts but not objects.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco


@dataclass(frozen=True)
class CollisionGroup:
    contype: int
    conaffinity: int

    def apply(self, geom: mujoco.MjsGeom) -> None:
        geom.contype, geom.conaffinity = self.contype, self.conaffinity


STATIC = CollisionGroup(contype=4, conaffinity=1 | 2)       # meets the robot (2) and objects (1)
ARTICULATED = CollisionGroup(contype=8, conaffinity=1 | 2)  # the same, but not STATIC
OBJECT = CollisionGroup(contype=1, conaffinity=1)           # meets all of the above and each other
PROBE = CollisionGroup(contype=16, conaffinity=4 | 8)       # meets STATIC and ARTICULATED only

# Geom groups (MuJoCo's 0..5) used to tell parts apart without name parsing.
GROUP_STRUCTURE = 0      # walls, floor, furniture, articulated parts: obstacles of the floor map
GROUP_OBJECT = 1         # graspable objects
GROUP_MARKER = 4         # invisible-by-default helper geoms (none collide)
