"""`aif map`: the scripted look-around draws its panels, and its IoU is the one of the map's
floor grid (recomputed here from a second run of the same script)."""
from __future__ import annotations

import re

import numpy as np
from matplotlib.image import imread

from tasks.cli import main
from tasks.context import layout_context
from tasks.env import TidyHouseEnv
from tasks.episode_spec import layout_of
from tasks.look_around import LookAround, floor_mask, iou


def test_map_command_draws_panels_and_reports_the_floor_iou(tmp_path, capsys):
    out = tmp_path / "map.png"
    argv = ["map", "--task", "TidyHouse", "--split", "val", "--index", "1", "--out", str(out),
            "--panels", "2", "--stands", "1", "--turns", "2", "--components", "1500"]
    assert main(argv) == 0
    line = capsys.readouterr().out.strip().splitlines()[-1]
    assert str(out) in line and "2 panels over 6 frames" in line
    image = imread(out)
    assert image.shape[0] > 1.3 * image.shape[1]                       # three panels stacked
    reported = float(re.search(r"final floor IoU ([0-9.]+)", line).group(1))
    env = TidyHouseEnv("val", 1)
    env.reset(seed=0)
    context = layout_context(*layout_of("val", 1))
    truth = env.privileged.floor_grid()
    handles = LookAround(stands=1, turns=2, components=1500).run(env, context)
    env.close()
    grid = handles.floor(truth.origin, truth.shape, truth.resolution, min_count=20)
    floor = floor_mask(truth, context.layout.plan.size)
    assert reported == round(iou(grid.occupied & floor, truth.occupied & floor), 3)
    assert 0.0 < reported < 1.0


def test_iou_and_floor_mask():
    a = np.array([[True, False], [True, True]])
    b = np.array([[True, True], [False, True]])
    assert iou(a, b) == 2 / 4
    assert iou(np.zeros((2, 2), bool), np.zeros((2, 2), bool)) == 1.0
