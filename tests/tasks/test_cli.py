"""The `aif` dispatcher: help without a command, unknown commands, and lazy subcommand imports."""
from __future__ import annotations

import subprocess
import sys

import pytest

from tasks.cli import COMMANDS, main


def test_no_command_prints_help_and_returns_2(capsys):
    assert main([]) == 2
    out = capsys.readouterr().out
    for name in COMMANDS:
        assert name in out


def test_unknown_command_is_an_argparse_error(capsys):
    assert main(["no-such-command"]) == 2
    assert "no-such-command" in capsys.readouterr().err


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_every_command_module_exposes_the_protocol(command):
    import importlib

    module = importlib.import_module(COMMANDS[command][0])
    assert callable(module.add_arguments) and callable(module.run)


def test_graph_command_does_not_import_mujoco():
    """`aif graph` must work before (and without) the robot: its parser never touches MuJoCo."""
    code = ("import sys; from tasks.cli import build_parser; build_parser(['graph', '--list']); "
            "print('mujoco' in sys.modules)")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "False"
