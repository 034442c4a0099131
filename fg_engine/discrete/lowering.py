"""Lowerings of the discrete factor kinds (registered in `fg_engine.defaults.default_lowerings`).

- `LogTableLowering`: a `TableFactor` (priors, likelihoods at their datum, unrolled transition
  steps) enters state inference through its log-table, re-read when its `version` changes.
- `PlannerLowering`: a `PolicyPlanner` enters planning as a `PackedPlanner` (its transitions,
  likelihoods, preferences and policies in flat arrays for the fused expected-free-energy kernel).
"""
from __future__ import annotations

import numpy as np

from fg_engine.lowering import Lowering
from fg_engine.discrete.factors import TableFactor
from fg_engine.discrete.fused_planner import PackedPlanner
from fg_engine.discrete.packing import StateLayout
from fg_engine.discrete.planner import PolicyPlanner


class LogTableLowering(Lowering):
    def log_table(self, factor: TableFactor) -> np.ndarray | None:
        return factor.log_table()

    def version(self, factor: TableFactor) -> int:
        return factor.version


class PlannerLowering(Lowering):
    def pack(self, planner: PolicyPlanner) -> PackedPlanner:
        return PackedPlanner(planner, StateLayout(planner.states))
