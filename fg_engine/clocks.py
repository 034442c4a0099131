"""Clocks: when a level is due to run its updates."""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

from fg_engine.errors import ModelError


class Clock(ABC):
    @abstractmethod
    def due(self, step: int, has_events: bool) -> bool:
        """Whether the level runs at control step `step` (counting from 0), given whether an
        event was delivered to it since it last ran."""


@dataclass(frozen=True)
class EveryStep(Clock):
    """Runs at every control step (the continuous controller)."""

    def due(self, step: int, has_events: bool) -> bool:
        return True


@dataclass(frozen=True)
class EveryN(Clock):
    """Runs at steps 0, n, 2n, ..."""

    n: int

    def __post_init__(self) -> None:
        if int(self.n) != self.n or self.n < 1:
            raise ModelError(f"EveryN clock needs a positive integer period, got {self.n!r}")

    def due(self, step: int, has_events: bool) -> bool:
        return step % self.n == 0


@dataclass(frozen=True)
class OnEvent(Clock):
    """Runs when a lower level reports an event to one of its observation ports.

    With `at_start`, it also runs at step 0 so that it can send its first prior down.
    """

    at_start: bool = True

    def due(self, step: int, has_events: bool) -> bool:
        return has_events or (self.at_start and step == 0)


def clock_from_spec(spec: str | int | Clock) -> Clock:
    """'step' | 'event' | an int n (every n steps) | a Clock."""
    if isinstance(spec, Clock):
        return spec
    if spec == "step":
        return EveryStep()
    if spec == "event":
        return OnEvent()
    if isinstance(spec, int) and not isinstance(spec, bool):
        return EveryN(spec)
    raise ModelError(f"unknown clock {spec!r}: use 'step', 'event', an integer period or a Clock")
