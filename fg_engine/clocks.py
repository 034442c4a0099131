"""Clocks: when a level is due to run its updates."""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Callable, Hashable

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


@dataclass
class WhenChanged(Clock):
    """Runs when `key()` differs from its value when the level last ran for it, and on the
    `settle` steps after (an update moves the belief most of the way to a new datum; the next
    ones finish it), and on events. For a level fed every step whose datum seldom changes (the
    navigation level: the active waypoint and the route's revision), a run on an unchanged datum
    at its fixed point changes nothing.

    key: () -> a hashable summary of the level's data, read before each step's run."""

    key: Callable[[], Hashable]
    settle: int = 2
    _last: object = field(default=None, init=False, repr=False)
    _left: int = field(default=0, init=False, repr=False)

    def __post_init__(self) -> None:
        if int(self.settle) != self.settle or self.settle < 0:
            raise ModelError(f"WhenChanged needs a settle count >= 0, got {self.settle!r}")

    def due(self, step: int, has_events: bool) -> bool:
        key = self.key()
        if step == 0 or key != self._last:
            self._last, self._left = key, int(self.settle)
            return True
        if self._left > 0:
            self._left -= 1
            return True
        return has_events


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
