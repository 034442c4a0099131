"""`aif graph --model NAME --out FILE`: export a model's factor graph (.dot, .png or .rrd).

NAME is one of the example models (`aif graph --list` prints them); the format follows the
suffix of FILE. Imports only fg_engine and the chosen example, never MuJoCo.
"""
from __future__ import annotations

import argparse
import importlib.util
import sys
from pathlib import Path
from typing import Callable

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


#: model name -> (builder returning a Model, one-line description)
MODELS: dict[str, tuple[Callable, str]] = {
    "two_level": (_from_example("two_level.py", "build_model"),
                  "errand planner (event clock) above a corridor walker (every step), examples/two_level.py"),
    "pymdp_random": (_random_pymdp, "a random three-factor pymdp-layout model declared by the interop facade"),
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--model", choices=sorted(MODELS), help="which model to export")
    parser.add_argument("--out", help="output file: .dot (Graphviz text), .png (picture) or .rrd (rerun)")
    parser.add_argument("--list", action="store_true", help="list the models and exit")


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

    graph = MODELS[args.model][0]().build()
    try:
        export(graph, args.out)
    except ModelError as err:
        print(f"aif graph: {err}", file=sys.stderr)
        return 2
    print(f"wrote {args.out}: {len(graph.variables)} variables, {len(graph.factors)} factors, "
          f"{len(graph.levels)} levels, {len(graph.links)} links")
    return 0
