"""The `aif` console script.

Each subcommand lives in its own module under `tasks/commands/` and is imported only when it
is run, so `aif graph` works without MuJoCo being touched and start-up stays fast. A command
module exposes `add_arguments(parser)` and `run(args) -> int`.
"""
from __future__ import annotations

import argparse
import importlib
import sys

# subcommand -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "graph": ("tasks.commands.graph", "export a model's factor graph (.dot, .png or .rrd)"),
    "robot": ("tasks.commands.robot", "write a robot-only MJCF (e.g. `aif robot fetch --out fetch.xml`)"),
    "scene": ("tasks.commands.scene", "draw a top-down map of an episode"),
}


def build_parser(argv: list[str]) -> argparse.ArgumentParser:
    """Build the parser; only the subcommand named in argv has its module imported."""
    parser = argparse.ArgumentParser(prog="aif", description="Hierarchical active inference for mobile manipulation")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    chosen = next((a for a in argv if not a.startswith("-")), None)
    for name, (module_name, help_text) in COMMANDS.items():
        sub_parser = sub.add_parser(name, help=help_text)
        if name == chosen:
            module = importlib.import_module(module_name)
            module.add_arguments(sub_parser)
            sub_parser.set_defaults(handler=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    if getattr(args, "handler", None) is None:
        parser.print_help()
        return 2
    return int(args.handler(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
