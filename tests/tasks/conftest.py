"""Shared fixtures of the tasks tests: the 105 layouts and a fixed sample of episodes."""
from __future__ import annotations

import robots  # noqa: F401  (GL backend before mujoco)
import pytest

from tasks.apartment.catalog import all_layouts

TASK_NAMES = ("TidyHouse", "PrepareGroceries", "SetTable")
SPLIT_NAMES = ("train", "val", "test")
# (split, index) pairs used by the sampled episode tests: every split, some indices past one pass
# over the split's layouts (63 train, 21 val, 21 test).
SAMPLE = (("train", 0), ("train", 40), ("train", 70), ("val", 5), ("val", 30), ("test", 11), ("test", 24))


@pytest.fixture(scope="session")
def layouts():
    return all_layouts()


@pytest.fixture(scope="session")
def sample_episodes():
    from tasks.episode_generation import make_episode

    return [make_episode(task, split, index) for task in TASK_NAMES for split, index in SAMPLE]


@pytest.fixture
def run_cli(capsys):
    """A function argv -> (exit status, stderr lines) of `aif` (tasks.cli.main), SystemExit caught."""
    from tasks.cli import main

    def run(argv) -> tuple[int, list[str]]:
        capsys.readouterr()
        try:
            code = main(argv)
        except SystemExit as exit_:
            code = exit_.code
        return code, capsys.readouterr().err.splitlines()
    return run
