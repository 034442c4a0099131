"""The README's main job (examples/demo.py) on its smallest setting: every part reports what it
claims and writes its files."""
from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import robots  # noqa: F401  (GL backend before mujoco)

DEMO = Path(__file__).resolve().parents[2] / "examples" / "demo.py"


def _demo():
    spec = importlib.util.spec_from_file_location("aif_demo", DEMO)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_demo_runs_every_part_and_writes_its_files(tmp_path, capsys):
    assert _demo().main(["--out", str(tmp_path), "--episodes", "1", "--agent-steps", "60"]) == 0
    lines = [json.loads(line) for line in capsys.readouterr().out.splitlines() if line.startswith("{")]
    parts = {line["part"] for line in lines}
    assert parts == {"two_level", "whole_body", "oracle_episodes", "agent_episode"}
    two_level = next(line for line in lines if line["part"] == "two_level")
    assert two_level["events"] == ["picked", "placed"] and two_level["final_cell"] == "table"
    reach = next(line for line in lines if line["part"] == "whole_body")
    assert reach["reached"] and reach["ee_error_m"] < 0.02 and reach["base_travel_m"] > 1.0
    assert reach["goal_reached_event_step"] is not None        # the controller level reported it
    oracle = [line for line in lines if line["part"] == "oracle_episodes"]
    assert sorted(line["task"] for line in oracle) == ["PrepareGroceries", "SetTable", "TidyHouse"]
    assert all(line["success_rate"] == 1.0 for line in oracle)
    assert two_level["free_energy_ticks"]["walk"] == two_level["steps"]     # the walker runs every step
    agent = {line["task"]: line for line in lines if line["part"] == "agent_episode"}
    assert sorted(agent) == ["PrepareGroceries", "SetTable", "TidyHouse"]
    for line in agent.values():                 # 60 steps: the first Move is under way, nothing failed
        assert line["steps"] == 60 and line["failure"] is None and not line["success"]
        assert line["skills"][0][0] == "move_to_pick_0"
    for line in lines:
        for name in line["files"]:
            assert Path(name).stat().st_size > 0, name
