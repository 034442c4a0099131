"""The scheduler: runs each due level's updates, propagates links down and events up.

It dispatches by variable type through a registry of update rules (`fg_engine.defaults` builds
the engine's: message passing for categorical variables, planning for controls, gradient flow for
Gaussians). It knows nothing about individual factors.
"""
from __future__ import annotations

from collections import defaultdict
from typing import Iterable

import numpy as np

from fg_engine.defaults import default_lowerings, default_rules
from fg_engine.errors import ModelError
from fg_engine.events import Event
from fg_engine.graph import Graph
from fg_engine.level import Level, UpdateRule
from fg_engine.lowering import Lowerings
from fg_engine.precompile import precompile
from fg_engine.rules import RuleRegistry
from fg_engine.variables import Variable

__all__ = ["RuleRegistry", "Scheduler", "UpdateRule"]


class Scheduler:
    """Ticks a graph's levels: top-down on their clocks, then the levels woken by events."""

    def __init__(self, graph: Graph, rules: RuleRegistry | None = None, *, lowerings: Lowerings | None = None,
                 record_free_energy: bool = True) -> None:
        self.graph = graph
        self.rules = default_rules() if rules is None else rules
        #: factor kinds run as fused plans (`Lowerings()`: everything on the general rules)
        self.lowerings = default_lowerings() if lowerings is None else lowerings
        #: False skips the per-run free-energy evaluation (a pymdp-style loop that never reads it)
        self.record_free_energy = record_free_energy
        self.step_count = 0
        #: level name -> list of (step, free energy after that level ran)
        self.free_energy_history: dict[str, list[tuple[int, float]]] = defaultdict(list)
        self._pending: dict[str, list[Event]] = defaultdict(list)
        self._plans: dict[str, tuple] = {}    # level name -> (stamp, its rules, (plan, links from it))

    def deliver(self, event: Event) -> None:
        """Feed an event to its modality's port and wake that port's level."""
        self.graph.observe(event.modality, event.observation)
        self._pending[self.graph.port_level(event.modality)].append(event)

    def step(self, events: Iterable[Event] = ()) -> list[Event]:
        """One control tick. Returns the events emitted this tick (all of them, in order)."""
        if self.step_count == 0:
            self.plan()
        for event in events:
            self.deliver(event)
        emitted: list[Event] = []
        for level in self.graph.levels_top_down():
            if level.clock.due(self.step_count, bool(self._pending.get(level.name))):
                emitted += self._run(level)
        # Levels woken by this tick's events run now, so their new priors are ready next tick.
        for _ in range(len(self.graph.levels)):
            if not any(self._pending.values()):       # most ticks: no event is waiting
                break
            woken = [lv for lv in self.graph.levels_top_down()
                     if self._pending.get(lv.name) and lv.clock.due(self.step_count, True)]
            if not woken:
                break
            for level in woken:
                emitted += self._run(level)
        self.step_count += 1
        return emitted

    def run_level(self, name: str, only: type | None = None) -> list[Event]:
        """Run one level now, whatever its clock says (tests, interactive use).

        only: run just the family registered for this variable type (e.g. `Categorical` to infer
        states without planning, as the pymdp facade's `infer_states` does).
        """
        return self._run(self.graph.level(name), only)

    def _families(self, level: Level, compile_now: bool = True) -> list[tuple[type, UpdateRule, list[Variable]]]:
        """(family, the rule that runs it, its variables on `level`) in the order the families run;
        each rule lowered to a fused plan where its factors allow (decided here, once per graph
        version and rule set, before the level's first run)."""
        groups: dict[type, list[Variable]] = defaultdict(list)
        for variable in self.graph.level_variables(level.name):
            family = self.rules.family(variable, level.rules)
            if family is None:
                raise ModelError(f"no update rule for variable {variable.name!r} of type "
                                 f"{type(variable).__name__} on level {level.name!r}")
            groups[family].append(variable)
        order = self.rules.order() + [t for t in level.rules if t not in self.rules.order()]
        planned = [(family, self.rules.rule(family, level.rules).lowered(self.graph, level, groups[family],
                                                                         self.lowerings), groups[family])
                   for family in order if family in groups]
        if compile_now:
            precompile(level.kernels + _kernels(planned))
        return planned

    def plan(self) -> None:
        """Decide now, for every level, which rules run and lower them to fused plans (compiling
        their kernels and the levels' own `kernels`, every level's together), so that a level
        first woken late does not pause or fail mid-run. `step` calls it at its first tick (a tick
        owner that feeds observations first calls it before, so that what the feeding calls
        compiles in the same batch); later declarations are planned again at the level's next run."""
        precompile([kernel for level in self.graph.levels_top_down()
                    for kernel in level.kernels + _kernels(self._planned(level, compile_now=False))])

    def running_rules(self, name: str) -> dict[type, UpdateRule]:
        """family -> the rule that runs it on level `name` (a fused plan where it lowered)."""
        return {family: rule for family, rule, _ in self._planned(self.graph.level(name))}

    def _planned(self, level: Level, compile_now: bool = True) -> list[tuple[type, UpdateRule, list[Variable]]]:
        """The level's plan (kept, see `_run_plan`); a new plan's kernels are compiled at once
        unless compile_now is False (`plan` compiles every level's together)."""
        return self._run_plan(level, compile_now)[0]

    def _run_plan(self, level: Level, compile_now: bool = True) -> tuple[list, list]:
        """(the level's plan, the links from it), kept while the graph, the registries and the
        level's own rules are the ones they were made for (rules can be swapped on a level or
        registered at any time; a tick's check is a few comparisons)."""
        stamp = (self.graph.version, self.rules, self.rules.version, self.lowerings, self.lowerings.version)
        kept = self._plans.get(level.name)
        if kept is not None and kept[0] == stamp and _same_rules(kept[1], level.rules):
            return kept[2]
        made = (self._families(level, compile_now), [link for link in self.graph.links if link.source == level.name])
        self._plans[level.name] = (stamp, dict(level.rules), made)
        return made

    def _run(self, level: Level, only: type | None = None) -> list[Event]:
        self._pending.pop(level.name, None)
        planned, links = self._run_plan(level)
        for family, rule, variables in planned:
            if only is not None and family is not only:
                continue
            rule.sweep(self.graph, level, variables)
        if self.record_free_energy:
            self.free_energy_history[level.name].append((self.step_count, self.graph.free_energy(level.name)))
        for link in links:
            link.propagate(self.graph)
        emitted = [event for source in level.event_sources for event in source.poll(self.graph)]
        for event in emitted:
            if event.modality in self.graph.ports():
                self.deliver(event)
        return emitted

    def free_energy_trace(self, level: str) -> np.ndarray:
        """(n, 2) array of (step, F) for one level."""
        return np.array(self.free_energy_history.get(level, []), dtype=float).reshape(-1, 2)


def _same_rules(kept: dict, rules: dict) -> bool:
    """Whether a level's rules are those kept (the same rule objects for the same types)."""
    if not kept and not rules:
        return True
    return len(kept) == len(rules) and all(kept.get(family) is rule for family, rule in rules.items())


def _kernels(planned: list) -> list:
    """The compiled kernels the rules of a plan (`Scheduler._planned`'s triples) call."""
    return [kernel for _, rule, _ in planned for kernel in rule.compiled_kernels()]
