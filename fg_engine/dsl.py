"""The model DSL: generative models declared as plain Python builder functions.

    def corridor() -> Model:
        m = Model("corridor")
        with m.level("walk", clock="step"):
            pos = m.categorical("pos", ["left", "middle", "right"], prior=[0, 1, 0])
            move = m.control("move", ["left", "stay", "right"])
            m.transition(pos, given=(pos,), by=(move,), table=B)     # B: (3, 3, 3)
            m.likelihood("where", of=pos, table=A)                   # A: (n_outcomes, 3)
            m.preference("where", log_c=C)
            m.planner(policy_len=2, gamma=4.0)
        return m

Every call validates at once and raises the ModelError family naming the bad node. Declarations
land in one `Graph` (`m.graph`); levels nest through `parent=` and links; a level with controls
gets a planner when its block closes (explicit `m.planner(...)` or the defaults).
"""
from __future__ import annotations

from contextlib import contextmanager
from typing import Iterator, Sequence

import numpy as np

from fg_engine.clocks import Clock, clock_from_spec
from fg_engine.errors import DuplicateNameError, ModelError, UndeclaredControlError, UnknownNameError
from fg_engine.factor import Factor
from fg_engine.graph import Graph
from fg_engine.level import EventSource, Level
from fg_engine.discrete import declarations as decl
from fg_engine.discrete.factors import StatePrior
from fg_engine.discrete.likelihood import Likelihood
from fg_engine.discrete.links import BayesianModelAverage
from fg_engine.discrete.transition import Transition
from fg_engine.variables import Categorical, Control, Variable

Ref = Variable | str


