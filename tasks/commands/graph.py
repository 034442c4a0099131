"""`aif graph --model NAME --out FILE [--task T --split S --index I]`: export a model's factor
graph (.dot, .png or .rrd).

NAME is one of the models `aif graph --list` prints; the format follows the suffix of FILE. The
example models import only fg_engine and their example, never MuJoCo; `agent` is the whole agent
of one episode (default: the first val episode of --task), whose facts (the floor map above all)
are read off the episode's compiled scene; the Fetch's chain comes from the URDF table.
"""
from __future__ import annotations

import argparse
import importlib.util
import sys
from pathlib import Path
from typing import Callable

from tasks.commands import arguments as types

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _from_example(filename: str, function: str) -> Callable:
    def build():
        spec = importlib.util.spec_from_file_location(f"aif_example_{Path(filename).stem}", EXAMPLES / filename)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return getattr(module, function)()
    return build


def _random_pymdp():
    import numpy as np

    from fg_engine.interop.pymdp import declare
    from fg_engine.interop.random_models import Structure, random_pomdp

    structure = Structure((3, 2, 2), (3, 2), (2, 1, 2), ((0, 1), (2,)), ((0,), (0, 1), (2,)), 1)
    arrays = random_pomdp(np.random.default_rng(0), structure).arrays()
    return declare(**{k: v for k, v in arrays.items() if k != "num_controls"})


def _agent(args: argparse.Namespace):
    import gymnasium as gym

    import tasks  # noqa: F401  (registers the environments)
    from models.agent.hierarchy import build_agent_graph
    from robots.haif import fetch_chain, fetch_geometry

    env = gym.make(f"aif/{args.task}-v0", split=args.split, index=args.index)
    try:
        _, info = env.reset(seed=0)
    finally:
        env.close()
    return build_agent_graph(info["facts"], fetch_chain(), fetch_geometry()).graph


def _built(builder: Callable) -> Callable:
    return lambda args: builder().build()


#: model name -> (builder of the graph from the parsed arguments, one-line description)
MODELS: dict[str, tuple[Callable, str]] = {
    "two_level": (_built(_from_example("two_level.py", "build_model")),
                  "errand planner (event clock) above a corridor walker (every step), examples/two_level.py"),
    "pymdp_random": (_built(_random_pymdp), "a random three-factor pymdp-layout model declared by the interop facade"),
    "agent": (_agent, "the agent of one episode: task, pick_place, skill, navigation, whole_body (--task T)"),
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--model", choices=sorted(MODELS), help="which model to export")
    parser.add_argument("--out", help="output file: .dot (Graphviz text), .png (picture) or .rrd (rerun)")
    parser.add_argument("--list", action="store_true", help="list the models and exit")
    parser.add_argument("--task", metavar="T", type=types.task, default="SetTable",
                        help="the episode's task for --model agent (default SetTable)")
    parser.add_argument("--split", metavar="S", type=types.split, default="val", help="its split (default val)")
    parser.add_argument("--index", metavar="I", type=types.non_negative_int, default=0, help="its index (default 0)")


def run(args: argparse.Namespace) -> int:
    if args.list or args.model is None:
        for name, (_, text) in sorted(MODELS.items()):
            print(f"{name:14s} {text}")
        return 0 if args.list else 2
    if not args.out:
        print("aif graph: --out FILE is required (.dot, .png or .rrd)", file=sys.stderr)
        return 2
    from fg_engine.errors import ModelError
    from fg_engine.export import export

    graph = MODELS[args.model][0](args)
    try:
        export(graph, args.out)
    except ModelError as err:
        print(f"aif graph: {err}", file=sys.stderr)
        return 2
    print(f"wrote {args.out}: {len(graph.variables)} variables, {len(graph.factors)} factors, "
          f"{len(graph.levels)} levels, {len(graph.links)} links")
    return 0
