"""The parts of `aif bench` in one process: run_episode against the scripted oracle's own run, the
observer, the row's keys; the agent table; the store's resume rules; the summary's intervals
against scipy and its standard error over seeds."""
from __future__ import annotations

import json
import sys

import numpy as np
import pytest
from scipy.stats import binomtest

from tasks.bench.agents import AGENTS, AgentSpecError, parse_agents, resolve
from tasks.bench.jobs import Job, make_jobs, row_key
from tasks.bench.oracle_agent import OracleAgent
from tasks.bench.store import RunMismatchError, RunStore
from tasks.bench.summary import compact, summarise, wilson
from tasks.env import SetTableEnv, TidyHouseEnv
from tasks.episode_runner import ROW_KEYS, run_episode
from tasks.faults import Faults
from tasks.oracle import ScriptedOracle


@pytest.mark.parametrize("cls, index, seed", [(TidyHouseEnv, 4, 1), (SetTableEnv, 2, 0)])
def test_run_episode_with_the_oracle_agent_is_the_oracles_own_run(cls, index, seed):
    own = ScriptedOracle(cls(split="val", index=index)).run(seed=seed)
    seen = []
    row = run_episode(OracleAgent(), cls.task, "val", index, seed,
                      observer=lambda env, obs, action, agent: seen.append((obs["base_pose"].copy(), action.copy())))
    assert tuple(row) == ROW_KEYS
    assert (row["success"], row["stages"], row["steps"]) == (own.success, own.stages, own.steps)
    assert list(row["stages"]) == [s.name for s in cls(split="val", index=index).episode.stages]
    assert len(seen) == row["steps"] and row["failure"] is None and row["traceback"] is None
    assert [r["skill"] for r in row["skills"]] == [type(s).__name__ for s in cls(split="val", index=index).episode.stages]
    assert all(r["success"] and r["attempts"] == 1 for r in row["skills"])
    assert sum(r["steps"] for r in row["skills"]) == row["steps"]


def test_run_episode_stops_at_max_steps_and_records_faults():
    row = run_episode(OracleAgent(), "TidyHouse", "val", 4, 1, max_steps=4, faults=Faults(0.2, 0.01, 0.03))
    assert row["steps"] == 4 and not row["success"] and row["failure"] is None
    assert (row["grasp_failure"], row["base_noise"], row["sensor_noise"]) == (0.2, 0.01, 0.03)


def test_an_agent_exception_is_the_rows_failure():
    class Broken:
        def reset(self, obs, info):
            pass

        def step(self, obs):
            return np.zeros(9)                                   # the wrong shape: the env refuses it

    row = run_episode(Broken(), "SetTable", "val", 0, 0)
    assert row["failure"].startswith("ActionError: action must have shape (10,)")
    assert "ActionError" in row["traceback"] and row["agent"] == "Broken" and row["steps"] == 0
    assert row["stages"] == dict.fromkeys(row["stages"], False) and len(row["stages"]) == 8


def test_agent_table_resolves_lazily_and_names_what_is_missing():
    assert set(AGENTS) >= {"aif", "aif-noretry", "aif-noreplan", "baseline", "oracle"}
    assert isinstance(resolve("oracle")(), OracleAgent)
    assert resolve("tasks.bench.oracle_agent:make_oracle")().physical is False
    with pytest.raises(AgentSpecError, match="unknown agent 'nope'"):
        resolve("nope")
    with pytest.raises(AgentSpecError, match=r"needs no_such_module\.f, but module 'no_such_module' cannot be imported"):
        resolve("no_such_module:f")
    with pytest.raises(AgentSpecError, match="which tasks.bench.oracle_agent does not define"):
        resolve("tasks.bench.oracle_agent:nothing")
    with pytest.raises(AgentSpecError, match="named twice"):
        parse_agents("oracle,oracle")


