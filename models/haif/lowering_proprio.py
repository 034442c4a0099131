"""Lowering of the proprioceptive factor under velocity control (sensitivity S = [dt I; I]).

Its belief side enters the Gauss-Newton system (diagonal: -1 blocks on each component's value and
velocity rows, eps = s + S (a - a_applied) - [mu; mu'], periodic position errors wrapped); its
action side is ActionFlow's Newton step, a_j <- a_j - gain (dt pi_q eps_q + pi_v eps_v) /
(dt^2 pi_q + pi_v + damping) (S^T Pi S is diagonal). Sensed data, the applied action and the
precisions are the factor's own arrays, read every tick; a factor whose sensitivity was replaced
since the plan was built is linearised by the general path (fused_flow.place_linearization, the
general Newton step).
"""
from __future__ import annotations

import numpy as np

from fg_engine.angles import wrap_compiled
from fg_engine.compiled import kernel
from fg_engine.continuous import Proprioception
from fg_engine.fast_call import FastCall
from fg_engine.continuous.fused_flow import ActionNewtonLowering, GaussNewtonLowering, TermGroup, \
    place_linearization


@kernel(inline="always")
def _errors(X, comp, sensed, applied, dt, periodic, j, n):
    da = X[comp[j, 2]] - applied[j]
    position = sensed[j] + dt * da - X[comp[j, 0]]
    if periodic[j]:
        position = wrap_compiled(position)
    return position, sensed[n + j] + da - X[comp[j, 1]]


@kernel(prototype="F2 F1 F1 I2 F1 F1 F1 f B1")
def proprio_terms(H, g, X, comp, sensed, applied, pi, dt, periodic):
    """comp (n, 5) per component: X offsets of its value, velocity and action, its value and
    velocity slots; sensed (2n,), applied (n,), pi (2n,) as Proprioception holds them."""
    n = comp.shape[0]
    for j in range(n):
        position, velocity = _errors(X, comp, sensed, applied, dt, periodic, j, n)
        s0, s1 = comp[j, 3], comp[j, 4]
        if s0 >= 0:
            H[s0, s0] += pi[j]
            g[s0] -= pi[j] * position
        if s1 >= 0:
            H[s1, s1] += pi[n + j]
            g[s1] -= pi[n + j] * velocity


@kernel(prototype="F1 I2 F1 F1 F1 f B1 f f F1 F1 b F1")
def proprio_action(X, comp, sensed, applied, pi, dt, periodic, gain, damping, low, high, clip, step):
    """The Newton step on the action's components; then clipped to [low, high] if `clip`.
    step (n,): the caller's scratch."""
    n = comp.shape[0]
    for j in range(n):
        position, velocity = _errors(X, comp, sensed, applied, dt, periodic, j, n)
        step[j] = gain * (dt * pi[j] * position + pi[n + j] * velocity) / (dt * dt * pi[j] + pi[n + j] + damping)
    for j in range(n):
        X[comp[j, 2]] -= step[j]
        if clip:
            X[comp[j, 2]] = min(max(X[comp[j, 2]], low[j]), high[j])


def _velocity_control_dt(factor: Proprioception) -> float | None:
    """dt if S = [dt I; I], else None."""
    n, S = factor.n, factor.sensitivity
    if factor.action.dim != n:
        return None
    dt = float(S[0, 0])
    return dt if np.array_equal(S, np.vstack([dt * np.eye(n), np.eye(n)])) else None


def _components(factor: Proprioception, layout, slots=None) -> np.ndarray:
    rows, j = [], 0
    for belief in factor.beliefs:
        for i in range(belief.dim):
            rows.append([layout.offset(belief, 0) + i, layout.offset(belief, 1) + i, layout.offset(factor.action) + j,
                         slots(belief, 0) + i if slots else -1, slots(belief, 1) + i if slots else -1])
            j += 1
    return np.array(rows, np.int64).reshape(-1, 5)


class ProprioGroup(TermGroup):
    kernels = (proprio_terms,)

    def columns(self, factor):
        return [(b, row) for b in factor.beliefs for row in (0, 1)]

    def coupled(self, factor):
        return [[column] for column in self.columns(factor)]      # a diagonal block: no column meets another

    def finish(self, slots):
        self.slots = slots
        comps = [_components(f, self.layout, slots) for f in self.factors]
        # per factor: its components, dt, the sensitivity packed and its kernel (read twice a tick)
        self.packed = [(f, comp, _velocity_control_dt(f), f.sensitivity, FastCall(proprio_terms))
                       for f, comp in zip(self.factors, comps)]
        blocks = []
        for comp in comps:                         # the diagonal only: each column its own row range
            columns = comp[:, 3:5].ravel()
            blocks.append((columns, np.arange(len(columns)), np.arange(len(columns)) + 1))
        return blocks

    def refresh(self):
        return None

    def assemble(self, H, g):
        X = self.layout.X
        for f, comp, dt, S, terms in self.packed:
            if f.sensed is None:
                continue
            if f.sensitivity is not S:
                place_linearization(H, g, self.slots, f)
                continue
            terms(H, g, X, comp, f.sensed, f.applied, f.pi, dt, f.periodic)


class ProprioLowering(GaussNewtonLowering, ActionNewtonLowering):
    """Velocity-control proprioception: belief terms and the action's Newton step."""

    kernels = (proprio_action,)

    def __init__(self) -> None:
        self._packed: dict[int, tuple] = {}         # id(factor) -> (layout, components, dt, S, factor)
        self._none = np.zeros(0)

    def accepts(self, factor) -> bool:
        return isinstance(factor, Proprioception) and _velocity_control_dt(factor) is not None

    def new_group(self, layout):
        return ProprioGroup(layout)

    def newton_step(self, factor, layout, gain, damping, bounds=None) -> bool:
        packed = self._packed.get(id(factor))
        if packed is None or packed[0] is not layout or packed[3] is not factor.sensitivity or packed[4] is not factor:
            dt = _velocity_control_dt(factor)
            if dt is None:
                return False
            comp = _components(factor, layout)
            packed = self._packed[id(factor)] = (layout, comp, dt, factor.sensitivity, factor, FastCall(proprio_action),
                                                 np.empty(len(comp)))
        low, high = bounds if bounds is not None else (self._none, self._none)
        if factor.sensed is None:
            if bounds is not None:
                factor.action.project()
            return True
        packed[5](layout.X, packed[1], factor.sensed, factor.applied, factor.pi, packed[2], factor.periodic,
                  gain, damping, low, high, bounds is not None, packed[6])
        return True
