"""`aif scene`: writes a readable PNG of an episode, with one colour per target and the robot; its labels
(numbered start circles and goal stars, drawer and furniture names) do not overlap, a marker moved
aside leads to its true position, the axes are in metres, and two runs write the same bytes."""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest
from conftest import TASK_NAMES
from matplotlib.colors import to_rgb
from matplotlib.image import imread

from tasks.cli import main
from tasks.context import layout_context
from tasks.episode_generation import make_episode, robot_start
from tasks.map_labels import StarBox
from tasks.render_map import ROBOT_FILL, TARGET_COLOURS, episode_figure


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


# --- readability: labels that do not overlap, markers near their true positions, metre axes ------

# Crowded episodes: several targets on one counter or shelf (PrepareGroceries val 0: two starts and a goal within
# 0.25 m), two goals on one chair (TidyHouse val 3), a floor plan whose counter faces +y (test 0).
CROWDED = (("TidyHouse", "val", 3), ("PrepareGroceries", "val", 0), ("SetTable", "val", 0),
           ("PrepareGroceries", "test", 0))


@lru_cache(maxsize=8)
def _drawn_figure(task, split, index):
    """(episode, drawn figure, renderer); shared by the tests, which only read the figure."""
    episode = make_episode(task, split, index)
    fig = episode_figure(episode, robot_start(episode, 0))
    fig.canvas.draw()                                       # a real draw: bbox patches at final size
    return episode, fig, fig.canvas.get_renderer()


def _box(text, renderer):
    """Matplotlib's own display extent of a text and its drawn bbox patch."""
    boxes = [text.get_window_extent(renderer)]
    if text.get_bbox_patch() is not None:
        boxes.append(text.get_bbox_patch().get_window_extent(renderer))
    return np.array([[min(b.x0 for b in boxes), min(b.y0 for b in boxes)],
                     [max(b.x1 for b in boxes), max(b.y1 for b in boxes)]])


def _overlap(a, b):
    """Area shared by two (2, 2) boxes [[x0, y0], [x1, y1]]."""
    width = min(a[1, 0], b[1, 0]) - max(a[0, 0], b[0, 0])
    height = min(a[1, 1], b[1, 1]) - max(a[0, 1], b[0, 1])
    return max(0.0, width) * max(0.0, height)


def _markers(ax, episode):
    """(k, end, text) of every target marker: its number in a box filled with the target's colour,
    a star for the goal, a circle for the start."""
    found = []
    for text in ax.texts:
        patch = text.get_bbox_patch()
        for k in range(len(episode.targets)):
            if patch is not None and np.allclose(patch.get_facecolor()[:3], to_rgb(TARGET_COLOURS[k])) \
                    and text.get_text() == str(k + 1):
                found.append((k, "goal" if isinstance(patch.get_boxstyle(), StarBox) else "start", text))
    return found


@pytest.mark.parametrize("case", CROWDED, ids=lambda c: f"{c[0]}-{c[1]}{c[2]}")
def test_no_two_labels_overlap_and_all_lie_inside_the_map(case):
    episode, fig, renderer = _drawn_figure(*case)
    ax = fig.axes[0]
    boxes = [(text.get_text(), _box(text, renderer)) for text in ax.texts if text.get_text()]
    assert len(boxes) >= 2 * len(episode.targets) + 5                   # markers, rooms, furniture, robot
    frame = ax.bbox
    for name, box in boxes:
        assert frame.x0 <= box[0, 0] and box[1, 0] <= frame.x1 and frame.y0 <= box[0, 1] and box[1, 1] <= frame.y1, name
    for i, (name_i, box_i) in enumerate(boxes):
        for name_j, box_j in boxes[i + 1:]:
            assert _overlap(box_i, box_j) == 0.0, (case, name_i, name_j)
    # Below the map: the marker key and the target list side by side, apart.
    key = fig.axes[0].get_legend().get_window_extent(renderer).get_points()
    for text in fig.texts:
        assert _overlap(key, _box(text, renderer)) == 0.0


