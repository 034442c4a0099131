"""The kitchen counter: two counter tops beside a sink basin and a row of prismatic drawers."""
from __future__ import annotations

from dataclasses import dataclass

import mujoco

from tasks.furniture.parts import (Articulation, FurnitureError, Receptacle, box_between, handle,
                                   receptacle_site)
from tasks.collision_groups import ARTICULATED

DEPTH = 0.62
HEIGHT = 0.90
TOP_THICKNESS = 0.04
BAND_LOW, BAND_HIGH = 0.64, 0.86          # the drawer row sits between these heights
SINK_WIDTH = 0.60
DRAWER_TRAVEL = 0.50
DRAWER_DEPTH = 0.50
DRAWER_FLOOR = 0.66                       # top of a drawer's bottom panel
MIN_CAVITY = 0.40


@dataclass(frozen=True)
class CounterSpec:
    """length (m) along x; sink_at: sink centre as a fraction of the length in (0, 1);
    drawers_left / drawers_right: drawers under the left / right counter top."""

    length: float
    sink_at: float
    drawers_left: int
    drawers_right: int

    def __post_init__(self) -> None:
        for side, count, span in (("left", self.drawers_left, self.left_span), ("right", self.drawers_right, self.right_span)):
            if count < 0 or (count and (span[1] - span[0]) / count < MIN_CAVITY):
                raise FurnitureError(f"counter: {count} drawers do not fit under the {side} top {span}")
        if self.drawers_left + self.drawers_right < 3:
            raise FurnitureError("counter: needs at least 3 drawers")

    @property
    def sink_x(self) -> float:
        return -self.length / 2 + self.sink_at * self.length

    @property
    def left_span(self) -> tuple[float, float]:
        return (-self.length / 2, self.sink_x - SINK_WIDTH / 2)

    @property
    def right_span(self) -> tuple[float, float]:
        return (self.sink_x + SINK_WIDTH / 2, self.length / 2)


def _add_drawer(counter: mujoco.MjsBody, name: str, x_low: float, x_high: float) -> tuple[Articulation, Receptacle]:
    """A drawer filling the cavity between two dividers at x_low .. x_high (counter frame)."""
    front = DEPTH / 2
    width = x_high - x_low - 0.01                    # a 5 mm gap each side
    body = counter.add_body(name=name, pos=[(x_low + x_high) / 2, 0.0, 0.0])
    body.add_joint(name=f"{name}_slide", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 1, 0],
                   range=[0.0, DRAWER_TRAVEL], damping=8.0, frictionloss=1.5, armature=0.5)
    w = width / 2
    back = front - 0.02 - DRAWER_DEPTH
    parts = [((-(x_high - x_low) / 2 + 0.003, front - 0.02, BAND_LOW + 0.005), ((x_high - x_low) / 2 - 0.003, front, BAND_HIGH - 0.005)),
             ((-w, back, DRAWER_FLOOR - 0.012), (w, front - 0.02, DRAWER_FLOOR)),          # bottom
             ((-w, back, DRAWER_FLOOR), (-w + 0.012, front - 0.02, 0.80)),                  # left wall
             ((w - 0.012, back, DRAWER_FLOOR), (w, front - 0.02, 0.80)),                    # right wall
             ((-w, back, DRAWER_FLOOR), (w, back + 0.012, 0.80))]                           # back wall
    for low, high in parts:
        geom = box_between(body, low, high, "drawer", ARTICULATED)
        geom.density = 300.0
    handle(body, (0.0, front + 0.04, (BAND_LOW + BAND_HIGH) / 2), vertical=False)
    receptacle = Receptacle(name=f"{name}_inside", kind="drawer", furniture=name)
    receptacle_site(body, receptacle.name, (0.0, (back + front - 0.008) / 2),
                    (w - 0.02, (front - 0.02 - back) / 2 - 0.02), DRAWER_FLOOR, BAND_HIGH - DRAWER_FLOOR - 0.02)
    return Articulation(body=name, joint=f"{name}_slide", kind="drawer", open_at=0.4, closed_at=0.1,
                        upper=DRAWER_TRAVEL), receptacle


def _drawer_row(counter: mujoco.MjsBody, span: tuple[float, float], count: int, first_index: int):
    """Dividers and drawers under one counter top; a solid block where there are none."""
    low, high = span
    if count == 0:
        box_between(counter, (low, -DEPTH / 2, BAND_LOW), (high, DEPTH / 2, BAND_HIGH), "cabinet")
        return [], []
    edges = [low + (high - low) * k / count for k in range(count + 1)]
    for edge in edges:                                                    # dividers and end panels
        box_between(counter, (edge - 0.01, -DEPTH / 2, BAND_LOW), (edge + 0.01, DEPTH / 2, BAND_HIGH), "cabinet")
    articulations, receptacles = [], []
    for k in range(count):
        art, rec = _add_drawer(counter, f"drawer_{first_index + k}", edges[k] + 0.01, edges[k + 1] - 0.01)
        articulations.append(art)
        receptacles.append(rec)
    return articulations, receptacles


def add_counter(parent: mujoco.MjsBody, spec: CounterSpec, pos: tuple[float, float], yaw_quat: list[float]):
    """Build the counter under `parent`; returns (articulations, receptacles, body name)."""
    body = parent.add_body(name="counter", pos=[pos[0], pos[1], 0.0], quat=yaw_quat)
    half_d, length = DEPTH / 2, spec.length
    box_between(body, (-length / 2, -half_d, 0.0), (length / 2, half_d, BAND_LOW), "cabinet")          # lower cabinets
    box_between(body, (-length / 2, -half_d, BAND_LOW), (length / 2, -half_d + 0.02, BAND_HIGH), "cabinet")  # back panel
    sink_low, sink_high = spec.sink_x - SINK_WIDTH / 2, spec.sink_x + SINK_WIDTH / 2
    for low, high in (spec.left_span, spec.right_span):
        box_between(body, (low, -half_d, BAND_HIGH), (high, half_d, HEIGHT), "counter_top")
    # The sink: a basin open at the top, its rim flush with the counter tops.
    box_between(body, (sink_low, -half_d, BAND_LOW), (sink_high, half_d, 0.72), "sink")
    box_between(body, (sink_low, half_d - 0.08, 0.72), (sink_high, half_d, HEIGHT), "counter_top")
    box_between(body, (sink_low, -half_d, 0.72), (sink_high, -half_d + 0.1, HEIGHT), "counter_top")
    box_between(body, (sink_low, -half_d + 0.1, 0.72), (sink_low + 0.04, half_d - 0.08, HEIGHT), "sink")
    box_between(body, (sink_high - 0.04, -half_d + 0.1, 0.72), (sink_high, half_d - 0.08, HEIGHT), "sink")
    box_between(body, (spec.sink_x - 0.015, -half_d + 0.02, HEIGHT), (spec.sink_x + 0.015, -half_d + 0.06, 1.15), "metal")
    left_arts, left_recs = _drawer_row(body, spec.left_span, spec.drawers_left, 0)
    right_arts, right_recs = _drawer_row(body, spec.right_span, spec.drawers_right, spec.drawers_left)
    receptacles = list(left_recs + right_recs)
    for side, (low, high) in (("left", spec.left_span), ("right", spec.right_span)):
        rec = Receptacle(name=f"counter_{side}", kind="open", furniture="counter")
        receptacle_site(body, rec.name, ((low + high) / 2, 0.0), ((high - low) / 2 - 0.05, half_d - 0.05), HEIGHT, 0.6)
        receptacles.append(rec)
    return left_arts + right_arts, receptacles, "counter"
