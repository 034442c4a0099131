"""`aif scene --task T --split S --index I [--seed N] --out map.png`: a top-down map of an episode."""
from __future__ import annotations

import argparse

from tasks.commands import arguments as types

SUFFIXES = (".png", ".pdf", ".svg")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--task", type=types.task, required=True,
                        help="TidyHouse, PrepareGroceries or SetTable (or tidy_house, ...)")
    parser.add_argument("--split", type=types.split, default="train", help="train (floor plans 0-2), val (3) or test (4)")
    parser.add_argument("--index", type=types.non_negative_int, default=0, help="episode index within the split")
    parser.add_argument("--seed", type=types.non_negative_int, default=0, help="seed of the robot's start pose")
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
