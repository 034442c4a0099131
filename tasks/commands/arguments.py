"""Argument types and errors shared by the subcommands, so every user mistake reads the same:
one line `aif <command>: error: <what is wrong>` on stderr, exit status 2 (tasks.cli prints it).

The `type=` functions raise argparse.ArgumentTypeError (argparse names the option); a command's
run() raises CommandError (or a domain error listed in USER_ERRORS) for what it finds later.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

SPLITS = ("train", "val", "test")

#: domain exceptions that are a user's mistake: (module, class); checked only once their module is imported
USER_ERRORS = (("tasks.episode_spec", "EpisodeError"), ("tasks.faults", "FaultError"),
               ("tasks.bench.agents", "AgentSpecError"), ("tasks.bench.store", "RunMismatchError"),
               ("fg_engine.errors", "ModelError"), ("robots.gl", "RenderBackendError"))


class CommandError(Exception):
    """A user's mistake found while running a command (the message is the whole error line)."""


def is_user_error(error: BaseException) -> bool:
    if isinstance(error, CommandError):
        return True
    for module, name in USER_ERRORS:
        cls = getattr(sys.modules.get(module), name, None)
        if isinstance(cls, type) and isinstance(error, cls):
            return True
    return False


def task(text: str) -> str:
    """A task name as TidyHouse or tidy_house."""
    from tasks import ENV_IDS, task_name

    name = task_name(text)
    if name is None:
        raise argparse.ArgumentTypeError(f"unknown task {text!r} (choose from {', '.join(ENV_IDS)})")
    return name


def task_or_all(text: str) -> tuple[str, ...]:
    """All tasks for `all`, else the one task named."""
    from tasks import ENV_IDS, task_name

    if text.strip().lower() == "all":
        return tuple(ENV_IDS)
    name = task_name(text)
    if name is None:
        raise argparse.ArgumentTypeError(f"unknown task {text!r} (choose from {', '.join(ENV_IDS)} or all)")
    return (name,)


def split(text: str) -> str:
    if text not in SPLITS:
        raise argparse.ArgumentTypeError(f"unknown split {text!r} (choose from {', '.join(SPLITS)})")
    return text


def _integer(text: str, low: int, what: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < low:
        raise argparse.ArgumentTypeError(f"must be {what}, got {value}")
    return value


def non_negative_int(text: str) -> int:
    return _integer(text, 0, ">= 0")


def positive_int(text: str) -> int:
    return _integer(text, 1, ">= 1")


def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def probability(text: str) -> float:
    value = _number(text)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"a probability is in [0, 1], got {value:g}")
    return value


def deviation(text: str) -> float:
    value = _number(text)
    if value < 0.0:
        raise argparse.ArgumentTypeError(f"a standard deviation is >= 0, got {value:g}")
    return value


def positive_seconds(text: str) -> float:
    value = _number(text)
    if value <= 0.0:
        raise argparse.ArgumentTypeError(f"must be > 0 seconds, got {value:g}")
    return value


def output_file(*suffixes: str):
    """A type for an output file with one of `suffixes`; its folder is created when missing."""
    def parse(text: str) -> Path:
        path = Path(text)
        if path.suffix.lower() not in suffixes:
            raise argparse.ArgumentTypeError(f"unsupported suffix {path.suffix or '(none)'!r} in {text!r} "
                                             f"(use {', '.join(suffixes)})")
        if path.is_dir():
            raise argparse.ArgumentTypeError(f"{text!r} is a folder, not a file")
        return path
    return parse


def prepare_output(path: Path) -> Path:
    """Create the folder of `path` (run() calls it, so a parse error never leaves folders behind)."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise CommandError(f"cannot create the folder {str(path.parent)!r} ({error.strerror})") from None
    return path


def add_fault_arguments(parser: argparse.ArgumentParser) -> None:
    """--grasp-failure, --base-noise, --sensor-noise (tasks.faults.Faults), shared by the commands
    that run episodes."""
    parser.add_argument("--grasp-failure", metavar="P", type=probability, default=0.0,
                        help="probability that an object grasp attempt is refused")
    parser.add_argument("--base-noise", metavar="S", type=deviation, default=0.0,
                        help="std of noise on the base's speed (m/s) and turn rate (rad/s)")
    parser.add_argument("--sensor-noise", metavar="S", type=deviation, default=0.0,
                        help="std of noise on proprioception (SI units)")


def add_episode_arguments(parser: argparse.ArgumentParser, *, default_split: str = "train",
                          seed_help: str = "seed of the robot's start pose") -> None:
    """--task (required), --split, --index, --seed: which episode a command works on."""
    parser.add_argument("--task", metavar="T", type=task, required=True,
                        help="TidyHouse, PrepareGroceries or SetTable (or tidy_house, ...)")
    parser.add_argument("--split", metavar="S", type=split, default=default_split,
                        help=f"train (floor plans 0-2), val (3) or test (4); default {default_split}")
    parser.add_argument("--index", metavar="I", type=non_negative_int, default=0,
                        help="episode index within the split (0)")
    parser.add_argument("--seed", metavar="K", type=non_negative_int, default=0, help=f"{seed_help} (0)")


def add_map_argument(parser: argparse.ArgumentParser) -> None:
    """--map privileged|vbgs|vbgs-nav: where the aif agent's navigation grid and obstacles come from."""
    from tasks.bench.agents import DEFAULT_MAP, MAPS

    parser.add_argument("--map", choices=MAPS, default=DEFAULT_MAP,
                        help="the aif agent's map: privileged (the scene's floor grid, default), vbgs (its "
                             "camera-built perception map: obstacles and navigation grid) or vbgs-nav (the map's "
                             "navigation grid only)")
