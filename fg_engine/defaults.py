"""The engine's default update rules and factor lowerings, registered explicitly in this one place.

`default_rules()` returns a fresh registry (rules hold per-run state, so schedulers do not share
them). Families run in this order within a level tick. A new variable family of fg_engine gets one
line here; a family declared outside fg_engine registers on a registry its model builds
(`default_rules().register(MyVariable, MyRule())`, passed to `Scheduler`) or on one level
(`level.rules[MyVariable] = MyRule()`).

`default_lowerings()` names every factor kind that a fused plan takes (see `fg_engine.lowering`);
a kind without an entry runs on its general rule. `Scheduler(graph, lowerings=Lowerings())` runs
everything on the general path (the reference the fused plans are tested against).
"""
from __future__ import annotations

from fg_engine.continuous.flow import ActionFlow, GradientFlow, Hold
from fg_engine.continuous.variables import Action, Clamped
from fg_engine.discrete.factors import StatePrior, TransitionStep
from fg_engine.discrete.inference import CoordinateAscent
from fg_engine.discrete.likelihood import Likelihood
from fg_engine.discrete.lowering import LogTableLowering, PlannerLowering
from fg_engine.discrete.planner import PolicyPlanner
from fg_engine.discrete.planning import PlanActions
from fg_engine.exponential.cavi import StreamingCAVI
from fg_engine.exponential.mixture import GaussianMixtureMap
from fg_engine.lowering import Lowerings
from fg_engine.rules import RuleRegistry
from fg_engine.variables import Categorical, Control, Gaussian


def default_rules() -> RuleRegistry:
    """Coordinate ascent for categorical states, expected-free-energy planning with deterministic
    selection for controls, gradient flow for Gaussians, the action flow for actions, holding for
    clamped variables, streaming CAVI for Gaussian-mixture maps (the more specific types win)."""
    return (RuleRegistry()
            .register(Categorical, CoordinateAscent())
            .register(Control, PlanActions())
            .register(Gaussian, GradientFlow())
            .register(Action, ActionFlow())
            .register(Clamped, Hold())
            .register(GaussianMixtureMap, StreamingCAVI()))


def default_lowerings() -> Lowerings:
    """The discrete kinds: priors, likelihoods and unrolled transition steps (their log-tables),
    planners (the fused expected-free-energy kernel). Gaussian kinds are lowered by the models that
    declare them (models.haif.lowerings, added on the controller's level by models.haif.schedule)."""
    tables = LogTableLowering()
    return (Lowerings()
            .register(StatePrior, tables)
            .register(Likelihood, tables)
            .register(TransitionStep, tables)
            .register(PolicyPlanner, PlannerLowering()))
