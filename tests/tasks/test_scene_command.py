"""`aif scene`: writes a readable PNG of an episode, with one colour per target and the robot."""
from __future__ import annotations

import numpy as np
import pytest
from conftest import TASK_NAMES
from matplotlib.colors import to_rgb
from matplotlib.image import imread

from tasks.cli import main
from tasks.episode_generation import make_episode
from tasks.render_map import ROBOT_FILL, TARGET_COLOURS


def _pixels_of(image: np.ndarray, colour: str) -> int:
    return int((np.abs(image[..., :3] - np.array(to_rgb(colour))).max(axis=-1) < 0.02).sum())


@pytest.mark.parametrize("task", TASK_NAMES)
def test_scene_png_shows_every_target_and_the_robot(tmp_path, task, capsys):
    out = tmp_path / f"{task}.png"
    assert main(["scene", "--task", task, "--split", "val", "--index", "2", "--out", str(out)]) == 0
    assert str(out) in capsys.readouterr().out
    image = imread(out)
    assert image.shape[0] > 400 and image.shape[1] > 600
    targets = len(make_episode(task, "val", 2).targets)
    for k, colour in enumerate(TARGET_COLOURS):
        assert (_pixels_of(image, colour) > 50) == (k < targets), (task, k)
    assert _pixels_of(image, ROBOT_FILL) > 500


def test_scene_command_reports_a_bad_task(tmp_path, capsys):
    assert main(["scene", "--task", "Cook", "--out", str(tmp_path / "x.png")]) == 2
    assert "unknown task 'Cook'" in capsys.readouterr().err
    assert not (tmp_path / "x.png").exists()
