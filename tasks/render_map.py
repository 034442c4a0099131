"""A top-down picture of an episode: walls, furniture (drawers and the fridge door in their initial
state), the objects, each target's start and goal, and the robot's start pose; axes in metres.

Drawn with matplotlib's object API (no pyplot, no display needed). Geometry comes from the
compiled empty apartment (tasks.context), so the picture shows exactly what is simulated. Numbers
and names are labels with opaque boxes placed by tasks.map_labels, so no two overlap: a target
marker that would cover another moves aside on a leader line to a dot at its true position.
The written file is the same on every run (no timestamps, fixed SVG ids).
"""
from __future__ import annotations

from pathlib import Path

import matplotlib
import mujoco
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, FancyArrowPatch, Polygon, Rectangle
from matplotlib.patheffects import withStroke
from matplotlib.text import Text
from matplotlib.ticker import MultipleLocator

from tasks.context import LayoutContext, layout_context
from tasks.episode_spec import Episode
from tasks.floor_grid import footprint_polygon, obstacle_geoms
from tasks.map_labels import LabelPlacer, StarBox
from tasks.ycb import kind

ROOM_FILL = {"kitchen": "#f4ecd8", "dining": "#e6efe0", "living": "#e3e9f3"}
FURNITURE_FILL = {"wall": "#3b3b3b", "counter": "#8d8d94", "drawer": "#c9b48f", "fridge": "#b5d3e6",
                  "table": "#c89b6a", "tv_stand": "#7a5a3c", "sofa": "#5d7fa3", "chair": "#a0744a"}
TARGET_COLOURS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e")
ROBOT_COLOUR = "#111111"
ROBOT_FILL = "#ffd54f"
DRAWER_COLOUR = "#6b4f1d"
MARKER_FONT_PT = 9
ANCHOR_PT = 3.0                     # half-width of the reserved square around a target's true position
WHITE_BOX = {"boxstyle": "round,pad=0.2", "facecolor": "white", "alpha": 0.9, "edgecolor": "none"}
# Formats whose writers stamp a date or random ids unless told not to.
FIXED_METADATA = {".pdf": {"CreationDate": None, "ModDate": None}, ".svg": {"Date": None}}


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


def _draw_structure(ax, context: LayoutContext) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Rooms and furniture footprints (higher parts on top). Returns each piece's (low, high) corners."""
    model, data = context.model, context.data
    for room_name, room in context.layout.plan.rooms.items():
        ax.add_patch(Rectangle((room.x0, room.y0), room.x1 - room.x0, room.y1 - room.y0,
                               facecolor=ROOM_FILL[room_name], edgecolor="none", zorder=0))
    boxes: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    geoms = obstacle_geoms(model)
    footprints = [footprint_polygon(model, data, int(g)) for g in geoms]
    for g, (hull, (_, top)) in sorted(zip(geoms, footprints), key=lambda pair: pair[1][1][1]):
        if len(hull) < 3:
            continue
        category, owner = _furniture_of(model, g)
        ax.add_patch(Polygon(hull, closed=True, facecolor=FURNITURE_FILL[category], edgecolor="#222222",
                             linewidth=0.3, zorder=2 + min(top, 2.0)))
        if category != "wall":
            low, high = boxes.get(owner, (hull.min(axis=0), hull.max(axis=0)))
            boxes[owner] = (np.minimum(low, hull.min(axis=0)), np.maximum(high, hull.max(axis=0)))
    return boxes


def _outline_drawers(ax, context: LayoutContext) -> list[tuple[str, np.ndarray]]:
    """Dashed outlines of the drawers (hidden under the counter top). Returns (label, anchor) pairs:
    each anchor just in front of its drawer's handle, out in the room."""
    model, data = context.model, context.data
    geoms = obstacle_geoms(model)
    labels = []
    for articulation in context.apartment.articulations:
        if articulation.kind != "drawer":
            continue
        body = model.body(articulation.body).id
        points = np.vstack([footprint_polygon(model, data, int(g))[0] for g in geoms if model.geom_bodyid[g] == body])
        low, high = points.min(axis=0), points.max(axis=0)
        ax.add_patch(Rectangle(low, *(high - low), facecolor="none", edgecolor=DRAWER_COLOUR, linewidth=0.9,
                               linestyle="--", zorder=5))
        front = data.xaxis[model.joint(articulation.joint).id][:2]           # a drawer opens along its axis
        handle = data.site_xpos[model.site(articulation.handle).id][:2]
        labels.append((articulation.body.replace("_", " "), handle + 0.22 * front / np.linalg.norm(front)))
    return labels


