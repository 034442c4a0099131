"""`--map privileged|vbgs` on the command line: bad values and agents without a map level are one
clear error line (exit status 2); the map choice is part of a bench run's identity and of its rows."""
from __future__ import annotations

import pytest

from tasks.bench.agents import AgentSpecError, MAPS, resolve
from tasks.bench.jobs import execute, make_jobs
from tasks.bench.store import RunMismatchError, RunStore
from tasks.faults import Faults


@pytest.mark.parametrize("argv, message", [
    (["episode", "--task", "SetTable", "--map", "lidar"],
     "aif episode: error: argument --map: invalid choice: 'lidar' (choose from 'privileged', 'vbgs', 'vbgs-nav')"),
    (["bench", "--map", "lidar", "--out", "b"],
     "aif bench: error: argument --map: invalid choice: 'lidar' (choose from 'privileged', 'vbgs', 'vbgs-nav')"),
    (["episode", "--task", "SetTable", "--agent", "baseline", "--map", "vbgs"],
     "aif episode: error: agent 'baseline' has no map level, so it cannot use --map vbgs (the aif agents can; "
     "use --map privileged for 'baseline')"),
    (["bench", "--agent", "aif,oracle", "--map", "vbgs", "--out", "b"],
     "aif bench: error: agent 'oracle' has no map level, so it cannot use --map vbgs (the aif agents can; "
     "use --map privileged for 'oracle')"),
])
def test_a_bad_map_choice_is_one_line_and_exit_2(argv, message, run_cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, err = run_cli(argv)
    assert (code, err) == (2, [message])
    assert not (tmp_path / "b").exists()


def test_the_map_choices_are_the_agents():
    from models.agent.perception import MAP_CHOICES

    assert MAPS == tuple(MAP_CHOICES)
    with pytest.raises(AgentSpecError, match="unknown map 'lidar'"):
        resolve("aif", "lidar")


def test_the_map_is_part_of_a_runs_identity_and_of_its_rows(tmp_path):
    options = {"tasks": ["SetTable"], "split": "val", "map": "privileged"}
    RunStore(tmp_path / "run", options).close()
    with pytest.raises(RunMismatchError, match="map: 'privileged' there, 'vbgs' now"):
        RunStore(tmp_path / "run", {**options, "map": "vbgs"})
    (job,) = make_jobs(("SetTable",), "val", 1, 1, ("oracle",), 5, Faults(), "vbgs")
    row = execute(job)                                   # refused before any episode runs
    assert row["map"] == "vbgs" and row["failure"].startswith("agent could not be made: AgentSpecError")
