"""`aif episode --task T --split S --index I [--seed K] [--agent A] [--map privileged|vbgs|vbgs-nav]
[--max-steps N] [--record out.rrd] [--json]`: one episode through the Gymnasium environment, judged
by the benchmark's stage metrics.

Prints the stage table; with --json the last line is the episode's row (DESIGN.md section 9), with
the map choice under "map".
"""
from __future__ import annotations

import argparse
import json

from tasks.commands import arguments as types


def add_arguments(parser: argparse.ArgumentParser) -> None:
    types.add_episode_arguments(parser, default_split="val",
                                seed_help="seed of the robot's start pose and of the faults")
    parser.add_argument("--agent", default="aif", help="aif, baseline, oracle or module:factory (default aif)")
    types.add_map_argument(parser)
    parser.add_argument("--max-steps", metavar="N", type=types.positive_int, default=None,
                        help="stop after N control steps")
    parser.add_argument("--record", metavar="FILE", type=types.output_file(".rrd"), default=None,
                        help="write a rerun recording (.rrd)")
    parser.add_argument("--json", action="store_true", help="print the episode's row as JSON on the last line")
    types.add_fault_arguments(parser)


def stage_table(row: dict) -> str:
    """The row's stages as an aligned two-column table."""
    width = max([len(name) for name in row["stages"]] + [5])
    lines = [f"{'stage'.ljust(width)}  done"]
    lines += [f"{name.ljust(width)}  {'yes' if done else 'no'}" for name, done in row["stages"].items()]
    verdict = "success" if row["success"] else f"failure ({row['failure'] or 'stages incomplete'})"
    lines.append(f"{row['task']} {row['split']} #{row['index']} seed {row['seed']} [{row['agent']}]: {verdict}, "
                 f"{row['steps']} steps, {row['wall_s']:.1f} s" + (f", map {row['map']}" if "map" in row else ""))
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from tasks.bench.agents import resolve_agent
    from tasks.episode_runner import run_episode
    from tasks.faults import Faults

    faults = Faults(grasp_failure=args.grasp_failure, base_noise=args.base_noise, sensor_noise=args.sensor_noise)
    agent = resolve_agent(args.agent, args.map)()
    recorder = None
    if args.record is not None:
        from tasks.recording import EpisodeRecorder

        recorder = EpisodeRecorder(str(types.prepare_output(args.record)))
    try:
        row = run_episode(agent, args.task, args.split, args.index, args.seed, max_steps=args.max_steps,
                          faults=faults, observer=recorder)
        row["map"] = args.map
    finally:
        if recorder is not None:
            recorder.close()
    print(stage_table(row))
    if args.record is not None:
        print(f"wrote {args.record}")
    if args.json:
        print(json.dumps(row))
    return 0
