"""examples/reach.py on the Fetch arm and the two 7-joint non-DH test arms (a small sample of
targets; the 50-target sweeps are the script runs reported in the README)."""
from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "examples"))
sys.path.insert(0, str(ROOT / "tests" / "models" / "haif"))
import reach  # noqa: E402
from arms import write_mjcf  # noqa: E402


@pytest.mark.parametrize("arm", ["fetch", "skewed", "offset"])
def test_reach_cli_json(arm, tmp_path, capsys):
    path, ee, root = write_mjcf(arm, tmp_path)
    argv = ["--mjcf", path, "--ee", ee, "--targets", "3", "--seed", "1", "--json"] + (["--root", root] if root else [])
    reach.main(argv)
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(result) == {"targets", "success_rate", "mean_err_m", "max_err_m", "mean_steps", "max_limit_violation_rad"}
    assert result["targets"] == 3
    assert result["success_rate"] == 1.0 and result["max_err_m"] < 0.01
    assert result["mean_steps"] <= 300
    assert result["max_limit_violation_rad"] <= 1e-3


def test_reach_rejects_a_missing_end_effector(tmp_path):
    path, _, root = write_mjcf("offset", tmp_path)
    with pytest.raises(ValueError, match="no site or body named 'nope'"):
        reach.run(path, "nope", root, targets=1)
