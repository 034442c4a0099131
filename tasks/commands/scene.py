"""`aif scene --task T --split S --index I [--seed N] --out map.png`: a top-down map of an episode."""
from __future__ import annotations

import argparse

from tasks.commands import arguments as types

SUFFIXES = (".png", ".pdf", ".svg")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    types.add_episode_arguments(parser)
    parser.add_argument("--out", type=types.output_file(*SUFFIXES), required=True,
                        help="output image: .png, .pdf or .svg (its folder is created)")


def run(args: argparse.Namespace) -> int:
    from tasks.episode_generation import make_episode, robot_start
    from tasks.render_map import draw_episode

    episode = make_episode(args.task, args.split, args.index)       # EpisodeError: one line, exit 2
    pose = robot_start(episode, args.seed)
    out = draw_episode(episode, pose, types.prepare_output(args.out))
    print(f"wrote {out}: {episode.task} {episode.split} #{episode.index}, floor plan {episode.macro} "
          f"variation {episode.micro}, {len(episode.objects)} objects, robot at "
          f"({pose[0]:.2f}, {pose[1]:.2f}, {pose[2]:.2f})")
    return 0
