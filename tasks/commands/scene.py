"""`aif scene --task T --split S --index I [--seed N] --out map.png`: a top-down map of an episode."""
from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--task", required=True, help="TidyHouse, PrepareGroceries or SetTable")
    parser.add_argument("--split", default="train", help="train (floor plans 0-2), val (3) or test (4)")
    parser.add_argument("--index", type=int, default=0, help="episode index within the split")
    parser.add_argument("--seed", type=int, default=0, help="seed of the robot's start pose")
    parser.add_argument("--out", type=Path, required=True, help="output image (e.g. map.png)")


def run(args: argparse.Namespace) -> int:
    import sys

    from tasks.episode_spec import EpisodeError
    from tasks.episode_generation import make_episode, robot_start
    from tasks.render_map import draw_episode

    try:
        episode = make_episode(args.task, args.split, args.index)
    except EpisodeError as error:
        print(f"aif scene: {error}", file=sys.stderr)
        return 2
    pose = robot_start(episode, args.seed)
    out = draw_episode(episode, pose, args.out)
    print(f"wrote {out}: {episode.task} {episode.split} #{episode.index}, floor plan {episode.macro} "
          f"variation {episode.micro}, {len(episode.objects)} objects, robot at "
          f"({pose[0]:.2f}, {pose[1]:.2f}, {pose[2]:.2f})")
    return 0
