"""The generic observation port: external data bound to a factor each tick.

The robot adapter, the environment loop, events from lower levels and tests all feed the graph
through `graph.observe(port, value)`, which lands in `Observed.observe` of the factor bound to that
port. Each concrete observation factor (categorical likelihood, Gaussian sensor) says what datum
it accepts.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any


class Observed(ABC):
    """Mixin for a factor that is bound to a named data port."""

    port: str

    @abstractmethod
    def observe(self, value: Any) -> None:
        """Set the datum; raise fg_engine.errors.ObservationError naming the port if it is unusable."""

    @property
    @abstractmethod
    def has_datum(self) -> bool:
        """Whether a datum has been set since construction (a factor without one sends no message)."""
