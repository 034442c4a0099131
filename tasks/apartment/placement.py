"""A furniture piece placed in the apartment: pose, world footprint and the floor it keeps free."""
from __future__ import annotations

import math
from dataclasses import dataclass

from tasks.apartment.plans import Rect
from tasks.furniture.pieces import Fridge, Piece

FRONT_CLEARANCE = 0.9      # floor in front of a wall-backed piece kept free (drawers, robot)


@dataclass(frozen=True)
class Placement:
    """`piece` named `name` with its local origin at (x, y) and yaw a multiple of pi / 2 (local +y
    is the piece's front). `front_zone`: whether the floor in front of it must stay free."""

    name: str
    piece: Piece
    x: float
    y: float
    yaw: float
    front_zone: bool = True

    def local_to_world(self, x0: float, y0: float, x1: float, y1: float) -> Rect:
        """The world AABB of a local rectangle (exact, since the yaw is a multiple of pi / 2)."""
        c, s = round(math.cos(self.yaw)), round(math.sin(self.yaw))
        xs = [self.x + c * px - s * py for px in (x0, x1) for py in (y0, y1)]
        ys = [self.y + s * px + c * py for px in (x0, x1) for py in (y0, y1)]
        return Rect(min(xs), min(ys), max(xs), max(ys))

    @property
    def footprint(self) -> Rect:
        w, d = self.piece.size
        return self.local_to_world(-w / 2, -d / 2, w / 2, d / 2)

    def keep_free(self) -> list[Rect]:
        """Floor that must stay clear of other furniture and walls: the front zone and, for the
        fridge, the quarter the door sweeps when it opens to 135 degrees."""
        if not self.front_zone:
            return []
        w, d = self.piece.size
        zones = [self.local_to_world(-w / 2, d / 2, w / 2, d / 2 + FRONT_CLEARANCE)]
        if isinstance(self.piece, Fridge):
            side = self.piece.hinge_side
            x_a, x_b = side * w / 2, side * (w / 2 + 0.62)
            zones.append(self.local_to_world(min(x_a, x_b), d / 2, max(x_a, x_b), d / 2 + 0.82))
        return zones
