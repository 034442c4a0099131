"""fg_engine: one factor graph for every generative model, discrete and continuous.

Core pieces: variables (`Categorical`, `Control`, `Gaussian`), factors that own their free-energy
terms (`MessageFactor` for VMP, `GradientFactor` for gradient flow), observation ports
(`Observed`, fed by `Graph.observe`), `Event`s that travel up, `Link`s that travel down, levels
with clocks, and a `Scheduler` that dispatches updates through a registry of rules
(`default_rules()` builds the engine's, explicitly, in `fg_engine.defaults`).
Models are declared with the DSL (`Model`); `fg_engine.discrete` holds the categorical half
(message passing, expected-free-energy planning, fused plans), `fg_engine.interop.pymdp` the
pymdp 1.0 facade and `fg_engine.export` the DOT / PNG / rerun exports.

Import order of the core (each module imports only those before it): variables, factor, events,
clocks, observation -> graph_view -> level (with the UpdateRule and EventSource protocols), links,
lowering -> graph -> rules -> the two halves -> defaults -> scheduler -> dsl. Rules lower to fused
plans (`fg_engine.lowering`) by default; `Scheduler(graph, lowerings=Lowerings())` runs the general
rules only.
"""
from fg_engine.clocks import Clock, EveryN, EveryStep, OnEvent, WhenChanged
from fg_engine.errors import ModelError
from fg_engine.events import Event
from fg_engine.factor import Factor, GradientFactor, MessageFactor
from fg_engine.graph import Graph
from fg_engine.level import EventSource, Level, UpdateRule
from fg_engine.links import Link
from fg_engine.observation import Observed
from fg_engine.rules import RuleRegistry
from fg_engine.defaults import default_lowerings, default_rules
from fg_engine.lowering import Lowering, Lowerings
from fg_engine.scheduler import Scheduler
from fg_engine.variables import Categorical, Control, Gaussian, Variable
from fg_engine.dsl import Model

__all__ = [
    "Categorical", "Clock", "Control", "Event", "EventSource", "EveryN", "EveryStep",
    "Factor", "Gaussian", "GradientFactor", "Graph", "Level", "Link", "Lowering", "Lowerings", "MessageFactor", "Model",
    "ModelError", "Observed", "OnEvent", "RuleRegistry", "Scheduler", "UpdateRule", "Variable", "WhenChanged",
    "default_lowerings", "default_rules",
]
