"""examples/benchmarks/robot_sim.py runs and prints the issue's JSON line (no timing asserted)."""
from __future__ import annotations

import importlib.util
import json
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "examples" / "benchmarks" / "robot_sim.py"


def test_prints_the_four_rates(capsys):
    spec = importlib.util.spec_from_file_location("robot_sim", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    result = module.main(["--steps", "20", "--frames", "10", "--repeats", "1"])
    printed = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert printed == result
    for key in ("control_steps_per_s", "raw_control_steps_per_s", "rgbd_pairs_per_s", "raw_rgbd_pairs_per_s"):
        assert printed[key] > 0
    assert abs(printed["control_ratio"] - printed["control_steps_per_s"] / printed["raw_control_steps_per_s"]) < 2e-3
