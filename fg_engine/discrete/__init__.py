"""The discrete half of the engine: categorical factors, message passing, planning.

Its default rules (registered in `fg_engine.defaults.default_rules()`, nothing on import): sequential
coordinate ascent (mean-field VMP) for categorical states, expected-free-energy planning with
deterministic action selection for controls. A level can override either through `Level.rules`
(e.g. `ParallelFixedPoint` for pymdp's schedule, `PlanActions(SampledPolicy(rng))` for sampled
actions). Each lowers, when the scheduler first runs the level, to a fused plan of the same schedule
(numba kernels over packed tables) for the factors with a lowering (`fg_engine.defaults.
default_lowerings`), the others running beside it on the general path.
"""
from fg_engine.discrete.events import ReportPosterior, WhenBelief
from fg_engine.discrete.inference import CoordinateAscent, ParallelFixedPoint
from fg_engine.discrete.planning import PlanActions
from fg_engine.discrete.selection import MostProbableActions, MostProbablePolicy, SampledPolicy
from fg_engine.discrete.sequence import infer_sequence

__all__ = ["CoordinateAscent", "MostProbableActions", "MostProbablePolicy", "ParallelFixedPoint", "PlanActions",
           "ReportPosterior", "SampledPolicy", "WhenBelief", "infer_sequence"]