def _draw_objects(ax, episode: Episode) -> None:
    """The objects that are not targets, as grey discs of their radius."""
    targets = {t.object for t in episode.targets}
    for spec in episode.objects:
        if spec.name not in targets:
            ax.add_patch(Circle(spec.pos[:2], max(kind(spec.kind).radius, 0.03), facecolor="#bbbbbb",
                                edgecolor="#555555", linewidth=0.5, zorder=7))


def _marker(ax, number: int, colour: str, boxstyle) -> Text:
    """A target's number, white and bold with a dark outline, in a filled `boxstyle` of its colour."""
    dark = tuple(0.45 * np.array(to_rgb(colour)))
    return ax.text(0, 0, str(number), color="white", fontsize=MARKER_FONT_PT, weight="bold", ha="center",
                   va="center", path_effects=[withStroke(linewidth=2.2, foreground=dark)],
                   bbox={"boxstyle": boxstyle, "facecolor": colour, "edgecolor": "white", "linewidth": 1.2})


def _draw_targets(ax, placer: LabelPlacer, episode: Episode) -> None:
    """Numbered start circles and goal stars, each on its true position unless another marker is
    there (then moved aside on a leader line), and a dashed arrow from each start to its goal."""
    ends = [(k, end, np.array(getattr(target, end)[:2])) for end in ("start", "goal")
            for k, target in enumerate(episode.targets)]
    for k, end, xy in ends:
        placer.keep_out_point(xy, ANCHOR_PT, owner=(k, end))
    centres = {}
    for k, end, xy in ends:
        colour = TARGET_COLOURS[k % len(TARGET_COLOURS)]
        text = _marker(ax, k + 1, colour, "circle,pad=0.35" if end == "start" else StarBox())
        placer.place(text, xy, leader_colour=colour, zorder=22 - 0.1 * k, owner=(k, end))
        centres[k, end] = placer.centre_of(text)
    for k in range(len(episode.targets)):
        ax.add_patch(FancyArrowPatch(centres[k, "start"], centres[k, "goal"], arrowstyle="-|>", mutation_scale=12,
                                     color=TARGET_COLOURS[k % len(TARGET_COLOURS)], linewidth=1.4, linestyle="--",
                                     zorder=8, shrinkA=9, shrinkB=12))


def _draw_robot(ax, placer: LabelPlacer, pose: tuple[float, float, float], radius: float) -> None:
    """The robot's footprint disc, a heading arrow and its name below."""
    x, y, yaw = pose
    ax.add_patch(Circle((x, y), radius, facecolor=ROBOT_FILL, edgecolor=ROBOT_COLOUR, linewidth=1.5, zorder=11))
    ax.add_patch(FancyArrowPatch((x, y), (x + 0.45 * np.cos(yaw), y + 0.45 * np.sin(yaw)), arrowstyle="-|>",
                                 mutation_scale=12, color=ROBOT_COLOUR, linewidth=1.5, zorder=12))
    text = ax.text(0, 0, "robot", fontsize=8, ha="center", va="top", weight="bold", bbox=WHITE_BOX)
    placer.place(text, (x, y - radius - 0.08))


def _draw_names(ax, placer: LabelPlacer, context: LayoutContext, boxes, drawers) -> None:
    """Drawer, furniture and room names, placed after the target markers (which have priority)."""
    for name, anchor in drawers:
        placer.place(ax.text(0, 0, name, fontsize=7.5, color=DRAWER_COLOUR, ha="center", va="center",
                             bbox={**WHITE_BOX, "edgecolor": DRAWER_COLOUR, "linewidth": 0.8}), anchor)
    plan_height = context.layout.plan.size[1]
    for owner, (low, high) in boxes.items():
        above = high[1] + 0.3 < plan_height                     # else the name would sit on the wall
        placer.place(ax.text(0, 0, owner.replace("_", " "), fontsize=8, ha="center", va="bottom" if above else "top",
                             bbox=WHITE_BOX), ((low[0] + high[0]) / 2, high[1] + 0.06 if above else low[1] - 0.06))
    for room_name, room in context.layout.plan.rooms.items():
        placer.place(ax.text(0, 0, room_name, fontsize=10, color="#666666", ha="left", va="top", style="italic"),
                     (room.x0 + 0.15, room.y1 - 0.15))


