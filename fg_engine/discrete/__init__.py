"""The discrete half of the engine: categorical factors, message passing, planning.

Importing it registers its default update rules in `fg_engine.DEFAULT_RULES`: sequential
coordinate ascent (mean-field VMP) for categorical states, expected-free-energy planning with
deterministic action selection for controls. A level can override either through `Level.rules`
(e.g. `ParallelFixedPoint` for pymdp's schedule, `SampledPolicy(rng)` for sampled actions).
"""
from fg_engine.scheduler import DEFAULT_RULES
from fg_engine.discrete.inference import CoordinateAscent, ParallelFixedPoint
from fg_engine.discrete.planning import PlanActions
from fg_engine.variables import Categorical, Control

DEFAULT_RULES.register(Categorical, CoordinateAscent())
DEFAULT_RULES.register(Control, PlanActions())

__all__ = ["CoordinateAscent", "ParallelFixedPoint", "PlanActions"]
