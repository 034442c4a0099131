"""The five floor plans (macro layouts): rooms tiling a rectangle and the interior walls' doorways.

Coordinates in metres; a room rectangle is its free floor between wall centre lines. Each plan
has a kitchen, a dining area and a living area; interior walls carry 1.2 m doorways.
"""
from __future__ import annotations

from dataclasses import dataclass

WALL_THICKNESS = 0.10
WALL_HEIGHT = 2.2
DOORWAY = 1.2
N_MACRO = 5
N_MICRO = 21


class LayoutError(ValueError):
    """An unknown layout or one that cannot be furnished."""


@dataclass(frozen=True)
class Rect:
    x0: float
    y0: float
    x1: float
    y1: float

    def inset(self, margin: float) -> "Rect":
        return Rect(self.x0 + margin, self.y0 + margin, self.x1 - margin, self.y1 - margin)

    def grow(self, margin: float) -> "Rect":
        return self.inset(-margin)

    def overlaps(self, other: "Rect") -> bool:
        return self.x0 < other.x1 and other.x0 < self.x1 and self.y0 < other.y1 and other.y0 < self.y1

    def contains(self, other: "Rect") -> bool:
        return self.x0 <= other.x0 and other.x1 <= self.x1 and self.y0 <= other.y0 and other.y1 <= self.y1

    def gap(self, other: "Rect") -> float:
        """Euclidean distance between the two rectangles (0 when they touch or overlap)."""
        dx = max(other.x0 - self.x1, self.x0 - other.x1, 0.0)
        dy = max(other.y0 - self.y1, self.y0 - other.y1, 0.0)
        return (dx * dx + dy * dy) ** 0.5


@dataclass(frozen=True)
class Wall:
    """An axis-aligned interior wall on a centre line from `start` to `end` with doorway gaps,
    each doorway given as (from, to) along the wall's own axis in world coordinates."""

    start: tuple[float, float]
    end: tuple[float, float]
    doorways: tuple[tuple[float, float], ...]

    @property
    def vertical(self) -> bool:
        return self.start[0] == self.end[0]

    def doorway_rects(self, depth: float) -> list[Rect]:
        """The floor on both sides of each doorway, `depth` deep, that must stay free."""
        rects = []
        for low, high in self.doorways:
            if self.vertical:
                x = self.start[0]
                rects.append(Rect(x - depth, low - 0.2, x + depth, high + 0.2))
            else:
                y = self.start[1]
                rects.append(Rect(low - 0.2, y - depth, high + 0.2, y + depth))
        return rects


@dataclass(frozen=True)
class FloorPlan:
    index: int
    size: tuple[float, float]
    rooms: dict[str, Rect]                 # "kitchen", "dining", "living"
    walls: tuple[Wall, ...]


def _door(centre: float) -> tuple[float, float]:
    return (centre - DOORWAY / 2, centre + DOORWAY / 2)


PLANS: tuple[FloorPlan, ...] = (
    FloorPlan(0, (11.0, 6.0),
              {"kitchen": Rect(0, 0, 3.6, 6), "dining": Rect(3.6, 0, 7.0, 6), "living": Rect(7.0, 0, 11.0, 6)},
              (Wall((3.6, 0), (3.6, 6), (_door(3.0),)), Wall((7.0, 0), (7.0, 6), (_door(1.6), _door(4.6))))),
    FloorPlan(1, (10.0, 7.5),
              {"kitchen": Rect(0, 4.0, 4.5, 7.5), "dining": Rect(0, 0, 4.5, 4.0), "living": Rect(4.5, 0, 10.0, 7.5)},
              (Wall((0, 4.0), (4.5, 4.0), (_door(2.1),)), Wall((4.5, 0), (4.5, 7.5), (_door(1.8), _door(5.8))))),
    FloorPlan(2, (9.5, 8.0),
              {"living": Rect(0, 4.2, 9.5, 8.0), "kitchen": Rect(0, 0, 4.5, 4.2), "dining": Rect(4.5, 0, 9.5, 4.2)},
              (Wall((0, 4.2), (9.5, 4.2), (_door(2.4), _door(7.1))), Wall((4.5, 0), (4.5, 4.2), (_door(2.0),)))),
    FloorPlan(3, (12.0, 6.5),
              {"living": Rect(0, 0, 4.8, 6.5), "dining": Rect(4.8, 0, 8.2, 6.5), "kitchen": Rect(8.2, 0, 12.0, 6.5)},
              (Wall((4.8, 0), (4.8, 6.5), (_door(4.4),)), Wall((8.2, 0), (8.2, 6.5), (_door(2.1),)))),
    FloorPlan(4, (10.0, 8.5),
              {"dining": Rect(0, 0, 4.2, 8.5), "kitchen": Rect(4.2, 0, 10.0, 3.8), "living": Rect(4.2, 3.8, 10.0, 8.5)},
              (Wall((4.2, 0), (4.2, 8.5), (_door(1.9), _door(6.1))), Wall((4.2, 3.8), (10.0, 3.8), (_door(7.1),)))),
)


def floor_plan(macro: int) -> FloorPlan:
    if not 0 <= macro < N_MACRO:
        raise LayoutError(f"macro layout must be in 0..{N_MACRO - 1}, got {macro!r}")
    return PLANS[macro]