@pytest.mark.parametrize("case", CROWDED, ids=lambda c: f"{c[0]}-{c[1]}{c[2]}")
def test_each_target_has_a_start_circle_and_goal_star_on_or_led_to_its_true_position(case):
    episode, fig, renderer = _drawn_figure(*case)
    ax = fig.axes[0]
    markers = _markers(ax, episode)
    assert sorted((k, end) for k, end, _ in markers) == [(k, end) for k in range(len(episode.targets))
                                                        for end in ("goal", "start")]
    points_per_pixel = 72.0 / fig.dpi
    moved = 0
    for k, end, text in markers:
        centre = _box(text, renderer).mean(axis=0)
        truth = ax.transData.transform(np.array(getattr(episode.targets[k], end)[:2]))
        distance_pt = np.linalg.norm(truth - centre) * points_per_pixel
        assert distance_pt <= 60.0, (k, distance_pt)                   # near enough to read as its own
        if distance_pt > 2.0:                                           # moved aside: a leader line to the truth
            moved += 1
            ends = [ax.transData.transform(np.column_stack(line.get_data()))[0] for line in ax.lines
                    if np.allclose(to_rgb(line.get_color()), to_rgb(TARGET_COLOURS[k]))]
            assert any(np.linalg.norm(end - truth) < 1.0 for end in ends), k
        assert text.get_fontsize() >= 9 and text.get_weight() == "bold"
    if case[:2] == ("PrepareGroceries", "val"):
        assert moved >= 1                                               # two starts and a goal within 0.25 m


def _luminance(rgb):
    """WCAG 2 relative luminance of rgb in [0, 1] (..., 3)."""
    rgb = np.asarray(rgb, dtype=float)
    linear = np.where(rgb <= 0.03928, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
    return linear @ np.array([0.2126, 0.7152, 0.0722])


def _contrast(a, b):
    """WCAG 2 contrast ratio (1 .. 21) of two colours, or of arrays of them."""
    la, lb = _luminance(a), _luminance(b)
    return (np.maximum(la, lb) + 0.05) / (np.minimum(la, lb) + 0.05)


def test_numbers_and_drawer_names_are_large_and_contrasted():
    episode, fig, renderer = _drawn_figure("PrepareGroceries", "val", 0)
    ax = fig.axes[0]
    image = np.asarray(fig.canvas.buffer_rgba())[..., :3] / 255.0
    for k, end, text in _markers(ax, episode):
        # The rendered digit: white strokes with a dark outline (WCAG contrast >= 4.5 to white),
        # whatever the marker's own colour (white on orange alone is only about 2.9).
        box = text.get_window_extent(renderer)
        rows = slice(image.shape[0] - int(np.ceil(box.y1)), image.shape[0] - int(box.y0))
        patch = image[rows, int(box.x0):int(np.ceil(box.x1))].reshape(-1, 3)
        white = (patch.min(axis=1) > 0.95).mean()
        dark = (_contrast(patch, np.ones(3)) >= 4.5).mean()
        assert white > 0.08 and dark > 0.15, (k, end, white, dark)
    context = layout_context(episode.macro, episode.micro, episode.articulation)
    drawers = [a.body for a in context.apartment.articulations if a.kind == "drawer"]
    labels = {t.get_text(): t for t in ax.texts}
    for drawer in drawers:
        text = labels[drawer.replace("_", " ")]
        assert text.get_fontsize() >= 7
        assert _contrast(to_rgb(text.get_color()), text.get_bbox_patch().get_facecolor()[:3]) >= 4.5


def test_axes_are_in_metres_with_a_tick_every_metre():
    episode, fig, _ = _drawn_figure("TidyHouse", "val", 3)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "x (m)" and ax.get_ylabel() == "y (m)"
    width, height = layout_context(episode.macro, episode.micro, episode.articulation).layout.plan.size
    for ticks, size in ((ax.get_xticks(), width), (ax.get_yticks(), height)):
        inside = ticks[(ticks >= 0) & (ticks <= size)]
        np.testing.assert_allclose(inside, np.arange(0.0, np.floor(size) + 1.0))
    assert ax.get_aspect() == 1.0                                       # a metre is as long in x as in y


@pytest.mark.parametrize("suffix", [".png", ".svg", ".pdf"])
def test_two_runs_write_identical_bytes(tmp_path, suffix):
    paths = [tmp_path / f"run{k}{suffix}" for k in range(2)]
    for path in paths:
        assert main(["scene", "--task", "PrepareGroceries", "--split", "val", "--index", "0", "--out", str(path)]) == 0
    assert paths[0].read_bytes() == paths[1].read_bytes()
