"""A top-down picture of an episode: walls, furniture (drawers and the fridge door in their initial
state), the objects, each target's start and goal, and the robot's start pose.

Drawn with matplotlib's object API (no pyplot, no display needed). Geometry comes from the
compiled empty apartment (tasks.context), so the picture shows exactly what is simulated.
"""
from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, FancyArrowPatch, Polygon, Rectangle

from tasks.context import LayoutContext, layout_context
from tasks.episode_spec import Episode
from tasks.floor_grid import footprint_polygon, obstacle_geoms
from tasks.ycb import kind

ROOM_FILL = {"kitchen": "#f4ecd8", "dining": "#e6efe0", "living": "#e3e9f3"}
FURNITURE_FILL = {"wall": "#3b3b3b", "counter": "#8d8d94", "drawer": "#c9b48f", "fridge": "#b5d3e6",
                  "table": "#c89b6a", "tv_stand": "#7a5a3c", "sofa": "#5d7fa3", "chair": "#a0744a"}
TARGET_COLOURS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e")
ROBOT_COLOUR = "#111111"
ROBOT_FILL = "#ffd54f"


def _furniture_of(model: mujoco.MjModel, geom: int) -> tuple[str, str]:
    """(category for the colour, top-level body name for the label) of an obstacle geom."""
    body = int(model.geom_bodyid[geom])
    if body == 0:
        return "wall", "wall"
    name = model.body(body).name
    while model.body_parentid[body] != 0:
        body = int(model.body_parentid[body])
    top = model.body(body).name
    if name.startswith("drawer_"):
        return "drawer", top
    category = "table" if top.startswith("table") else top
    return (category if category in FURNITURE_FILL else "counter"), top


def _draw_structure(ax, context: LayoutContext) -> None:
    model, data = context.model, context.data
    for room_name, room in context.layout.plan.rooms.items():
        ax.add_patch(Rectangle((room.x0, room.y0), room.x1 - room.x0, room.y1 - room.y0,
                               facecolor=ROOM_FILL[room_name], edgecolor="none", zorder=0))
        ax.text(room.x0 + 0.15, room.y1 - 0.2, room_name, fontsize=9, color="#777777", va="top", zorder=1,
                style="italic")
    boxes: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    geoms = obstacle_geoms(model)
    tops = [footprint_polygon(model, data, int(g))[1][1] for g in geoms]
    for g, top in sorted(zip(geoms, tops), key=lambda pair: pair[1]):       # higher parts drawn on top
        hull, _ = footprint_polygon(model, data, int(g))
        if len(hull) < 3:
            continue
        category, owner = _furniture_of(model, g)
        ax.add_patch(Polygon(hull, closed=True, facecolor=FURNITURE_FILL[category], edgecolor="#222222",
                             linewidth=0.3, zorder=2 + min(top, 2.0)))
        if category != "wall":
            low, high = boxes.get(owner, (hull.min(axis=0), hull.max(axis=0)))
            boxes[owner] = (np.minimum(low, hull.min(axis=0)), np.maximum(high, hull.max(axis=0)))
    _outline_drawers(ax, model, data, geoms)
    plan_height = context.layout.plan.size[1]
    for owner, (low, high) in boxes.items():
        above = high[1] + 0.14 < plan_height - 0.1
        ax.text((low[0] + high[0]) / 2, high[1] + 0.06 if above else low[1] - 0.06, owner.replace("_", " "),
                fontsize=7, ha="center", va="bottom" if above else "top", zorder=13,
                bbox={"boxstyle": "round,pad=0.15", "facecolor": "white", "alpha": 0.8, "edgecolor": "none"})


def _outline_drawers(ax, model: mujoco.MjModel, data: mujoco.MjData, geoms: np.ndarray) -> None:
    """Dashed outlines of the drawers (hidden under the counter top) with their numbers."""
    for body in range(model.nbody):
        name = model.body(body).name
        if not name.startswith("drawer_"):
            continue
        points = np.vstack([footprint_polygon(model, data, int(g))[0] for g in geoms if model.geom_bodyid[g] == body])
        low, high = points.min(axis=0), points.max(axis=0)
        ax.add_patch(Rectangle(low, *(high - low), facecolor="none", edgecolor="#6b4f1d", linewidth=0.8,
                               linestyle="--", zorder=5))
        ax.text(*(low + high) / 2, name.split("_")[1], fontsize=6, color="#6b4f1d", ha="center", va="center",
                zorder=5.5)


