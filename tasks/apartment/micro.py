"""Micro variations: one random furnishing of a floor plan, drawn from a numpy Generator.

Per variation the counter's length, sink and drawers, the fridge's end and hinge, the walls that
the counter, sofa and TV stand back onto, the tables' sizes, poses and rooms and the chair's side
all change; `furnish` returns None when a draw breaks a clearance rule (the caller draws again).
"""
from __future__ import annotations

import math

import numpy as np

from tasks.apartment.placement import Placement
from tasks.apartment.plans import WALL_THICKNESS, FloorPlan, Rect
from tasks.furniture.counter import CounterSpec
from tasks.furniture.pieces import Chair, Counter, Fridge, Sofa, Table, TvStand

PASSAGE = 0.9              # free floor kept between two pieces in the same room
SIDES = ("south", "east", "north", "west")
_SIDE_YAW = {"south": 0.0, "east": math.pi / 2, "north": math.pi, "west": -math.pi / 2}


def _wall_run(room: Rect, side: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """(start point on the wall's inner face, tangent = the pieces' local +x, inward normal, length)."""
    inner = room.inset(WALL_THICKNESS / 2)
    runs = {"south": ((inner.x0, inner.y0), (1, 0), (0, 1), inner.x1 - inner.x0),
            "north": ((inner.x1, inner.y1), (-1, 0), (0, -1), inner.x1 - inner.x0),
            "east": ((inner.x1, inner.y0), (0, 1), (-1, 0), inner.y1 - inner.y0),
            "west": ((inner.x0, inner.y1), (0, -1), (1, 0), inner.y1 - inner.y0)}
    start, tangent, normal, length = runs[side]
    return np.array(start, float), np.array(tangent, float), np.array(normal, float), length


def _against_wall(room: Rect, side: str, along: float, name: str, piece, gap: float = 0.01) -> Placement:
    """`piece` backed onto `side` of `room`, its centre `along` metres down the wall run."""
    start, tangent, normal, _ = _wall_run(room, side)
    centre = start + tangent * along + normal * (piece.size[1] / 2 + gap)
    return Placement(name, piece, float(centre[0]), float(centre[1]), _SIDE_YAW[side])


def _kitchen(room: Rect, rng: np.random.Generator) -> list[Placement] | None:
    length = float(rng.choice([2.6, 2.9, 3.2]))
    sink_at = float(rng.uniform(0.4, 0.6))
    spans = (sink_at * length - 0.3, (1 - sink_at) * length - 0.3)
    drawers = [max(1, int(span // 0.45)) for span in spans]
    layout = CounterSpec(length=length, sink_at=sink_at, drawers_left=drawers[0], drawers_right=drawers[1])
    fridge_right = bool(rng.integers(2))
    side = SIDES[int(rng.integers(4))]
    run = _wall_run(room, side)[3]
    group = length + 0.04 + 0.76 + 0.7                      # counter, gap, fridge, door swing
    if run < group + 0.1:
        return None
    first = float(rng.uniform(0.05, run - group - 0.05))
    if fridge_right:
        counter_at, fridge_at = first + length / 2, first + length + 0.04 + 0.38
    else:
        fridge_at, counter_at = first + 0.7 + 0.38, first + 0.7 + 0.76 + 0.04 + length / 2
    return [_against_wall(room, side, counter_at, "counter", Counter(layout)),
            _against_wall(room, side, fridge_at, "fridge", Fridge(hinge_side=1 if fridge_right else -1))]


def _living(room: Rect, rng: np.random.Generator) -> list[Placement] | None:
    sofa, tv = Sofa(width=float(rng.uniform(1.8, 2.3))), TvStand(width=float(rng.uniform(1.4, 1.9)))
    sofa_side = SIDES[int(rng.integers(4))]
    opposite = SIDES[(SIDES.index(sofa_side) + 2) % 4]
    tv_side = opposite if rng.random() < 0.7 else SIDES[(SIDES.index(sofa_side) + int(rng.choice([1, 3]))) % 4]
    placed = []
    for name, piece, side in (("sofa", sofa, sofa_side), ("tv_stand", tv, tv_side)):
        run = _wall_run(room, side)[3]
        if run < piece.size[0] + 0.2:
            return None
        placed.append(_against_wall(room, side, float(rng.uniform(piece.size[0] / 2 + 0.1, run - piece.size[0] / 2 - 0.1)),
                                    name, piece))
    return placed


def _free_standing(room: Rect, name: str, piece, rng: np.random.Generator) -> Placement | None:
    yaw = float(rng.choice([0.0, math.pi / 2]))
    w, d = piece.size
    half = np.array([w, d] if yaw == 0.0 else [d, w]) / 2 + PASSAGE
    inner = room.inset(WALL_THICKNESS / 2)
    if inner.x1 - inner.x0 < 2 * half[0] or inner.y1 - inner.y0 < 2 * half[1]:
        return None
    x = rng.uniform(inner.x0 + half[0], inner.x1 - half[0])
    y = rng.uniform(inner.y0 + half[1], inner.y1 - half[1])
    return Placement(name, piece, float(x), float(y), yaw, front_zone=False)


def _chair_at(table: Placement, rng: np.random.Generator) -> Placement:
    """The chair at the middle of one side of the table, its front towards the table."""
    side = int(rng.integers(4))
    box = table.footprint
    cx, cy = (box.x0 + box.x1) / 2, (box.y0 + box.y1) / 2
    offset = 0.02 + 0.24
    x, y = [(cx, box.y0 - offset), (box.x1 + offset, cy), (cx, box.y1 + offset), (box.x0 - offset, cy)][side]
    yaw = [0.0, math.pi / 2, math.pi, -math.pi / 2][side]
    return Placement("chair", Chair(), x, y, yaw, front_zone=False)


def _clear(plan: FloorPlan, rooms: dict[str, list[Placement]]) -> bool:
    doorway_zones = [zone for wall in plan.walls for zone in wall.doorway_rects(PASSAGE)]
    allowed_close = {frozenset(("counter", "fridge")), frozenset(("table_0", "chair"))}
    for room_name, placed in rooms.items():
        inner = plan.rooms[room_name].inset(WALL_THICKNESS / 2)
        for a in placed:
            if not inner.contains(a.footprint) or any(a.footprint.overlaps(z) for z in doorway_zones):
                return False
            for zone in a.keep_free():
                if not inner.contains(zone) or any(zone.overlaps(b.footprint) for b in placed if b is not a):
                    return False
            for b in placed:
                if a.name < b.name and frozenset((a.name, b.name)) not in allowed_close \
                        and a.footprint.gap(b.footprint) < PASSAGE:
                    return False
    return True


def furnish(plan: FloorPlan, rng: np.random.Generator) -> list[Placement] | None:
    """One draw of all seven pieces, or None if it breaks a clearance rule."""
    kitchen = _kitchen(plan.rooms["kitchen"], rng)
    living = _living(plan.rooms["living"], rng)
    table_0 = _free_standing(plan.rooms["dining"], "table_0",
                             Table(float(rng.uniform(1.2, 1.6)), float(rng.uniform(0.8, 0.95))), rng)
    side_room = "living" if rng.random() < 0.5 else "dining"
    table_1 = _free_standing(plan.rooms[side_room], "table_1",
                             Table(float(rng.uniform(0.8, 1.1)), float(rng.uniform(0.55, 0.7))), rng)
    if kitchen is None or living is None or table_0 is None or table_1 is None:
        return None
    rooms = {"kitchen": kitchen, "living": living, "dining": [table_0, _chair_at(table_0, rng)]}
    rooms[side_room].append(table_1)
    return None if not _clear(plan, rooms) else [p for placed in rooms.values() for p in placed]
