"""The registry that maps each variable family to its update rule.

The scheduler finds the rule of each variable through a `RuleRegistry` (the most specific type in
the variable's MRO wins), a level's own `Level.rules` taking precedence. Nothing is registered on
import: `fg_engine.defaults.default_rules()` builds the engine's registry, in one place.
"""
from __future__ import annotations

from fg_engine.level import UpdateRule
from fg_engine.variables import Variable

__all__ = ["RuleRegistry", "UpdateRule"]


class RuleRegistry:
    """Variable type -> update rule. Families run in registration order within a level tick."""

    def __init__(self) -> None:
        self._rules: dict[type, UpdateRule] = {}
        self.version = 0                  # registrations so far (a scheduler's plans follow it)

    def register(self, variable_type: type, rule: UpdateRule) -> "RuleRegistry":
        """Add (or replace) the rule of a family; returns the registry, so calls chain."""
        if not isinstance(variable_type, type) or not issubclass(variable_type, Variable):
            raise TypeError(f"a rule family is a Variable subclass, got {variable_type!r}")
        if not isinstance(rule, UpdateRule):
            raise TypeError(f"the rule for {variable_type.__name__} must be an UpdateRule, got {rule!r}")
        self._rules[variable_type] = rule
        self.version += 1
        return self

    def family(self, variable: Variable, overrides: dict[type, UpdateRule]) -> type | None:
        """The most specific registered (or overridden) type in the variable's MRO."""
        for cls in type(variable).__mro__:
            if cls in overrides or cls in self._rules:
                return cls
        return None

    def rule(self, family: type, overrides: dict[type, UpdateRule]) -> UpdateRule:
        return overrides.get(family) or self._rules[family]

    def order(self) -> list[type]:
        return list(self._rules)