def _legend_lines(episode: Episode) -> list[str]:
    return [f"{k + 1}: {episode.object(target.object).kind}  {target.start_receptacle} -> {target.goal_receptacle}"
            for k, target in enumerate(episode.targets)]


def _legend(ax, fig: Figure, episode: Episode, top: float) -> None:
    """Marker key (left) and the target list (right), both hanging from `top` (figure fraction)."""
    colour = TARGET_COLOURS[0]
    handles = [Line2D([], [], marker="o", linestyle="", color="#555555", markerfacecolor="#bbbbbb", label="other object"),
               Line2D([], [], marker="o", linestyle="", markersize=10, color=colour, label="target start (n)"),
               Line2D([], [], marker="*", linestyle="", markersize=13, color=colour, label="target goal (n)"),
               Line2D([], [], marker="o", markersize=3.5, color=colour, markeredgecolor="white",
                      label="true position of a marker moved aside"),
               Line2D([], [], marker="o", linestyle="", markersize=10, color=ROBOT_COLOUR, markerfacecolor=ROBOT_FILL,
                      label="robot start, heading"),
               Rectangle((0, 0), 1, 1, facecolor="none", edgecolor=DRAWER_COLOUR, linestyle="--",
                         label="drawer n (under the counter top)")]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(ax.get_position().x0, top),
              bbox_transform=fig.transFigure, fontsize=8, ncol=2, frameon=False, borderaxespad=0.0)
    fig.text(0.52, top, "\n".join(_legend_lines(episode)), fontsize=8, va="top", family="monospace")


def _metre_axes(ax, width: float, height: float) -> None:
    ax.set_xlim(-0.3, width + 0.3)
    ax.set_ylim(-0.3, height + 0.3)
    ax.set_aspect("equal")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(MultipleLocator(1.0))
        axis.set_minor_locator(MultipleLocator(0.5))
    ax.set_xlabel("x (m)", fontsize=9)
    ax.set_ylabel("y (m)", fontsize=9)
    ax.tick_params(labelsize=8)
    ax.set_axisbelow(True)
    ax.grid(True, which="major", color="white", linewidth=0.8, zorder=0.5)


def episode_figure(episode: Episode, robot_pose: tuple[float, float, float], robot_radius: float = 0.30,
                   dpi: int = 120) -> Figure:
    """The top-down map of `episode` with the robot at `robot_pose` (x, y, yaw), as a Figure."""
    context = layout_context(episode.macro, episode.micro, episode.articulation)
    width, height = context.layout.plan.size
    scale, left, right, top, bottom = 1.1, 0.7, 0.3, 0.45, 1.7           # inches per metre, margins in inches
    fig_w, fig_h = left + right + (width + 0.6) * scale, top + bottom + (height + 0.6) * scale
    fig = Figure(figsize=(fig_w, fig_h), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((left / fig_w, bottom / fig_h, 1 - (left + right) / fig_w, 1 - (top + bottom) / fig_h))
    _metre_axes(ax, width, height)
    boxes = _draw_structure(ax, context)
    drawers = _outline_drawers(ax, context)
    _draw_objects(ax, episode)
    placer = LabelPlacer(ax)
    placer.keep_out(robot_pose[:2], robot_radius)
    _draw_targets(ax, placer, episode)
    _draw_robot(ax, placer, robot_pose, robot_radius)
    _draw_names(ax, placer, context, boxes, drawers)
    ax.set_title(f"{episode.task} - {episode.split} #{episode.index} - floor plan {episode.macro}, "
                 f"variation {episode.micro} - {len(episode.objects)} objects", fontsize=11)
    _legend(ax, fig, episode, top=(bottom - 0.7) / fig_h)
    return fig


def draw_episode(episode: Episode, robot_pose: tuple[float, float, float], out: Path,
                 robot_radius: float = 0.30, dpi: int = 120) -> Path:
    """Write the top-down map of `episode` with the robot at `robot_pose` (x, y, yaw) to `out`
    (.png, .pdf or .svg; any format matplotlib writes). The same inputs give the same bytes. Returns the path."""
    fig = episode_figure(episode, robot_pose, robot_radius, dpi)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with matplotlib.rc_context({"svg.hashsalt": "aif-scene"}):           # SVG ids from a fixed salt
        fig.savefig(out, dpi=dpi, metadata=FIXED_METADATA.get(out.suffix.lower()))
    return out