def test_a_missing_optional_extra_names_its_pip_install(tmp_path, monkeypatch):
    (tmp_path / "needs_mink.py").write_text("import mink\n\ndef make():\n    return None\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setitem(sys.modules, "mink", None)               # as if mink were not installed
    with pytest.raises(AgentSpecError) as error:
        resolve("needs_mink:make")
    assert str(error.value) == ("agent 'needs_mink:make' needs needs_mink.make, but module 'mink' cannot be imported; "
                                'install it with pip install -e ".[bench]"  (or pip install mink)')


def test_wilson_interval_is_scipys():
    for k, n in [(0, 5), (3, 10), (10, 10), (47, 100)]:
        expected = binomtest(k, n).proportion_ci(method="wilson")
        np.testing.assert_allclose(wilson(k, n), [expected.low, expected.high], rtol=0, atol=1e-12)
    assert wilson(0, 7)[0] == 0.0 and wilson(30, 30)[1] == 1.0 and wilson(300, 300)[1] == 1.0


def _row(task, index, seed, success, stages):
    return {"task": task, "split": "val", "index": index, "seed": seed, "agent": "a", "success": success,
            "stages": stages, "steps": 10, "wall_s": 1.0, "failure": None, "grasp_failure": 0.0, "base_noise": 0.0,
            "sensor_noise": 0.0, "skills": [{"skill": "Pick", "attempts": 3, "success": True, "steps": 5}]}


def test_summary_rates_intervals_and_the_standard_error_over_seeds():
    outcomes = {0: [1, 1, 0, 1], 1: [0, 1, 0, 0], 2: [1, 1, 1, 0]}          # seed -> success per index
    rows = [_row("SetTable", i, s, bool(v), {"open_drawer": True, "pick_bowl": bool(v)})
            for s, values in outcomes.items() for i, v in enumerate(values)]
    cell = summarise(rows[::-1], ["SetTable"], ["a"], wall_s=2.0, episodes_run=12)["tasks"]["SetTable"]["a"]
    assert cell["success"] == 7 / 12 and cell["stages"] == {"open_drawer": 1.0, "pick_bowl": 7 / 12}
    rates = np.array([np.mean(v) for v in outcomes.values()])
    assert cell["success_se"] == pytest.approx(rates.std(ddof=1) / np.sqrt(3))
    expected = binomtest(7, 12).proportion_ci(method="wilson")
    np.testing.assert_allclose(cell["success_ci"], [expected.low, expected.high])
    assert cell["skills"] == {"Pick": {"records": 12, "success": 1.0, "attempts": 3.0, "retries": 2.0}}
    one_seed = summarise(rows[:4], ["SetTable"], ["a"], 1.0, 4)
    line = compact(one_seed)
    assert line["tasks"]["SetTable"]["a"]["success_se"] is None and set(line) == {"episodes", "wall_s",
                                                                                   "episodes_per_hour", "tasks"}
    assert summarise(rows, ["SetTable"], ["a"], 1.0, 12)["tasks"] == summarise(rows[::-1], ["SetTable"], ["a"], 5.0, 3)["tasks"]


def test_store_resumes_drops_a_cut_last_line_and_refuses_other_runs(tmp_path):
    options = {"episodes": 2, "faults": Faults().as_dict()}
    store = RunStore(tmp_path / "run", options)
    jobs = make_jobs(("TidyHouse",), "val", 2, 1, ("a",), None, Faults())
    first = _row("TidyHouse", 0, 0, True, {"pick_1": True})
    store.append(first)
    store.close()
    with open(tmp_path / "run" / "episodes.jsonl", "a") as handle:
        handle.write('{"task": "TidyHouse", "split"')              # a kill in the middle of a write
    again = RunStore(tmp_path / "run", options)
    assert list(again.rows) == [row_key(first)] == [jobs[0].key]
    again.append(_row("TidyHouse", 1, 0, False, {"pick_1": False}))
    again.close()
    lines = (tmp_path / "run" / "episodes.jsonl").read_text().splitlines()
    assert [json.loads(line)["index"] for line in lines] == [0, 1]
    with pytest.raises(RunMismatchError, match="episodes: 2 there, 3 now"):
        RunStore(tmp_path / "run", {**options, "episodes": 3})
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "episodes.jsonl").write_text("{}\n")
    with pytest.raises(RunMismatchError, match="no run.json"):
        RunStore(tmp_path / "other", options)
    (tmp_path / "file").write_text("x")
    with pytest.raises(RunMismatchError, match="is a file"):
        RunStore(tmp_path / "file", options)


def test_job_identity_includes_the_fault_options():
    plain, faulty = (Job("SetTable", "val", 1, 2, "oracle", None, f) for f in (Faults(), Faults(grasp_failure=0.3)))
    assert plain.key != faulty.key and faulty.key == ("SetTable", "val", 1, 2, "oracle", 0.3, 0.0, 0.0)