def _draw_objects(ax, episode: Episode) -> None:
    targets = {t.object for t in episode.targets}
    for spec in episode.objects:
        if spec.name in targets:
            continue
        ax.add_patch(Circle(spec.pos[:2], max(kind(spec.kind).radius, 0.03), facecolor="#bbbbbb",
                            edgecolor="#555555", linewidth=0.5, zorder=7))
    for k, target in enumerate(episode.targets):
        colour = TARGET_COLOURS[k % len(TARGET_COLOURS)]
        start, goal = np.array(target.start[:2]), np.array(target.goal[:2])
        ax.add_patch(FancyArrowPatch(start, goal, arrowstyle="-|>", mutation_scale=12, color=colour,
                                     linewidth=1.4, linestyle="--", zorder=8, shrinkA=6, shrinkB=6))
        ax.add_patch(Circle(start, 0.11, facecolor=colour, edgecolor="white", linewidth=1.0, zorder=9))
        ax.text(*start, str(k + 1), color="white", fontsize=7, ha="center", va="center", weight="bold", zorder=10)
        ax.plot(*goal, marker="*", markersize=15, color=colour, markeredgecolor="white", zorder=9)
        ax.text(goal[0], goal[1] - 0.01, str(k + 1), color="white", fontsize=6, ha="center", va="center",
                weight="bold", zorder=10)


def _draw_robot(ax, pose: tuple[float, float, float], radius: float) -> None:
    x, y, yaw = pose
    ax.add_patch(Circle((x, y), radius, facecolor=ROBOT_FILL, edgecolor=ROBOT_COLOUR, linewidth=1.5, zorder=11))
    ax.add_patch(FancyArrowPatch((x, y), (x + 0.45 * np.cos(yaw), y + 0.45 * np.sin(yaw)), arrowstyle="-|>",
                                 mutation_scale=12, color=ROBOT_COLOUR, linewidth=1.5, zorder=12))
    ax.text(x, y - radius - 0.12, "robot", fontsize=8, ha="center", va="top", weight="bold", zorder=12)


def _legend_lines(episode: Episode) -> list[str]:
    lines = []
    for k, target in enumerate(episode.targets):
        lines.append(f"{k + 1}: {episode.object(target.object).kind}  "
                     f"{target.start_receptacle} -> {target.goal_receptacle}")
    return lines


def draw_episode(episode: Episode, robot_pose: tuple[float, float, float], out: Path,
                 robot_radius: float = 0.30, dpi: int = 110) -> Path:
    """Write the top-down map of `episode` with the robot at `robot_pose` (x, y, yaw) to `out`
    (any format matplotlib writes, e.g. .png). Returns the path."""
    context = layout_context(episode.macro, episode.micro, episode.articulation)
    width, height = context.layout.plan.size
    scale, left, right, top, bottom = 0.9, 0.5, 0.3, 0.45, 1.1           # inches
    fig_w, fig_h = left + right + (width + 0.6) * scale, top + bottom + (height + 0.6) * scale
    fig = Figure(figsize=(fig_w, fig_h))
    FigureCanvasAgg(fig)
    ax = fig.add_axes((left / fig_w, bottom / fig_h, 1 - (left + right) / fig_w, 1 - (top + bottom) / fig_h))
    _draw_structure(ax, context)
    _draw_objects(ax, episode)
    _draw_robot(ax, robot_pose, robot_radius)
    ax.set_xlim(-0.3, width + 0.3)
    ax.set_ylim(-0.3, height + 0.3)
    ax.set_aspect("equal")
    ax.tick_params(labelsize=7)
    ax.set_title(f"{episode.task} - {episode.split} #{episode.index} - floor plan {episode.macro}, "
                 f"variation {episode.micro} - {len(episode.objects)} objects", fontsize=10)
    handles = [Line2D([], [], marker="o", linestyle="", color="#555555", markerfacecolor="#bbbbbb", label="other object"),
               Line2D([], [], marker="o", linestyle="", color=TARGET_COLOURS[0], label="target start (n)"),
               Line2D([], [], marker="*", linestyle="", markersize=11, color=TARGET_COLOURS[0], label="target goal (n)"),
               Line2D([], [], marker="o", linestyle="", markersize=10, color=ROBOT_COLOUR, markerfacecolor=ROBOT_FILL,
                      label="robot start, heading")]
    handles.append(Rectangle((0, 0), 1, 1, facecolor="none", edgecolor="#6b4f1d", linestyle="--",
                             label="drawer n (under the counter top)"))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.0, -0.35 / (height + 0.6)), fontsize=7, ncol=2,
              frameon=False)
    fig.text(0.5, (bottom - 0.25) / fig_h, "\n".join(_legend_lines(episode)), fontsize=7, va="top", family="monospace")
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    return out
