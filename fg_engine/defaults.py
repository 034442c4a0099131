"""The engine's default update rules, registered explicitly in this one place.

`default_rules()` returns a fresh registry (rules hold per-run state, so schedulers do not share
them). Families run in this order within a level tick. A new variable family of fg_engine gets one
line here; a family declared outside fg_engine registers on a registry its model builds
(`default_rules().register(MyVariable, MyRule())`, passed to `Scheduler`) or on one level
(`level.rules[MyVariable] = MyRule()`).
"""
from __future__ import annotations

from fg_engine.continuous.flow import ActionFlow, GradientFlow, Hold
from fg_engine.continuous.variables import Action, Clamped
from fg_engine.discrete.inference import CoordinateAscent
from fg_engine.discrete.planning import PlanActions
from fg_engine.rules import RuleRegistry
from fg_engine.variables import Categorical, Control, Gaussian


def default_rules() -> RuleRegistry:
    """Coordinate ascent for categorical states, expected-free-energy planning with deterministic
    selection for controls, gradient flow for Gaussians, the action flow for actions, holding for
    clamped variables (the more specific types win)."""
    return (RuleRegistry()
            .register(Categorical, CoordinateAscent())
            .register(Control, PlanActions())
            .register(Gaussian, GradientFlow())
            .register(Action, ActionFlow())
            .register(Clamped, Hold()))
