"""Labels on a matplotlib map that overlap no other label.

Each label is tried at its anchor first, then at offsets on rings around it, in a fixed order (so the
picture is the same on every run); the first spot whose box is free and inside the axes is kept. A
label that had to move gets a leader line to a dot at its anchor, so the true position stays visible.
Extents are the renderer's own (display pixels): the text's box united with its bbox patch.
"""
from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.path import Path
from matplotlib.text import Text
from matplotlib.transforms import Bbox


def label_extent(text: Text, renderer) -> Bbox:
    """Display-pixel box of `text` together with its bbox patch (round box, circle, star ...)."""
    extents = [text.get_window_extent(renderer)]
    patch = text.get_bbox_patch()
    if patch is not None:
        text.update_bbox_position_size(renderer)
        extents.append(patch.get_window_extent(renderer))
    return Bbox.union(extents)


class StarBox:
    """A five-pointed star drawn around a text (a matplotlib boxstyle callable): the text box fits in
    the star's inner pentagon. `inner_ratio` is inner over outer vertex radius (0.38 is a regular
    star; fatter stars leave room for the number), `pad` is in units of the font size."""

    def __init__(self, pad: float = 0.12, inner_ratio: float = 0.52, text_height_share: float = 0.8):
        self.pad, self.inner_ratio, self.text_height_share = pad, inner_ratio, text_height_share

    def __call__(self, x0: float, y0: float, width: float, height: float, mutation_size: float) -> Path:
        centre = np.array([x0 + width / 2, y0 + height / 2])
        # The layout box of a digit includes the font's descent, which a digit does not use.
        half_diagonal = 0.5 * np.hypot(width, self.text_height_share * height)
        inner = (half_diagonal + self.pad * mutation_size) / np.cos(np.pi / 5)
        radii = np.where(np.arange(10) % 2 == 0, inner / self.inner_ratio, inner)
        angles = np.pi / 2 + np.arange(10) * np.pi / 5
        vertices = centre + radii[:, None] * np.column_stack([np.cos(angles), np.sin(angles)])
        return Path(np.vstack([vertices, vertices[:1]]), closed=True)


def _ring_offsets(step: float, rings: int) -> list[tuple[float, float]]:
    """(0, 0), then 8k points on ring k (radius k * step), starting straight up, anticlockwise."""
    offsets = [(0.0, 0.0)]
    for k in range(1, rings + 1):
        for j in range(8 * k):
            angle = np.pi / 2 + 2 * np.pi * j / (8 * k)
            offsets.append((k * step * np.cos(angle), k * step * np.sin(angle)))
    return offsets


def _overlap_area(box: Bbox, others: list[Bbox]) -> float:
    area = 0.0
    for other in others:
        width = min(box.x1, other.x1) - max(box.x0, other.x0)
        height = min(box.y1, other.y1) - max(box.y0, other.y0)
        if width > 0 and height > 0:
            area += width * height
    return area


class LabelPlacer:
    """Places labels of one axes so that no two boxes overlap. The axes' limits and aspect must be
    final before the first call (positions are solved in display pixels)."""

    def __init__(self, ax: Axes, ring_step_pt: float = 7.0, rings: int = 8, margin_pt: float = 1.5):
        figure = ax.get_figure(root=True)
        ax.apply_aspect()
        self._ax, self._renderer = ax, figure.canvas.get_renderer()
        to_pixels = self._renderer.points_to_pixels
        self._offsets = [(to_pixels(dx), to_pixels(dy)) for dx, dy in _ring_offsets(ring_step_pt, rings)]
        self._margin = to_pixels(margin_pt)
        self._taken: list[tuple[Bbox, object]] = []        # (display box, owner)

    def keep_out(self, centre: tuple[float, float], radius: float, owner: object = None) -> None:
        """Reserve the square around a circle of `radius` (data units) at `centre` (data)."""
        low = self._ax.transData.transform(np.asarray(centre) - radius)
        high = self._ax.transData.transform(np.asarray(centre) + radius)
        self._taken.append((Bbox([low, high]), owner))

    def keep_out_point(self, centre: tuple[float, float], radius_pt: float, owner: object = None) -> None:
        """Reserve a square of half-width `radius_pt` points around `centre` (data); a label placed
        with the same (non-None) `owner` may cover it, e.g. a marker its own true position."""
        x, y = self._ax.transData.transform(centre)
        r = self._renderer.points_to_pixels(radius_pt)
        self._taken.append((Bbox([[x - r, y - r], [x + r, y + r]]), owner))

    def place(self, text: Text, anchor: tuple[float, float], leader_colour: str | None = None,
              zorder: float = 20.0, owner: object = None) -> Bbox:
        """Move `text` (already added to the axes) to the first free spot near `anchor` (data); draw a
        leader line in `leader_colour` if it moved (none if None). Returns its display box."""
        ax, inverse = self._ax, self._ax.transData.inverted()
        origin = ax.transData.transform(anchor)
        frame = ax.bbox
        others = [box for box, by in self._taken if owner is None or by != owner]
        best, best_cost = None, np.inf
        for dx, dy in self._offsets:
            text.set_position(inverse.transform(origin + (dx, dy)))
            box = label_extent(text, self._renderer)
            inside = (box.x0 >= frame.x0 and box.x1 <= frame.x1 and box.y0 >= frame.y0 and box.y1 <= frame.y1)
            cost = _overlap_area(box.padded(self._margin), others) + (0.0 if inside else 1e6)
            if cost < best_cost:
                best, best_cost = (dx, dy), cost
            if cost == 0.0:
                break
        text.set_position(inverse.transform(origin + best))
        text.set_zorder(zorder)
        box = label_extent(text, self._renderer)
        self._taken.append((box, owner))
        if leader_colour is not None and np.hypot(*best) > 0:
            centre = inverse.transform(box.get_points().mean(axis=0))
            ax.plot([anchor[0], centre[0]], [anchor[1], centre[1]], color=leader_colour, linewidth=0.9,
                    zorder=zorder - 0.2, solid_capstyle="round")
            ax.plot(*anchor, marker="o", markersize=3.5, color=leader_colour, markeredgecolor="white",
                    markeredgewidth=0.6, zorder=zorder - 0.1)
        return box

    def centre_of(self, text: Text) -> np.ndarray:
        """The data-coordinate centre of a placed label's box."""
        box = label_extent(text, self._renderer)
        return self._ax.transData.inverted().transform(box.get_points().mean(axis=0))
