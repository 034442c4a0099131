"""The proprioceptive factor: sensed positions and velocities against the beliefs, and the action.

s_p ~ N(g_p(mu), 1/pi_p) with g_p(mu) = [mu (value rows); mu' (velocity rows)] of the belief
variables (concatenated, n components). The sensation depends on the action through the world:
linearised about the action that produced the datum, s_p(a) = s_obs + S (a - a_applied), with the
sensitivity S (2n, n_a). For velocity control S = [dt I; I] (the next position moves by dt a,
the velocity is a): that is the choice made here by default. Energy
F_p = 0.5 sum pi_q eps_q^2 + 0.5 sum pi_v eps_v^2, eps = s_p(a) - g_p(mu); dF_p/da = S^T Pi eps,
which the `ActionFlow` rule descends.
"""
from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from fg_engine.errors import ModelError, ObservationError, ShapeError
from fg_engine.finite import all_finite
from fg_engine.observation import Observed
from fg_engine.variables import Gaussian
from fg_engine.continuous.factors import ContinuousFactor, Linearization
from fg_engine.continuous.precision import Precision
from fg_engine.angles import wrap, wrap_float
from fg_engine.continuous.variables import Action


class Proprioception(Observed, ContinuousFactor):
    """Observed joint positions and velocities of `beliefs` (order >= 2), acted on by `action`.

    datum: (positions (n,), velocities (n,)) through the port. periodic: (n,) mask of components
    whose position error is wrapped to (-pi, pi]. sensitivity: (2n, action.dim), default
    [dt I; I] (velocity control, needs action.dim == n). sync_action: on each datum, set the
    action to the sensed velocities before linearising about it (velocity control only).
    action_box(positions (n,), low (a,), high (a,)): on each datum, writes the action's bounds
    for the tick in place (e.g. joint velocities that keep the joints inside their limits).
    """

    kind = "observation"

    def __init__(self, name: str, port: str, beliefs: Sequence[Gaussian], action: Action, *,
                 position_precision, velocity_precision, dt: float | None = None,
                 sensitivity: np.ndarray | None = None, periodic: np.ndarray | None = None,
                 sync_action: bool = False, differenced: bool = False,
                 action_box: Callable[[np.ndarray, np.ndarray, np.ndarray], None] | None = None,
                 level: str = "") -> None:
        beliefs = tuple(beliefs)
        super().__init__(name, beliefs + (action,), level)
        self.port, self.beliefs, self.action = port, beliefs, action
        self.n = sum(b.dim for b in beliefs)
        if any(b.order < 2 for b in beliefs):
            raise ModelError(f"proprioception {name!r}: beliefs need order >= 2 (value and velocity)")
        if sensitivity is None:
            if dt is None or action.dim != self.n:
                raise ModelError(f"proprioception {name!r}: give dt for velocity control (action dim == {self.n}) "
                                 "or an explicit sensitivity")
            sensitivity = np.vstack([dt * np.eye(self.n), np.eye(self.n)])
        self.sensitivity = np.asarray(sensitivity, float)
        if self.sensitivity.shape != (2 * self.n, action.dim):
            raise ModelError(f"proprioception {name!r}: sensitivity must be ({2 * self.n}, {action.dim})")
        self.pi = np.concatenate([np.broadcast_to(np.asarray(position_precision, float), (self.n,)),
                                  np.broadcast_to(np.asarray(velocity_precision, float), (self.n,))])
        self.periodic = np.zeros(self.n, bool) if periodic is None else periodic
        self._splits = np.cumsum([b.dim for b in beliefs])[:-1]
        self.sensed: np.ndarray | None = None
        self.applied = np.zeros(action.dim)
        self.sync_action = bool(sync_action)
        if self.sync_action and action.dim != self.n:
            raise ModelError(f"proprioception {name!r}: sync_action needs velocity control (action dim {self.n})")
        if differenced and dt is None:
            raise ModelError(f"proprioception {name!r}: differenced velocities need dt")
        self.differenced, self.dt, self.action_box = bool(differenced), dt, action_box
        self._previous: list[float] | None = None        # the last datum's positions
        self.data_count = 0                          # data received so far (readers cache per datum)

    @property
    def pi(self) -> np.ndarray:
        """(2n,) the precisions of the position errors, then of the velocity errors. Edited in place
        or replaced (`factor.pi = new`), every rule reads the new values: the linearisation's
        Precision holds this very array."""
        return self._pi

    @pi.setter
    def pi(self, value) -> None:
        value = np.ascontiguousarray(value, dtype=float)
        if value.shape != (2 * self.n,):
            raise ShapeError(f"proprioception {self.name!r}: pi must have shape ({2 * self.n},), got {value.shape}")
        self._precision = Precision(value, 2 * self.n, self.name)     # finite, non-negative
        self._pi = self._precision.value

    @property
    def periodic(self) -> np.ndarray:
        """(n,) bool: the components whose position error is wrapped (assign a new mask to change it)."""
        return self._periodic

    @periodic.setter
    def periodic(self, value) -> None:
        value = np.ascontiguousarray(value, dtype=bool)
        if value.shape != (self.n,):
            raise ShapeError(f"proprioception {self.name!r}: periodic must have shape ({self.n},), got {value.shape}")
        self._periodic, self._any_periodic = value, bool(value.any())

    def forget(self) -> None:
        """Drop the previous datum (a new episode): the next differenced velocity is zero."""
        self._previous = None

    def _read(self, value) -> np.ndarray:
        if self.differenced:
            positions = np.asarray(value, float).reshape(-1)
            if positions.shape != (self.n,):
                raise ObservationError(f"port {self.port!r}: expected {self.n} positions")
            # on Python floats (a few wheels, every tick): numpy's elementwise numbers
            now = positions.tolist()
            steps = [a - b for a, b in zip(now, now if self._previous is None else self._previous)]
            if self._any_periodic:
                steps = [wrap_float(d) if p else d for d, p in zip(steps, self.periodic.tolist())]
            self._previous = now
            return np.array(now + [d / self.dt for d in steps])
        try:
            positions, velocities = value
            return np.concatenate((positions, velocities), axis=None, dtype=float)   # flattened, as floats
        except (TypeError, ValueError):
            raise ObservationError(f"port {self.port!r}: expected (positions, velocities)") from None

    def observe(self, value) -> None:
        sensed = self._read(value)
        if sensed.shape != (2 * self.n,) or not all_finite(sensed):
            raise ObservationError(f"port {self.port!r}: expected {self.n} finite positions and velocities")
        self.sensed = sensed
        self.data_count += 1
        action = self.action
        if self.action_box is not None:
            self.action_box(sensed[:self.n], action.low, action.high)
        command = action.mean[0]
        if self.sync_action:
            # The command's state restarts from the velocity the joints actually reached, so a
            # servo that lags its command does not make the action integrate the shortfall.
            command[:] = sensed[self.n:]
        self.applied = command.copy()

    @property
    def has_datum(self) -> bool:
        return self.sensed is not None

    def error(self) -> np.ndarray:
        """eps = s_p(a) - g_p(mu), shape (2n,): position errors then velocity errors."""
        predicted = np.concatenate([np.concatenate([b.mean[0] for b in self.beliefs]),
                                    np.concatenate([b.mean[1] for b in self.beliefs])])
        eps = self.sensed + self.sensitivity @ (self.action.mean[0] - self.applied) - predicted
        if self.periodic.any():
            eps[:self.n][self.periodic] = wrap(eps[:self.n][self.periodic])
        return eps

    def energy(self) -> float:
        if self.sensed is None:
            return 0.0
        eps = self.error()
        return 0.5 * float(eps @ (self.pi * eps))

    def linearize(self) -> Linearization | None:
        if self.sensed is None:
            return None
        blocks, start = [], 0
        for index, belief in enumerate(self.beliefs):
            for row in (0, 1):
                jac = np.zeros((2 * self.n, belief.dim))
                jac[row * self.n + start + np.arange(belief.dim), np.arange(belief.dim)] = -1.0
                blocks.append((index, row, jac))
            start += belief.dim
        blocks.append((len(self.beliefs), 0, self.sensitivity))
        return Linearization(self.error(), self._precision, blocks)

    def action_curvature(self) -> np.ndarray:
        """d^2 F_p / da^2 = S^T Pi S (action.dim, action.dim): the natural step scale of the action flow."""
        return self.sensitivity.T @ (self.pi[:, None] * self.sensitivity)
