"""`aif map --task T --split S --index I [--seed N] --out map.png`: the perception map growing.

Runs the scripted look-around of tasks.look_around in the episode's apartment (the base is
teleported to a few points per room and turned; the head camera feeds the VBGS map) and draws
panels over time: the true floor plan with the whole path, then the map's components at
`--panels` moments, each the 2-sigma ellipse of its floor projection coloured by its colour, with
the path so far and the IoU of the map's floor grid against the true one. (The agent does not yet
run the map during an episode; this shows the map on a scripted path.)
"""
from __future__ import annotations

import argparse

from tasks.commands import arguments as types

SUFFIXES = (".png", ".pdf", ".svg")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    types.add_episode_arguments(parser, seed_help="seed of the reset and the map")
    parser.add_argument("--out", type=types.output_file(*SUFFIXES), required=True,
                        help="output image: .png, .pdf or .svg (its folder is created)")
    parser.add_argument("--panels", type=types.positive_int, default=4, help="moments drawn (4)")
    parser.add_argument("--stands", type=types.positive_int, default=3, help="stopping points per room (3)")
    parser.add_argument("--turns", type=types.positive_int, default=12, help="headings per stopping point (12)")
    parser.add_argument("--components", type=types.positive_int, default=4000, help="map components K (4000)")


def _ellipses(ax, mixture, min_count: float, band=(0.05, 1.5), factor: float = 2.0) -> int:
    """Draw the floor ellipses of the components that are obstacles in the band; returns how many."""
    import numpy as np
    from matplotlib.collections import EllipseCollection

    reach = factor * np.sqrt(mixture.covariances[:, 2, 2])
    keep = (mixture.counts >= min_count) & (mixture.means[:, 2] - reach <= band[1]) & (mixture.means[:, 2] + reach >= band[0])
    if not keep.any():
        return 0
    variances, axes = np.linalg.eigh(mixture.covariances[keep][:, :2, :2])
    widths = 2 * factor * np.sqrt(np.maximum(variances[:, 1], 0))
    heights = 2 * factor * np.sqrt(np.maximum(variances[:, 0], 0))
    angles = np.degrees(np.arctan2(axes[:, 1, 1], axes[:, 0, 1]))
    ax.add_collection(EllipseCollection(widths, heights, angles, units="xy", offsets=mixture.means[keep][:, :2],
                                        offset_transform=ax.transData, facecolors=np.clip(mixture.colour_means[keep], 0, 1),
                                        edgecolors="none", alpha=0.7))
    return int(keep.sum())


def run(args: argparse.Namespace) -> int:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    import tasks.env as environments
    from tasks.context import layout_context
    from tasks.episode_spec import layout_of
    from tasks.look_around import LookAround, floor_mask, iou
    from models.vbgs.floor import floor_grid

    env = getattr(environments, f"{args.task}Env")(args.split, args.index)     # EpisodeError: one line
    env.reset(seed=args.seed)
    context = layout_context(*layout_of(args.split, args.index))
    truth = env.privileged.floor_grid()
    floor = floor_mask(truth, context.layout.plan.size)
    script = LookAround(args.stands, args.turns, args.components, seed=args.seed)
    total = len(context.layout.plan.rooms) * args.stands * args.turns
    moments = set(np.linspace(0, total - 1, args.panels).round().astype(int).tolist())
    snapshots = []

    def snapshot(frame: int, handles) -> None:
        if frame in moments:
            mixture = handles.mixture.plug_in()
            grid = floor_grid(mixture, truth.origin, truth.shape, truth.resolution, min_count=20)
            snapshots.append((frame, mixture, np.array(script.path), iou(grid.occupied & floor, truth.occupied & floor)))

    script.run(env, context, snapshot)
    env.close()
    extent = (truth.origin[0], truth.origin[0] + truth.shape[1] * truth.resolution,
              truth.origin[1], truth.origin[1] + truth.shape[0] * truth.resolution)
    fig, axes = plt.subplots(len(snapshots) + 1, 1, figsize=(9, 4.2 * (len(snapshots) + 1)))
    axes[0].imshow(truth.occupied, origin="lower", extent=extent, cmap="Greys")
    path = np.array(script.path)
    axes[0].plot(path[:, 0], path[:, 1], "o-", color="tab:orange")
    axes[0].set_title(f"true floor plan and the look-around path: {args.task} {args.split} #{args.index}")
    for ax, (frame, mixture, path_so_far, score) in zip(axes[1:], snapshots):
        ax.imshow(truth.occupied, origin="lower", extent=extent, cmap="Greys", alpha=0.25)
        count = _ellipses(ax, mixture, min_count=20)
        ax.plot(path_so_far[:, 0], path_so_far[:, 1], "o-", color="tab:orange")
        ax.set_title(f"after frame {frame + 1}/{total}: {count} components in 0.05-1.5 m, floor IoU {score:.2f}")
    for ax in axes:
        ax.set_xlim(extent[:2])
        ax.set_ylim(extent[2:])
        ax.set_aspect("equal")
    fig.tight_layout()
    out = types.prepare_output(args.out)
    fig.savefig(out, dpi=80)
    plt.close(fig)
    print(f"wrote {out}: {len(snapshots)} panels over {total} frames, final floor IoU {snapshots[-1][3]:.3f}")
    return 0
