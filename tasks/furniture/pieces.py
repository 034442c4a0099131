"""Furniture pieces as small frozen specs with one interface: footprint size and `build`.

`build(parent, name, pos, quat)` adds the piece under `parent` and returns its articulations and
receptacles. A layout holds pieces by composition; it never switches on a piece's type.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco

from tasks.furniture import counter, fridge, simple
from tasks.furniture.parts import Articulation, FurnitureError, Receptacle

Built = tuple[list[Articulation], list[Receptacle]]


@dataclass(frozen=True)
class Counter:
    layout: counter.CounterSpec

    @property
    def size(self) -> tuple[float, float]:
        return (self.layout.length, counter.DEPTH)

    def build(self, parent: mujoco.MjsBody, name: str, pos, quat) -> Built:
        if name != "counter":
            raise FurnitureError(f"the kitchen counter must be named 'counter', got {name!r}")
        arts, recs, _ = counter.add_counter(parent, self.layout, pos, quat)
        return arts, recs


@dataclass(frozen=True)
class Fridge:
    hinge_side: int

    @property
    def size(self) -> tuple[float, float]:
        return (fridge.WIDTH, fridge.DEPTH)

    def build(self, parent: mujoco.MjsBody, name: str, pos, quat) -> Built:
        if name != "fridge":
            raise FurnitureError(f"the fridge must be named 'fridge', got {name!r}")
        arts, recs, _ = fridge.add_fridge(parent, pos, quat, self.hinge_side)
        return arts, recs


@dataclass(frozen=True)
class Table:
    width: float
    depth: float

    @property
    def size(self) -> tuple[float, float]:
        return (self.width, self.depth)

    def build(self, parent, name, pos, quat) -> Built:
        recs, _ = simple.add_table(parent, name, self.width, self.depth, pos, quat)
        return [], recs


@dataclass(frozen=True)
class TvStand:
    width: float

    @property
    def size(self) -> tuple[float, float]:
        return (self.width, 0.46)

    def build(self, parent, name, pos, quat) -> Built:
        recs, _ = simple.add_tv_stand(parent, self.width, pos, quat)
        return [], recs


@dataclass(frozen=True)
class Sofa:
    width: float

    @property
    def size(self) -> tuple[float, float]:
        return (self.width, 0.90)

    def build(self, parent, name, pos, quat) -> Built:
        recs, _ = simple.add_sofa(parent, self.width, pos, quat)
        return [], recs


@dataclass(frozen=True)
class Chair:
    @property
    def size(self) -> tuple[float, float]:
        return (0.48, 0.48)

    def build(self, parent, name, pos, quat) -> Built:
        recs, _ = simple.add_chair(parent, pos, quat)
        return [], recs


Piece = Counter | Fridge | Table | TvStand | Sofa | Chair
