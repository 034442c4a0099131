"""Scripted look-around: build the map from the Fetch's head camera in each room, compare its
floor projection with the true floor grid.

1. For each layout (floor plan, furniture variation; the five plans in turn) an episode of that
   layout is reset (the TidyHouse environment; objects on the furniture stay in the scene).
2. In each room the base is placed (teleported) at `--stands` traversable points along the room's
   long axis, nearest to the axis, and turned through `--turns` headings; at each heading the head
   camera's RGB-D frame (128 x 128) becomes world points; points inside the bounding sphere (plus
   `--robot-margin`) of any of the robot's own geoms are left out (the map's exclude predicate);
   the map level (models.vbgs.declare_map) absorbs the frame (one CAVI pass): tasks.look_around.
3. The map's floor grid (0.05 m cells, obstacles 0.05 to 1.5 m high, 2-sigma ellipsoids, components
   with at least `--min-count` points) on the cells of the true floor grid (the privileged grid of
   walls, furniture and articulated parts; its band is 0.02 to 1.5 m): IoU of occupied cells over
   the apartment's floor (cells whose centres lie inside the floor plan's outer rectangle, i.e.
   up to the outer walls' centre lines: the outer half of an outer wall is never in view), and,
   for reference, over the whole grid (`iou_grid`).
Prints one JSON line per layout and a summary line {"layouts", "iou_mean", "iou_worst", ...}.

    python examples/vbgs_survey.py [--layouts 20] [--components 4000] [--stands 3] [--turns 12] [--sigma 0.05] [--min-count 20]
"""
from __future__ import annotations

import argparse
import json
import time

import robots  # noqa: F401  (chooses the GL backend before mujoco is imported)
import numpy as np

from models.occupancy import OccupancyGrid
from tasks.apartment.plans import N_MICRO
from tasks.context import layout_context
from tasks.env import TidyHouseEnv
from tasks.episode_spec import SPLITS, layout_of
from tasks.look_around import LookAround, floor_mask, iou


def layout_episodes(count: int) -> list[tuple[str, int]]:
    """(split, index) of episodes of `count` distinct layouts, spread over the five floor plans:
    micro variations 0, 1, 2, ... of each plan in turn."""
    slots = [(split, plan) for split, plans in SPLITS.items() for plan in range(len(plans))]
    chosen = []
    for micro in range(N_MICRO):
        for split, plan in slots:
            if len(chosen) == count:
                return chosen
            chosen.append((split, plan * N_MICRO + micro))
    return chosen


def survey_layout(split: str, index: int, script: LookAround, min_count: float) -> dict:
    env = TidyHouseEnv(split, index)
    env.reset(seed=script.seed)
    context = layout_context(*layout_of(split, index))
    truth: OccupancyGrid = env.privileged.floor_grid()
    start = time.perf_counter()
    handles = script.run(env, context)
    elapsed = time.perf_counter() - start
    frames = len(script.path) * script.turns
    env.close()
    grid = handles.floor(truth.origin, truth.shape, truth.resolution, band=(0.05, 1.5), min_count=min_count)
    floor = floor_mask(truth, context.layout.plan.size)
    return {"split": split, "index": index, "layout": list(layout_of(split, index)), "frames": frames,
            "components_in_use": int(handles.mixture.in_use.sum()),
            "iou": iou(grid.occupied & floor, truth.occupied & floor), "iou_grid": iou(grid.occupied, truth.occupied),
            "occupied_true": int(truth.occupied.sum()), "occupied_map": int(grid.occupied.sum()),
            "look_around_s": round(elapsed, 2)}


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--layouts", type=int, default=20)
    parser.add_argument("--components", type=int, default=4000)
    parser.add_argument("--stands", type=int, default=3)
    parser.add_argument("--turns", type=int, default=12)
    parser.add_argument("--robot-margin", type=float, default=0.05)
    parser.add_argument("--min-count", type=float, default=20.0)
    parser.add_argument("--sigma", type=float, default=0.05)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    rows = []
    for split, index in layout_episodes(args.layouts):
        script = LookAround(args.stands, args.turns, args.components, args.sigma, args.robot_margin, args.seed)
        row = survey_layout(split, index, script, args.min_count)
        rows.append(row)
        print(json.dumps(row), flush=True)
    ious = np.array([row["iou"] for row in rows])
    summary = {"layouts": len(rows), "iou_mean": float(ious.mean()), "iou_worst": float(ious.min()),
               "iou_grid_mean": float(np.mean([row["iou_grid"] for row in rows])),
               "iou_at_least_0.8": int((ious >= 0.8).sum()), "components": args.components,
               "sigma": args.sigma, "min_count": args.min_count}
    print(json.dumps(summary))
    return summary


if __name__ == "__main__":
    main()
