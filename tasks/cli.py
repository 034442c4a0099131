"""The `aif` console script.

Each subcommand lives in its own module under `tasks/commands/` and is imported only when it
is run, so `aif graph` works without MuJoCo being touched and start-up stays fast. A command
module exposes `add_arguments(parser)` and `run(args) -> int`.

A user's mistake (a bad option, or a CommandError / domain error a command raises, see
tasks.commands.arguments) ends with one line on stderr, `aif <command>: error: <what is wrong>`,
and exit status 2, never a traceback.
"""
from __future__ import annotations

import argparse
import importlib
import sys

# subcommand -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "bench": ("tasks.commands.bench", "run benchmark episodes of agents, in parallel, resumable"),
    "episode": ("tasks.commands.episode", "run one episode with an agent and print its stage table"),
    "graph": ("tasks.commands.graph", "export a model's factor graph (.dot, .png or .rrd)"),
    "map": ("tasks.commands.map", "draw the perception map growing over a scripted look-around"),
    "robot": ("tasks.commands.robot", "write a robot-only MJCF (e.g. `aif robot fetch --out fetch.xml`)"),
    "scene": ("tasks.commands.scene", "draw a top-down map of an episode"),
}


def _version() -> str:
    from importlib import metadata

    try:
        return metadata.version("aif")
    except metadata.PackageNotFoundError:
        return "unknown (not installed; pip install -e .)"


class OneLineParser(argparse.ArgumentParser):
    """argparse with errors as one line `<prog>: error: <message>` (no usage block), exit 2."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser(argv: list[str]) -> argparse.ArgumentParser:
    """Build the parser; only the subcommand named in argv has its module imported."""
    parser = OneLineParser(prog="aif", description="Hierarchical active inference for mobile manipulation")
    parser.add_argument("--version", action="version", version=f"aif {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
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
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:                     # --help, --version, or a usage error already printed
        return int(exit_.code or 0)
    if getattr(args, "handler", None) is None:
        parser.print_help()
        return 2
    from tasks.commands.arguments import is_user_error

    try:
        return int(args.handler(args) or 0)
    except Exception as error:
        if not is_user_error(error):
            raise                                   # a bug: its traceback is wanted
        message = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        print(f"aif {args.command}: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
