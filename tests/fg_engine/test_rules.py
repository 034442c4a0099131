"""The rule registry: explicit registration, a new family through it, and an acyclic engine core."""
from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

import networkx as nx
import numpy as np
import pytest

from fg_engine import Categorical, Graph, RuleRegistry, Scheduler, UpdateRule, Variable, default_rules
from fg_engine.continuous import ActionFlow, GradientFlow, Hold
from fg_engine.continuous.variables import Action, Clamped
from fg_engine.exponential import GaussianMixtureMap, StreamingCAVI
from fg_engine.discrete import CoordinateAscent, PlanActions
from fg_engine.variables import Control, Gaussian

ENGINE = Path(__file__).resolve().parents[2] / "fg_engine"


@dataclass(eq=False)
class Counter(Variable):
    """A made-up family: a count that its rule raises by one per tick."""

    count: int = 0


class CountUp(UpdateRule):
    def sweep(self, graph, level, variables) -> None:
        for variable in variables:
            variable.count += 1


def test_default_rules_name_every_family_in_order_and_are_fresh_each_time() -> None:
    rules = default_rules()
    assert rules.order() == [Categorical, Control, Gaussian, Action, Clamped, GaussianMixtureMap]
    kinds = [type(rules.rule(t, {})) for t in rules.order()]
    assert kinds == [CoordinateAscent, PlanActions, GradientFlow, ActionFlow, Hold, StreamingCAVI]
    assert default_rules().rule(Categorical, {}) is not rules.rule(Categorical, {})


def test_a_new_family_registers_on_a_registry_and_ticks() -> None:
    graph = Graph("counting")
    graph.add_level("only")
    counter = graph.add_variable(Counter("c", level="only"))
    Scheduler(graph, default_rules().register(Counter, CountUp())).step()
    Scheduler(graph, default_rules().register(Counter, CountUp())).step()
    assert counter.count == 2


class CountByTen(UpdateRule):
    def sweep(self, graph, level, variables) -> None:
        for variable in variables:
            variable.count += 10


def test_a_rule_registered_after_the_first_tick_runs_from_the_next() -> None:
    """The scheduler plans each level once, and plans again when its registry changes (a family's
    rule replaced: the order of the families stays the same)."""
    graph = Graph("counting")
    graph.add_level("only")
    counter = graph.add_variable(Counter("c", level="only"))
    rules = default_rules().register(Counter, CountUp())
    scheduler = Scheduler(graph, rules)
    scheduler.step()
    rules.register(Counter, CountByTen())
    scheduler.step()
    assert counter.count == 11


def test_a_rule_set_on_a_level_after_the_first_tick_runs_from_the_next() -> None:
    """A level's own rules, changed in place between ticks: set, replaced by another object of
    the same kind, removed; each tick runs the rule the level has then."""
    graph = Graph("counting")
    graph.add_level("only")
    counter = graph.add_variable(Counter("c", level="only"))
    scheduler = Scheduler(graph, default_rules().register(Counter, CountUp()))
    scheduler.step()                                        # the registry's rule: + 1
    level = graph.level("only")
    level.rules[Counter] = CountByTen()
    scheduler.step()                                        # + 10
    level.rules[Counter] = CountByTen()
    scheduler.step()                                        # another rule object: + 10
    del level.rules[Counter]
    scheduler.step()                                        # the registry's again: + 1
    assert counter.count == 22


def test_without_a_rule_the_scheduler_names_the_variable() -> None:
    graph = Graph("counting")
    graph.add_level("only")
    graph.add_variable(Counter("c", level="only"))
    with pytest.raises(ValueError, match="'c'"):
        Scheduler(graph).step()


def test_register_refuses_what_is_not_a_family_or_a_rule() -> None:
    with pytest.raises(TypeError):
        RuleRegistry().register(int, CountUp())
    with pytest.raises(TypeError):
        RuleRegistry().register(Counter, lambda *a: None)


def test_importing_the_halves_registers_nothing() -> None:
    """No module of fg_engine registers a rule at module level (registration is in defaults only)."""
    for path in ENGINE.rglob("*.py"):
        tree = ast.parse(path.read_text())
        calls = [n for n in tree.body if isinstance(n, ast.Expr) and isinstance(n.value, ast.Call)
                 and "register" in ast.unparse(n.value.func)]
        assert not calls, f"{path.relative_to(ENGINE)} registers on import at line {calls[0].lineno}"


def _imports(path: Path) -> set[str]:
    """fg_engine modules imported at module level, TYPE_CHECKING blocks included."""
    names: set[str] = set()
    for node in ast.parse(path.read_text()).body:
        blocks = node.body if isinstance(node, ast.If) else [node]
        for stmt in blocks:
            if isinstance(stmt, ast.ImportFrom) and stmt.module and stmt.module.startswith("fg_engine"):
                names.add(stmt.module)
    return names


def test_the_engine_core_has_no_import_circle() -> None:
    core = ["variables", "factor", "events", "clocks", "observation", "graph_view", "level", "links", "graph", "lowering",
            "rules", "defaults", "scheduler", "dsl"]
    imports = nx.DiGraph()
    for name in core:
        for target in _imports(ENGINE / f"{name}.py"):
            imports.add_edge(f"fg_engine.{name}", target)
    assert list(nx.simple_cycles(imports)) == []
    assert "fg_engine.graph" not in nx.descendants(imports, "fg_engine.level")
    assert "fg_engine.graph" in nx.descendants(imports, "fg_engine.scheduler")


def test_the_halves_never_import_the_scheduler() -> None:
    for half in ("discrete", "continuous"):
        for path in (ENGINE / half).glob("*.py"):
            assert "fg_engine.scheduler" not in _imports(path), path.name
