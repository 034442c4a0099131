"""The discrete half of the engine: categorical factors, message passing, planning.

Its default rules (registered in `fg_engine.defaults.default_rules()`, nothing on import): sequential
coordinate ascent (mean-field VMP) for categorical states, expected-free-energy planning with
deterministic action selection for controls. A level can override either through `Level.rules`
(e.g. `ParallelFixedPoint` for pymdp's schedule, `PlanActions(SampledPolicy(rng))` for sampled
actions); `compile_level` swaps both for a fused plan of the same schedule.
"""
from fg_engine.discrete.compiled import compile_level
from fg_engine.discrete.events import ReportPosterior, WhenBelief
from fg_engine.discrete.inference import CoordinateAscent, ParallelFixedPoint
from fg_engine.discrete.planning import PlanActions
from fg_engine.discrete.selection import MostProbableActions, MostProbablePolicy, SampledPolicy
from fg_engine.discrete.sequence import infer_sequence

__all__ = ["CoordinateAscent", "MostProbableActions", "MostProbablePolicy", "ParallelFixedPoint", "PlanActions",
           "ReportPosterior", "SampledPolicy", "WhenBelief", "compile_level", "infer_sequence"]
