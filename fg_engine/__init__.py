"""fg_engine: one factor graph for every generative model, discrete and continuous.

Core pieces: variables (`Categorical`, `Control`, `Gaussian`), factors that own their free-energy
terms (`MessageFactor` for VMP, `GradientFactor` for gradient flow), observation ports
(`Observed`, fed by `Graph.observe`), `Event`s that travel up, `Link`s that travel down, levels
with clocks, and a `Scheduler` that dispatches updates through a registry of rules.
Models are declared with the DSL (`Model`); `fg_engine.discrete` holds the categorical half
(message passing, expected-free-energy planning, fused plans), `fg_engine.interop.pymdp` the
pymdp 1.0 facade and `fg_engine.export` the DOT / PNG / rerun exports.
"""
from fg_engine.clocks import Clock, EveryN, EveryStep, OnEvent
from fg_engine.errors import ModelError
from fg_engine.events import Event
from fg_engine.factor import Factor, GradientFactor, MessageFactor
from fg_engine.graph import Graph
from fg_engine.level import EventSource, Level
from fg_engine.links import Link
from fg_engine.observation import Observed
from fg_engine.scheduler import DEFAULT_RULES, RuleRegistry, Scheduler, UpdateRule
from fg_engine.variables import Categorical, Control, Gaussian, Variable

# The discrete half registers its default rules on import; the DSL builds on it.
import fg_engine.discrete  # noqa: E402,F401
from fg_engine.dsl import Model  # noqa: E402

__all__ = [
    "Categorical", "Clock", "Control", "DEFAULT_RULES", "Event", "EventSource", "EveryN", "EveryStep",
    "Factor", "Gaussian", "GradientFactor", "Graph", "Level", "Link", "MessageFactor", "Model", "ModelError",
    "Observed", "OnEvent", "RuleRegistry", "Scheduler", "UpdateRule", "Variable",
]