class Model:
    """Builder of one graph. Use `with m.level(name): ...` around each level's declarations."""

    def __init__(self, name: str) -> None:
        self.graph = Graph(name)
        self.name = name
        self._current: Level | None = None
        self._planner_options: dict[str, dict] = {}
        self._preferences: dict[str, dict[str, np.ndarray]] = {}
        self._priors_set: set[str] = set()
        self._modalities: dict[str, Likelihood] = {}

    # --- levels --------------------------------------------------------------------------------
    @contextmanager
    def level(self, name: str, clock: str | int | Clock = "step", parent: str | None = None) -> Iterator[Level]:
        if self._current is not None:
            raise ModelError(f"level {name!r} is opened inside level {self._current.name!r}; "
                             "declare levels one after the other and nest them with parent=")
        level = self.graph.add_level(name, clock_from_spec(clock), parent)
        self._current = level
        try:
            yield level
            self._close(level)
        finally:
            self._current = None

    def _level(self, what: str) -> Level:
        if self._current is None:
            raise ModelError(f"{what} must be declared inside a `with model.level(...)` block")
        return self._current

    def _close(self, level: Level) -> None:
        states = [v for v in self.graph.level_variables(level.name)
                  if isinstance(v, Categorical) and not isinstance(v, Control)]
        controls = [v for v in self.graph.level_variables(level.name) if isinstance(v, Control)]
        options = self._planner_options.get(level.name)
        if not controls:
            if options is not None:
                raise ModelError(f"level {level.name!r} declares a planner but no controls")
            return
        factors = self.graph.level_factors(level.name)
        planner = decl.planner(level.name, states, controls,
                               [f for f in factors if isinstance(f, Transition)],
                               [f for f in factors if isinstance(f, Likelihood)],
                               self._preferences.get(level.name, {}), options or {})
        self.graph.add_factor(planner)

    # --- variables -----------------------------------------------------------------------------
    def categorical(self, name: str, states: int | Sequence[str], prior: object = None) -> Categorical:
        """A hidden state with named states (or n anonymous ones) and its prior (uniform if None)."""
        level = self._level(f"categorical {name!r}")
        variable = self.graph.add_variable(Categorical(name, states=decl.state_names(name, states), level=level.name))
        self.graph.add_factor(StatePrior(f"D[{name}]", variable, None, level.name))
        if prior is not None:
            self.prior(variable, prior)
        return variable

    def control(self, name: str, actions: int | Sequence[str]) -> Control:
        """A control (action) variable; its belief is the action posterior."""
        level = self._level(f"control {name!r}")
        return self.graph.add_variable(Control(name, states=decl.state_names(name, actions), level=level.name))

    # --- factors -------------------------------------------------------------------------------
    def prior(self, state: Ref, probs: object) -> StatePrior:
        """The initial prior D over `state`, shape (n_states,)."""
        variable = self._state(state, "prior")
        if variable.name in self._priors_set:
            raise DuplicateNameError(f"prior of {variable.name!r} is declared twice")
        prior = self.graph.factors[f"D[{variable.name}]"]
        prior.reset(probs)
        prior.initial = prior.probs
        self._priors_set.add(variable.name)
        return prior

    def likelihood(self, modality: str, of: Ref | Sequence[Ref], table: object,
                   outcomes: int | Sequence[str] | None = None) -> Likelihood:
        """p(modality | of): table (n_outcomes, *sizes of `of`); the modality is an observation port."""
        level = self._level(f"likelihood {modality!r}")
        if modality in self._modalities:
            raise DuplicateNameError(f"modality {modality!r} is declared twice")
        refs = of if isinstance(of, (tuple, list)) else (of,)
        states = tuple(self._state(r, f"likelihood {modality!r}") for r in refs)
        A, names = decl.likelihood_table(modality, states, table, outcomes)
        factor = Likelihood(f"A[{modality}]", modality, states, A, names, level.name)
        self.graph.add_factor(factor)
        self._modalities[modality] = factor
        return factor

    def transition(self, state: Ref, given: Sequence[Ref] = (), by: Sequence[Ref] | Ref = (),
                   table: object = None) -> Transition:
        """p(state' | given, by): table axes (state', *given, *by) in the order listed; `given`
        may mix states and controls, `by` holds controls only."""
        target = self._state(state, "transition")
        what = f"transition of {target.name!r}"
        if f"B[{target.name}]" in self.graph.factors:
            raise DuplicateNameError(f"{what} is declared twice")
        by = (by,) if isinstance(by, (Variable, str)) else tuple(by)
        listed = [self._resolve(r, what) for r in given] + [self._control(r, what) for r in by]
        for variable in listed:
            self._same_level(variable, what)
        B, parents, controls = decl.transition_table(what, target, listed, table)
        factor = Transition(f"B[{target.name}]", target, parents, controls, B, target.level)
        return self.graph.add_factor(factor)

    def preference(self, modality: str, log_c: object) -> None:
        """Raw log-preferences C over the outcomes of `modality` (n_outcomes,) or (policy_len, n_outcomes)."""
        level = self._level(f"preference over {modality!r}")
        likelihood = self._modalities.get(modality)
        if likelihood is None or likelihood.level != level.name:
            raise UnknownNameError(f"preference names modality {modality!r}, which has no likelihood "
                                   f"on level {level.name!r}")
        prefs = self._preferences.setdefault(level.name, {})
        if modality in prefs:
            raise DuplicateNameError(f"preference over {modality!r} is declared twice")
        prefs[modality] = decl.preference_table(modality, likelihood.num_outcomes, log_c)

    def planner(self, *, policy_len: int = 1, gamma: float = 1.0, policy_prior: object = None,
                use_utility: bool = True, use_states_info_gain: bool = True) -> None:
        """Options of this level's expected-free-energy planner (built when the level closes)."""
        level = self._level("planner")
        if level.name in self._planner_options:
            raise DuplicateNameError(f"planner of level {level.name!r} is declared twice")
        self._planner_options[level.name] = dict(policy_len=policy_len, gamma=gamma, policy_prior=policy_prior,
                                                 use_utility=use_utility, use_states_info_gain=use_states_info_gain)

    # --- between levels ------------------------------------------------------------------------
    def link_prior(self, control: Ref, state: Ref, priors: object, name: str | None = None) -> BayesianModelAverage:
        """Top-down: p(state) = sum_k q(control=k) priors[:, k] each time the control's level runs."""
        if self._current is not None:
            raise ModelError(f"link from {control!r} to {state!r} must be declared outside level blocks")
        u = self._control(control, f"link to {state if isinstance(state, str) else state.name!r}")
        s = self._resolve(state, f"link from {u.name!r}")
        if isinstance(s, Control):
            raise ModelError(f"link from {u.name!r} targets control {s.name!r}; it must target a state")
        table = decl.link_table(u, s, priors)
        link = BayesianModelAverage(name or f"{u.name}->{s.name}", u, self.graph.factors[f"D[{s.name}]"], table)
        return self.graph.add_link(link)

    def emit(self, source: EventSource, *, to_caller: bool = False) -> EventSource:
        """Attach an event source to the current level (what it reports upward after running).
        Its modalities must be observation ports already declared (on a level above), or, with
        `to_caller`, they become sinks whose events `Scheduler.step` returns to its caller."""
        level = self._level("event source")
        return self.graph.add_event_source(level.name, source, to_caller=to_caller)

    def add_variable(self, variable: Variable) -> Variable:
        """Any other variable (e.g. a Gaussian) on the current level."""
        variable.level = self._level(f"variable {variable.name!r}").name
        return self.graph.add_variable(variable)

    def add_factor(self, factor: Factor) -> Factor:
        factor.level = self._level(f"factor {factor.name!r}").name
        return self.graph.add_factor(factor)

    def build(self) -> Graph:
        if self._current is not None:
            raise ModelError(f"level {self._current.name!r} is still open")
        return self.graph

    # --- references ----------------------------------------------------------------------------
    def _resolve(self, ref: Ref, what: str) -> Variable:
        if isinstance(ref, str):
            if ref not in self.graph.variables:
                raise UnknownNameError(f"{what} refers to {ref!r}, which is not a declared variable")
            return self.graph.variables[ref]
        if not isinstance(ref, Variable) or self.graph.variables.get(ref.name) is not ref:
            raise UnknownNameError(f"{what} refers to {ref!r}, which is not a variable of model {self.name!r}")
        return ref

    def _state(self, ref: Ref, what: str) -> Categorical:
        variable = self._resolve(ref, what)
        if isinstance(variable, Control) or not isinstance(variable, Categorical):
            raise ModelError(f"{what} needs a categorical state, but {variable.name!r} is a {type(variable).__name__}")
        if self._current is not None:
            self._same_level(variable, what)
        return variable

    def _control(self, ref: Ref, what: str) -> Control:
        name = ref if isinstance(ref, str) else getattr(ref, "name", repr(ref))
        variable = self.graph.variables.get(name)
        if not isinstance(variable, Control):
            kind = "is not declared" if variable is None else "is a state, not a control"
            raise UndeclaredControlError(f"{what} is driven by {name!r}, which {kind}; declare it with model.control()")
        return variable

    def _same_level(self, variable: Variable, what: str) -> None:
        if self._current is not None and variable.level != self._current.name:
            raise ModelError(f"{what} uses {variable.name!r} of level {variable.level!r} inside level "
                             f"{self._current.name!r}; levels meet only through links and events")
